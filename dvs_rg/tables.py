"""Evaluation tables: mean ± std per method with the change against No-VSL, as CSV and
Markdown, and the robustness table over sensor-fault profiles."""

from __future__ import annotations

import csv
import io
from collections import defaultdict

import numpy as np

from dvs_rg.metric_registry import COLUMNS


def table(rows: list[dict], baseline: str = "no_vsl") -> list[dict]:
    """Mean ± std per method over its episodes, and the change against ``baseline`` (%)."""
    by_method: dict[str, list[dict]] = defaultdict(list)
    for row in rows:
        by_method[row["method"]].append(row)
    base = {k: np.mean([r[k] for r in by_method[baseline]]) for k in COLUMNS} if baseline in by_method else {}
    out = []
    for method, group in by_method.items():
        entry: dict = {"method": method, "episodes": len(group)}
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
            suffix = f" ({change:+.1f} %)" if change is not None and e["method"] != "no_vsl" else ""
            cells.append(f"{e[k]:.2f} ± {e[f'{k}_std']:.2f}{suffix}")
        lines.append(f"| {e['method']} | {e['episodes']} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def csv_text(rows: list[dict]) -> str:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(rows[0]))
    writer.writeheader()
    writer.writerows(rows)
    return buffer.getvalue()


def robustness(tables: dict[str, list[dict]], keys=("return", "awt", "tst")) -> tuple[str, list[dict]]:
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
