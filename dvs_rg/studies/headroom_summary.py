"""The headroom study's summary: every scenario's rows gathered into ``summary.json``,
``summary.md``, ``baselines.json`` and ``headroom.png``, and the bar a row must clear."""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

from dvs_rg.config.controllers import headroom_rows
from dvs_rg.config.metric_registry import METRICS
from dvs_rg.core import provenance
from dvs_rg.core.files import atomic_write_text, json_text
from dvs_rg.core.numbers import signed
from dvs_rg.studies.headroom_cli import KINDS, OBJECTIVES


def row_id(row: dict) -> tuple:
    return row["kind"], row["objective"], row.get("method")


def row_order(row: dict) -> tuple:
    """A scenario's rows in a fixed order (kind, objective, controller), whatever ran first."""
    kind, objective, method = row_id(row)
    methods = tuple(headroom_rows())  # the order the feedback part runs them
    return (KINDS.index(kind) if kind in KINDS else len(KINDS), OBJECTIVES.index(objective)
            if objective in OBJECTIVES else len(OBJECTIVES),
            methods.index(method) if method in methods else len(methods), method or "")  # fmt: skip


def write_summary(out: Path, seeds: Sequence[int] = ()) -> list[dict]:
    """Gather ``OUT/*/rows.json`` into ``summary.json``, ``summary.md`` and ``headroom.png``
    (``provenance.json``: this command on ``seeds``, its validation and test seeds)."""
    rows = []
    for path in sorted(out.glob("*/rows.json")):
        rows += json.loads(path.read_text())
    baselines = [json.loads(p.read_text()) for p in sorted(out.glob("*/baseline.json"))]
    atomic_write_text(out / "summary.json", json_text(rows, indent=1))
    atomic_write_text(out / "baselines.json", json_text(baselines, indent=1))
    text = summary_markdown(rows)
    if baselines:
        text += "\nNo-VSL on the test seeds (mean ± std):\n\n" + baseline_markdown(baselines)
    atomic_write_text(out / "summary.md", text)
    # the tables of docs/results/headroom.md, as they are to be pasted there
    atomic_write_text(out / "headline.md", headline_table(rows, baselines) + "\n" + baseline_markdown(baselines))
    provenance.write(out, seeds=seeds, study="make headroom: its dvs_rg.headroom commands in order (command: the last)")
    if rows:
        from dvs_rg.evaluation.figures import headroom_figure

        headroom_figure(rows, out / "headroom.png")
    return rows


def _ci(low: float | None, high: float | None) -> str:
    return "[-]" if low is None else f"[{signed(low, 1)}, {signed(high, 1)}]"


def summary_markdown(rows: list[dict]) -> str:
    head = ("| scenario | kind | controller | objective | seeds | tts_system change [95 % CI] | "
            "NPC change [95 % CI] | trips change | evaluations | wall (min) |")  # fmt: skip
    lines = [head, "|" + "---|" * 10]
    for r in rows:
        who = r.get("method", "plan" if r["kind"] != "per_seed" else "plan per seed")
        trips = f"{signed(r['trips_change_pct'], 1)} %" if "trips_change_pct" in r else "-"
        lines.append(
            f"| {r['scenario']} | {r['kind']} | {who} | {r['objective']} | {r['seeds']} | "
            f"{signed(r['tts_system_change_pct'], 1)} % {_ci(r['ci_low_pct'], r['ci_high_pct'])} | "
            f"{signed(r['npc_change_pct'], 1)} % {_ci(r['npc_ci_low_pct'], r['npc_ci_high_pct'])} | "
            f"{trips} | {r['evaluations']} | {r['wall_s'] / 60:.1f} |"
        )
    return "\n".join(lines) + "\n"


BASELINE_COLUMNS = tuple((k, METRICS[k].titled) for k in ("tts_system", "trips", "tst_paper", "tst", "awt", "npc", "backlog"))


def baseline_markdown(baselines: list[dict]) -> str:
    head = "| scenario | seeds | " + " | ".join(label for _, label in BASELINE_COLUMNS) + " |"
    lines = [head, "|" + "---|" * (len(BASELINE_COLUMNS) + 2)]
    for b in baselines:
        cells = [f"{b[k]:.1f} ± {b[k + '_std']:.1f}" for k, _ in BASELINE_COLUMNS]
        lines.append(f"| {b['scenario']} | {b['seeds']} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def meets_bar(row: dict) -> str | None:
    """Which kind of headroom a row shows with its CI excluding zero, if any (issue bar):
    efficiency ≥ 5 % TTS saved, or safety ≥ 10 % NPC cut with TTS not significantly worse."""
    if row["kind"] == "per_seed" or row["ci_high_pct"] is None:
        return None
    if row["ci_high_pct"] < 0 and row["tts_system_change_pct"] <= -5:
        return "efficiency"
    if row["npc_ci_high_pct"] < 0 and row["npc_change_pct"] <= -10 and row["ci_low_pct"] <= 0:
        return "safety"
    return None


def headline_columns(rows: list[dict]) -> list[tuple[str, tuple[str, ...], str | None]]:
    """The results page's headroom table: its columns and the rows (kind, method) each shows:
    the open-loop plans, each headroom variant of the controller registry that ``rows`` hold
    (in its order), and the per-seed bound."""
    methods = {r.get("method") for r in rows}
    feedback = [(row.label, ("feedback",), v) for v, row in headroom_rows().items() if v in methods]
    return [("open-loop plan", ("fixed", "piecewise"), None), *feedback, ("per-seed best (2 seeds)", ("per_seed",), None)]


def headline_table(rows: list[dict], baselines: list[dict]) -> str:
    """Best of each kind per preset (the efficiency search): ``tts_system`` change [95 % CI]
    and NPC change, beside No-VSL's ``tts_system``: the table of docs/results/headroom.md, whose
    numbers a test checks against ``summary.json``."""

    def cell(group: list[dict]) -> str:
        if not group:
            return "-"
        r = min(group, key=lambda r: r["tts_system_change_pct"])
        return (f"{signed(r['tts_system_change_pct'], 1)} % {_ci(r['ci_low_pct'], r['ci_high_pct'])}; "
                f"NPC {signed(r['npc_change_pct'], 1)} % {_ci(r['npc_ci_low_pct'], r['npc_ci_high_pct'])}")  # fmt: skip

    base = {b["scenario"]: b for b in baselines}
    columns = headline_columns(rows)
    head = "| preset | No-VSL tts_system (veh·h) | " + " | ".join(c for c, _, _ in columns) + " |"
    lines = [head, "|" + "---|" * (len(columns) + 2)]
    for scenario in sorted({r["scenario"] for r in rows}):
        mine = [r for r in rows if r["scenario"] == scenario and r["objective"] == "efficiency"]
        b = base.get(scenario)
        cells = [cell([r for r in mine if r["kind"] in kinds and (method is None or r.get("method") == method)])
                 for _, kinds, method in columns]  # fmt: skip
        no_vsl = f"{b['tts_system']:.1f} ± {b['tts_system_std']:.1f}" if b else "-"
        lines.append(f"| `{scenario}` | {no_vsl} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
