"""Learning curves and held-out results of training runs: ``python -m dvs_rg.report DIR...``.

Reads every run folder under the given folders (a folder holding ``history.json`` and
``config.json``, as ``dvs_rg.train`` writes), groups the runs by experiment, and writes
``curves.png`` (training return and held-out evaluation, mean ± std over seeds, against
no control) and ``summary.md`` / ``summary.json`` (final held-out return and metrics).
"""

from __future__ import annotations

import argparse
import json
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from dvs_rg.config.metric_registry import REPORT
from dvs_rg.core import provenance
from dvs_rg.core.errors import ConfigError, check_out_dir
from dvs_rg.core.files import atomic_path, atomic_write_text, json_text

#: How the third panel and the summary name a metric.
LABELS = {"tts_system": "held-out tts_system (veh·h)", "awt": "held-out AWT (s)", "trips": "held-out trips",
          "tst": "held-out TST (veh·s)", "bt": "held-out BT (veh/h)", "npc": "held-out NPC",
          "delay": "held-out delay (s)"}  # fmt: skip


def find_runs(folders: list[Path]) -> dict[str, list[dict]]:
    """Runs by experiment: each with its seed and history."""
    runs: dict[str, list[dict]] = defaultdict(list)
    for folder in folders:
        if not Path(folder).is_dir():
            raise ConfigError(f"{folder}: no such run or sweep folder")
        for history_file in sorted(Path(folder).rglob("history.json")):
            config = _read_json(history_file.parent / "config.json", dict)
            if not isinstance(config.get("experiment"), str) or not isinstance(config.get("seed"), int):
                raise ConfigError(f"{history_file.parent / 'config.json'}: no experiment and seed in it")
            runs[config["experiment"]].append(
                {
                    "seed": config["seed"],
                    "path": str(history_file.parent),
                    "history": _read_json(history_file, list),
                }
            )
    if not runs:
        raise SystemExit(f"no run folders (with history.json) under {[str(f) for f in folders]}")
    return dict(runs)


def _read_json(path: Path, kind: type) -> Any:
    """The JSON value of ``path``, a ``kind``; else a :class:`ConfigError` naming the file."""
    try:
        value = json.loads(path.read_text())
    except FileNotFoundError:
        raise ConfigError(f"{path} is missing: a run folder holds history.json and config.json") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ConfigError(f"{path} is not readable JSON: {exc}") from None
    if not isinstance(value, kind):
        raise ConfigError(f"{path} holds a {type(value).__name__}, not a {kind.__name__}")
    return value


def _series(run: dict, section: str, key: str) -> tuple[np.ndarray, np.ndarray]:
    # runs from before "paper_return" was logged trained on the paper's reward: "return"
    points = [(r["iteration"], r[section].get(key, r[section].get("return"))) for r in run["history"]
              if section in r]  # fmt: skip
    return np.array([p[0] for p in points]), np.array([p[1] for p in points])


def _mean_std(runs: list[dict], section: str, key: str):
    series = [_series(r, section, key) for r in runs]
    length = min(len(x) for x, _ in series)
    x = series[0][0][:length]
    values = np.stack([y[:length] for _, y in series])
    return x, values.mean(0), values.std(0)


def _final_eval(run: dict) -> dict:
    """The run's last held-out evaluation; a :class:`ConfigError` names a run without one."""
    for record in reversed(run["history"]):
        if "eval" in record:
            return record["eval"]
    raise ConfigError(f"{run['path']} has no held-out evaluation yet (history.json holds none)")


def _number(value: float | None) -> float:
    """A value of a record, NaN where it holds none (``null``, or a key from before it existed)."""
    return np.nan if value is None else value


def summarise(runs: dict[str, list[dict]]) -> dict:
    """Final held-out evaluation per experiment (mean, std over seeds) and no control."""
    summary: dict = {}
    baseline = []
    for experiment, group in sorted(runs.items()):
        finals = [_final_eval(run) for run in group]
        summary[experiment] = {
            "seeds": sorted(run["seed"] for run in group),
            **{
                # runs from before tts_system and trips were measured read as nan
                k: [
                    float(np.mean([_number(f.get(k)) for f in finals])),
                    float(np.std([_number(f.get(k)) for f in finals])),
                ]  # fmt: skip
                for k in REPORT
            },
        }
        baseline += [
            run["history"][0]["eval_no_control"] for run in group if "eval_no_control" in run["history"][0]
        ]
    if baseline:
        summary["no_control"] = {
            k: [float(np.mean([_number(b.get(k)) for b in baseline])), 0.0] for k in REPORT
        }
    return summary


def plot_curves(runs: dict[str, list[dict]], summary: dict, out: Path, metric: str = "awt") -> Path:
    """Training return, held-out return and held-out ``metric``, mean ± std over seeds."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(11, 3.6))  # readable at the README width
    panels = [("train", "paper_return", "training return (paper reward, episode)"), ("eval", "return", "held-out return"),
              ("eval", metric, LABELS[metric])]  # fmt: skip
    for ax, (section, key, title) in zip(axes, panels, strict=True):
        for experiment, group in sorted(runs.items()):
            x, mean, std = _mean_std(group, section, key)
            ax.plot(
                x, mean, marker="o" if section == "eval" else None, label=f"{experiment} (n={len(group)})"
            )
            ax.fill_between(x, mean - std, mean + std, alpha=0.2)
        if "no_control" in summary:
            ax.axhline(
                summary["no_control"][key if key in REPORT else "return"][0],
                color="k",
                ls="--",
                label="no control (held-out)",
            )
        ax.set_title(title)
        ax.set_xlabel("iteration")
        ax.grid(alpha=0.3)
    axes[0].legend()
    fig.tight_layout()
    path = out / "curves.png"
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
    return path


def summary_markdown(summary: dict) -> str:
    head = "| method | seeds | " + " | ".join(REPORT) + " |"
    lines = [head, "|" + "---|" * (len(REPORT) + 2)]
    for name, row in summary.items():
        seeds = ",".join(map(str, row.get("seeds", []))) or "-"
        cells = [f"{row[k][0]:.2f} ± {row[k][1]:.2f}" for k in REPORT]
        lines.append(f"| {name} | {seeds} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m dvs_rg.report", description=__doc__)
    parser.add_argument("folders", nargs="+", type=Path, help="run or sweep folders")
    parser.add_argument("--out", type=Path, required=True, help="folder for curves.png and summary.*")
    parser.add_argument("--metric", choices=sorted(LABELS), default="awt", help="the third panel's metric")
    args = parser.parse_args(argv)
    try:
        check_out_dir(args.out)
        runs = find_runs(args.folders)
        summary = summarise(runs)
    except ConfigError as exc:
        parser.error(str(exc))
    args.out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(args.out / "summary.json", json_text(summary, indent=1))
    atomic_write_text(args.out / "summary.md", summary_markdown(summary))
    provenance.write(args.out, runs=[str(folder) for folder in args.folders])
    print(summary_markdown(summary))
    print(f"written: {plot_curves(runs, summary, args.out, args.metric)}")


if __name__ == "__main__":
    main()
