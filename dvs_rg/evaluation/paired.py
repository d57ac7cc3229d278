"""Paired comparison against a baseline on common demand seeds.

Every method runs the same demand seeds as the baseline, so the per-seed difference
removes most of the spread between demands (which is several times larger than the
effects of control). For each method and metric: the mean difference, its 95 %
confidence interval (Student's t over the demand seeds, the runs of a method, and of the
baseline, averaged per seed first, so that each seed counts once) and the number of seeds
on which the method did better.
"""

from __future__ import annotations

import argparse
import csv
import fnmatch
import math
from collections import defaultdict
from pathlib import Path

import numpy as np

from dvs_rg.config.metric_registry import COLUMNS, HIGHER_IS_BETTER
from dvs_rg.core.numbers import interval, signed
from dvs_rg.sim import jams


def t95(df: int) -> float:
    """The two-sided 95 % quantile of Student's t with ``df`` degrees of freedom (scipy)."""
    if df < 1:
        return math.nan
    from scipy.stats import t

    return float(t.ppf(0.975, df))


def ci_half_width(diffs: np.ndarray) -> float:
    """Half-width of the 95 % Student-t interval of the mean of ``diffs`` (NaN for one value)."""
    if len(diffs) < 2:
        return math.nan
    return t95(len(diffs) - 1) * float(diffs.std(ddof=1)) / math.sqrt(len(diffs))


def paired_differences(rows: list[dict], metrics: tuple[str, ...], baseline: str = "no_vsl") -> list[dict]:
    """One entry per method other than ``baseline``: for each metric, ``{m}_diff`` (mean of
    method − baseline), ``{m}_lo``/``{m}_hi`` (95 % CI), ``{m}_diff_%`` (against the
    baseline's mean) and ``{m}_better`` (seeds where the method did better)."""
    # a baseline of several runs (DVS-PPO's training seeds) is averaged per seed like any method
    grouped: dict[int, list[dict]] = defaultdict(list)
    for r in rows:
        if r["method"] == baseline:
            grouped[r["seed"]].append(r)
    if not grouped:
        return []
    base = {seed: {m: float(np.mean([r[m] for r in group])) for m in metrics} for seed, group in grouped.items()}
    per_seed: dict[str, dict[int, list[dict]]] = defaultdict(lambda: defaultdict(list))
    for r in rows:
        if r["method"] != baseline and r["seed"] in base:
            per_seed[r["method"]][r["seed"]].append(r)
    out = []
    for method, seeds in per_seed.items():
        entry: dict = {"method": method, "seeds": len(seeds)}
        # seeds on which the method or the baseline jammed: one of them can carry the mean
        either = [[*group, *grouped[s]] for s, group in seeds.items()]
        if any(jams.count(rows) is not None for rows in either):
            entry["jammed"] = sum(bool(jams.count(rows)) for rows in either)
        for m in metrics:
            diffs = np.array([np.mean([r[m] for r in group]) - base[s][m] for s, group in seeds.items()])
            mean = float(diffs.mean())
            half = ci_half_width(diffs)
            scale = abs(float(np.mean([base[s][m] for s in seeds])))
            sign = 1.0 if m in HIGHER_IS_BETTER else -1.0
            entry[f"{m}_diff"] = mean
            entry[f"{m}_lo"] = mean - half
            entry[f"{m}_hi"] = mean + half
            entry[f"{m}_diff_%"] = 100.0 * mean / scale if scale else math.nan
            entry[f"{m}_better"] = int(np.sum(sign * diffs > 0))
        out.append(entry)
    return out


def per_run_differences(rows: list[dict], metrics: tuple[str, ...], baseline: str = "no_vsl") -> list[dict]:
    """:func:`paired_differences` with each run on its own (``method`` is the run's name:
    ``rg_seed0``, ...), so that every training seed is reported, not only their mean."""
    return paired_differences([{**r, "method": r["run"]} for r in rows], metrics, baseline=baseline)


def across_runs(rows: list[dict], method: str, baseline: str, metric: str = "tts_system") -> dict | None:
    """``method − baseline`` over training seeds: each run's mean of ``metric`` over the test
    seeds, run k of ``method`` against run k of ``baseline`` (or against the baseline's one
    run, No-VSL's), with a Student-t 95 % CI over the k (None when they share no run)."""

    def means(name: str) -> dict[str, float]:
        runs: dict[str, list[float]] = defaultdict(list)
        for r in rows:
            if r["method"] == name:
                runs[r["run"].rsplit("_seed", 1)[-1]].append(r[metric])
        return {k: float(np.mean(v)) for k, v in runs.items()}

    a, b = means(method), means(baseline)
    if len(b) == 1 and not set(a) & set(b):  # a baseline without training seeds: the same for every run
        b = dict.fromkeys(a, next(iter(b.values())))
    common = sorted(set(a) & set(b))
    if not common:
        return None
    diffs = np.array([a[k] - b[k] for k in common])
    half = ci_half_width(diffs)
    return {"training_seeds": common, "diff": float(diffs.mean()), "lo": float(diffs.mean() - half),
            "hi": float(diffs.mean() + half)}  # fmt: skip


def paired_markdown(entries: list[dict], metrics: tuple[str, ...], baseline: str = "no_vsl") -> str:
    """The paired table: ``diff [95 % CI] (change %; better on k/n seeds)`` per metric."""
    head = f"| method − {baseline} | seeds | " + " | ".join(metrics) + " |"
    lines = [head, "|" + "---|" * (len(metrics) + 2)]
    for e in entries:
        n = e["seeds"]
        cells = [
            f"{interval(e[f'{m}_diff'], e[f'{m}_lo'], e[f'{m}_hi'])} "
            f"({signed(e[f'{m}_diff_%'], 1)} %; {e[f'{m}_better']}/{n})"
            for m in metrics
        ]
        lines.append(f"| {e['method']} | {jams.shown(n, e.get('jammed'))} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def read_episodes(path: Path) -> list[dict]:
    """The rows of an ``episodes.csv`` written by ``dvs_rg.evaluate``."""
    rows = []
    with Path(path).open() as f:
        for row in csv.DictReader(f):
            rows.append(
                {
                    k: v if k in ("method", "run") else (int(v) if k == "seed" else float(v))
                    for k, v in row.items()
                    if v != ""  # a field that this row's episode did not record
                }
            )
    return rows


def main(argv: list[str] | None = None) -> None:
    """``python -m dvs_rg.paired EVAL_DIR``: (re)write ``paired.md``/``.csv`` from its ``episodes.csv``."""
    from dvs_rg.core import provenance
    from dvs_rg.core.files import atomic_write_text
    from dvs_rg.evaluation.tables import csv_text

    parser = argparse.ArgumentParser(prog="python -m dvs_rg.paired", description=main.__doc__)
    parser.add_argument("folder", type=Path, help="an evaluation folder (holds episodes.csv)")
    parser.add_argument("--baseline", default="no_vsl",
                        help="the method every other is paired against (default no_vsl); another "
                             "writes paired_vs_<METHOD>.md/.csv beside the no_vsl tables")  # fmt: skip
    parser.add_argument("--relabel", nargs="+", default=[], metavar="GLOB=LABEL",
                        help="rows whose run matches GLOB count as method LABEL, e.g. a candidate's runs "
                             "against the shipped policies of the same method, each group pooled per seed")  # fmt: skip
    args = parser.parse_args(argv)
    source = args.folder / "episodes.csv"
    if not source.is_file():
        parser.error(f"{source} does not exist: give a folder written by python -m dvs_rg.evaluate")
    rows = read_episodes(source)
    for item in args.relabel:
        glob, _, label = item.rpartition("=")
        if not glob or not label:
            parser.error(f"--relabel {item!r} is not allowed: GLOB=LABEL, e.g. '*policies/*=shipped'")
        matched = [r for r in rows if fnmatch.fnmatch(r["run"], glob)]
        if not matched:
            parser.error(f"--relabel {item!r} matches no run of {source}: {sorted({r['run'] for r in rows})}")
        for r in matched:
            r["method"] = label
    methods = sorted({r["method"] for r in rows})
    if args.baseline not in methods:
        parser.error(f"--baseline {args.baseline!r} is not allowed: a method of {source}, one of {methods}")
    entries = paired_differences(rows, COLUMNS, baseline=args.baseline)
    if not entries:
        parser.error(f"{source} has no method besides {args.baseline} to pair with it")
    stem = "paired" if args.baseline == "no_vsl" else f"paired_vs_{args.baseline}"
    atomic_write_text(args.folder / f"{stem}.csv", csv_text(entries))
    text = paired_markdown(entries, COLUMNS, baseline=args.baseline)
    atomic_write_text(args.folder / f"{stem}.md", text)
    provenance.amend(args.folder)
    print(text)


if __name__ == "__main__":
    main()
