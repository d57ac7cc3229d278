"""Evaluation tables: mean ± std per method with the change against No-VSL, as CSV and
Markdown, and the robustness table over sensor-fault profiles."""

from __future__ import annotations

import csv
import io
from collections import defaultdict

import numpy as np

from dvs_rg.config.metric_registry import COLUMNS
from dvs_rg.core.numbers import interval, signed
from dvs_rg.sim import jams


def table(rows: list[dict], baseline: str = "no_vsl") -> list[dict]:
    """Mean ± std per method over its episodes, and the change against ``baseline`` (%)."""
    by_method: dict[str, list[dict]] = defaultdict(list)
    for row in rows:
        by_method[row["method"]].append(row)
    base = {k: np.mean([r[k] for r in by_method[baseline]]) for k in COLUMNS} if baseline in by_method else {}
    out = []
    for method, group in by_method.items():
        entry: dict = {"method": method, "episodes": len(group)}
        if (n := jams.count(group)) is not None:
            entry["jammed"] = n
        for k in COLUMNS:
            values = np.array([r[k] for r in group])
            entry[k] = float(values.mean())
            entry[f"{k}_std"] = float(values.std())
            if base and base[k]:
                entry[f"{k}_change_%"] = float(100.0 * (values.mean() - base[k]) / abs(base[k]))
        out.append(entry)
    return out


def markdown(entries: list[dict]) -> str:
    head = "| method | episodes | " + " | ".join(COLUMNS) + " |"
    lines = [head, "|" + "---|" * (len(COLUMNS) + 2)]
    for e in entries:
        cells = []
        for k in COLUMNS:
            change = e.get(f"{k}_change_%")
            suffix = f" ({signed(change, 1)} %)" if change is not None and e["method"] != "no_vsl" else ""
            cells.append(f"{e[k]:.2f} ± {e[f'{k}_std']:.2f}{suffix}")
        lines.append(f"| {e['method']} | {jams.shown(e['episodes'], e.get('jammed'))} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def csv_text(rows: list[dict]) -> str:
    """``rows`` as CSV; the columns are every key in the order first seen (a row read back
    from an older journal may lack a newer field: its cell stays empty)."""
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(dict.fromkeys(k for r in rows for k in r)))
    writer.writeheader()
    writer.writerows(rows)
    return buffer.getvalue()


def robustness(
    tables: dict[str, list[dict]], keys=("tts_system", "trips", "awt", "tst", "return")
) -> tuple[str, list[dict]]:
    """One row per method, one column per profile and metric: the robustness study."""
    methods = list(dict.fromkeys(e["method"] for entries in tables.values() for e in entries))
    rows = []
    for method in methods:
        row: dict = {"method": method}
        for profile, entries in tables.items():
            entry = next((e for e in entries if e["method"] == method), None)
            for k in keys:
                row[f"{profile}:{k}"] = None if entry is None else entry[k]
                row[f"{profile}:{k}_std"] = None if entry is None else entry[f"{k}_std"]
        rows.append(row)
    head = "| method | " + " | ".join(f"{p}: {k}" for p in tables for k in keys) + " |"
    lines = [head, "|" + "---|" * (1 + len(tables) * len(keys))]
    for row in rows:
        cells = []
        for p in tables:
            for k in keys:
                v = row[f"{p}:{k}"]
                cells.append("-" if v is None else f"{v:.2f} ± {row[f'{p}:{k}_std']:.2f}")
        lines.append(f"| {row['method']} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n", rows


def gain_kept(paired: dict[str, list[dict]], metric: str = "tts_system", reference: str = "none") -> str:
    """Each method's paired change against No-VSL (95 % CI) under each fault profile, and the
    share of its gain under ``reference`` (no faults) that it keeps there: "–" where that
    gain's CI includes zero (there is no gain to keep, and the share would be noise)."""
    lines = [f"| method | profile | {metric} − No-VSL [95 % CI] | gain kept |", "|---|---|---|---|"]
    base = {e["method"]: e[f"{metric}_diff"] for e in paired.get(reference, [])
            if e[f"{metric}_lo"] > 0 or e[f"{metric}_hi"] < 0}  # fmt: skip
    for method in dict.fromkeys(e["method"] for entries in paired.values() for e in entries):
        for profile, entries in paired.items():
            e = next((x for x in entries if x["method"] == method), None)
            if e is None:
                continue
            diff = e[f"{metric}_diff"]
            kept = f"{100.0 * diff / base[method]:.0f} %" if base.get(method) else "–"
            lines.append(f"| {method} | {profile} | {interval(diff, e[f'{metric}_lo'], e[f'{metric}_hi'])} "
                         f"| {kept} |")  # fmt: skip
    return "\n".join(lines) + "\n"
