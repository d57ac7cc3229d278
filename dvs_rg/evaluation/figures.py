"""Figures of an evaluation: box plots per metric (paper Fig. 6) and time-space diagrams."""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import numpy as np

from dvs_rg.config.controllers import headroom_rows
from dvs_rg.config.metric_registry import BOX_METRICS
from dvs_rg.core.files import atomic_path


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> Path:
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, dpi=110)
    return path


def _grid(plt, n: int, cols: int, width: float, row_height: float):
    """A grid of ``n`` panels, ``cols`` wide at most; unused panels are hidden."""
    cols = max(1, min(cols, n))
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(width, row_height * rows), squeeze=False)
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    return fig, axes


def box_plots(rows: list[dict], out: Path) -> Path:
    """One box per method for each metric, over the evaluation episodes (a 3-wide grid)."""
    plt = _pyplot()
    by_method: dict[str, list[dict]] = defaultdict(list)
    for row in rows:
        by_method[row["method"]].append(row)
    methods = list(by_method)
    metrics = [(k, label) for k, label in BOX_METRICS if all(k in r for r in rows)]
    fig, axes = _grid(plt, len(metrics), 3, 11, 3.6)
    for ax, (key, label) in zip(axes.flat, metrics, strict=False):
        ax.boxplot([[r[key] for r in by_method[m]] for m in methods], tick_labels=methods)
        ax.set_title(label)
        ax.tick_params(axis="x", rotation=45, labelsize=8)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    path = _save(fig, out / "boxplots.png")
    plt.close(fig)
    return path


def time_space(speeds: dict[str, np.ndarray], lane_ids: list[str], interval: int, begin: int,
               out: Path, areas: dict[str, list[int]], v_max: float = 33.33, seed: int | None = None) -> Path:  # fmt: skip
    """Lane speed over time along MI → DSA → AA → MA, one panel per method in a grid, on
    demand seed ``seed`` (named in the title).

    ``speeds[method]`` is ``[decisions, lanes]`` (interval means, m/s) in state-lane order;
    rows run upstream (bottom) to downstream (top), each edge's lanes right to left. The
    y axis names each area once and marks its lanes; one colour bar in m/s serves all.
    """
    plt = _pyplot()
    shown = [a for a in ("MI", "DSA", "AA", "MA") if areas.get(a)]
    order = [i for area in shown for i in areas[area]]
    fig, axes = _grid(plt, len(speeds), 3, 11, 3.4)
    image = None
    for ax, (method, values) in zip(axes.flat, speeds.items(), strict=False):
        image = ax.imshow(
            values[:, order].T, aspect="auto", origin="lower", cmap="RdYlGn", vmin=0, vmax=v_max,
            extent=(begin, begin + interval * values.shape[0], -0.5, len(order) - 0.5), interpolation="nearest",
        )  # fmt: skip
        edge = -0.5
        centres, labels = [], []
        for area in shown:
            n = len(areas[area])
            centres.append(edge + n / 2)
            labels.append(f"{area}\nlanes 0-{n - 1}" if n > 1 else f"{area}\nlane 0")
            edge += n
            ax.axhline(edge, color="black", lw=0.6)
        ax.set_yticks(centres, labels, fontsize=8)
        # every lane named by its SUMO id on the right-hand axis
        right = ax.secondary_yaxis("right")
        right.set_yticks(range(len(order)), [lane_ids[i] for i in order], fontsize=5)
        ax.set_title(method, fontsize=10)
        ax.set_xlabel("time (s)", fontsize=9)
        ax.tick_params(axis="x", labelsize=8)
    if seed is not None:
        fig.suptitle(f"demand seed {seed}", fontsize=10)
    fig.tight_layout(rect=(0, 0, 0.92, 1))
    if image is not None:
        bar = fig.add_axes((0.945, 0.15, 0.012, 0.7))
        fig.colorbar(image, cax=bar, label="mean lane speed (m/s)")
    path = _save(fig, out / "timespace.png")
    plt.close(fig)
    return path


#: The headroom figure's series in a fixed order, each with a fixed colour, so that a rerun
#: draws the same figure: the open-loop plans, each headroom variant of the controller
#: registry on its own (:func:`~dvs_rg.config.controllers.headroom_rows`), the bound.
def headroom_series_order() -> tuple[str, ...]:
    return ("fixed", "piecewise", *headroom_rows(), "per_seed")


def headroom_series(row: dict) -> str:
    """A headroom row's series: its kind, or for feedback its controller (``rule``, ``mtfc_lanes``)."""
    return row.get("method", "feedback") if row["kind"] == "feedback" else row["kind"]


def headroom_figure(rows: list[dict], path: Path) -> Path:
    """Headroom per scenario: each kind's best change against No-VSL (95 % CI) on the test
    seeds, in ``tts_system`` (left) and in NPC (right), over the rows of either search."""
    plt = _pyplot()
    scenarios = list(dict.fromkeys(r["scenario"] for r in rows))
    present = {headroom_series(r) for r in rows}
    order = headroom_series_order()
    kinds = [s for s in order if s in present] + sorted(present - set(order))
    panels = (("tts_system_change_pct", "ci_low_pct", "ci_high_pct", "tts_system change (%)"),
              ("npc_change_pct", "npc_ci_low_pct", "npc_ci_high_pct", "NPC change (%)"))  # fmt: skip
    fig, axes = plt.subplots(1, 2, figsize=(10, 1.6 + 0.3 * len(scenarios) * max(1, len(kinds))), sharey=True)
    colours = plt.get_cmap("tab10")
    height = 0.8 / max(1, len(kinds))
    handles: dict = {}
    for ax, (key, lo, hi, label) in zip(axes, panels, strict=True):
        for k, kind in enumerate(kinds):
            ys, xs, err = [], [], [[], []]
            for i, scenario in enumerate(scenarios):
                group = [r for r in rows if r["scenario"] == scenario and headroom_series(r) == kind]
                if not group:
                    continue
                best = min(group, key=lambda r: r[key])
                ys.append(i + (k - (len(kinds) - 1) / 2) * height)
                xs.append(best[key])
                bound = kind == "per_seed" or best[lo] is None  # a few seeds: no interval drawn
                err[0].append(0.0 if bound else best[key] - best[lo])
                err[1].append(0.0 if bound else best[hi] - best[key])
            if xs:
                name = "per seed (best found, no CI)" if kind == "per_seed" else kind
                marker = "x" if kind == "per_seed" else "o"
                colour = colours(order.index(kind) if kind in order else len(order) + k)
                handles[name] = ax.errorbar(xs, ys, xerr=err, fmt=marker, color=colour, label=name, capsize=3)
        ax.axvline(0.0, color="black", lw=0.8)
        ax.set_xlabel(label)
        ax.grid(alpha=0.3, axis="x")
    axes[0].set_yticks(range(len(scenarios)), scenarios)
    axes[0].invert_yaxis()
    fig.suptitle("best of each kind against No-VSL on the test seeds (95 % CI)", fontsize=10)
    fig.tight_layout(rect=(0, 0.1, 1, 1))
    if handles:
        fig.legend(handles.values(), handles.keys(), loc="lower center", ncol=len(handles), fontsize=8)
    _save(fig, path)
    plt.close(fig)
    return path
