"""Figures of an evaluation: box plots per metric (paper Fig. 6) and time-space diagrams."""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import numpy as np

from dvs_rg.files import atomic_path

BOX_METRICS = (("tst", "TST (veh·s)"), ("awt", "AWT (s)"), ("bt", "BT (veh/h)"), ("npc", "NPC (veh·s)"),
               ("delay", "delay (s)"))  # fmt: skip


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> Path:
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, dpi=110)
    return path


def box_plots(rows: list[dict], out: Path) -> Path:
    """One box per method for each metric, over the evaluation episodes."""
    plt = _pyplot()
    by_method: dict[str, list[dict]] = defaultdict(list)
    for row in rows:
        by_method[row["method"]].append(row)
    methods = list(by_method)
    fig, axes = plt.subplots(1, len(BOX_METRICS), figsize=(4 * len(BOX_METRICS), 4))
    for ax, (key, label) in zip(axes, BOX_METRICS, strict=True):
        ax.boxplot([[r[key] for r in by_method[m]] for m in methods], tick_labels=methods)
        ax.set_title(label)
        ax.tick_params(axis="x", rotation=45)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    path = _save(fig, out / "boxplots.png")
    plt.close(fig)
    return path


def time_space(speeds: dict[str, np.ndarray], lane_ids: list[str], interval: int, begin: int,
               out: Path, areas: dict[str, list[int]]) -> Path:  # fmt: skip
    """Lane speed over time along MI → DSA → AA → MA, one panel per method.

    ``speeds[method]`` is ``[decisions, lanes]`` (interval means, m/s) in state-lane order;
    rows run upstream (bottom) to downstream (top), each edge's lanes right to left.
    """
    plt = _pyplot()
    order = [i for area in ("MI", "DSA", "AA", "MA") for i in areas.get(area, [])]
    fig, axes = plt.subplots(1, len(speeds), figsize=(5 * len(speeds), 5), squeeze=False)
    for ax, (method, values) in zip(axes[0], speeds.items(), strict=True):
        image = ax.imshow(
            values[:, order].T, aspect="auto", origin="lower", cmap="RdYlGn", vmin=0, vmax=33.33,
            extent=(begin, begin + interval * values.shape[0], -0.5, len(order) - 0.5),
        )  # fmt: skip
        ax.set_yticks(range(len(order)), [lane_ids[i] for i in order], fontsize=6)
        ax.set_title(method)
        ax.set_xlabel("time (s)")
    fig.colorbar(image, ax=axes[0].tolist(), label="mean lane speed (m/s)")
    path = _save(fig, out / "timespace.png")
    plt.close(fig)
    return path
