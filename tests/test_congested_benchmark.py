"""``benchmarks.congested``'s evaluate stage, end to end on SUMO: a committed run of
``make congested-plan`` on one test seed, into a scratch folder."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

from benchmarks import congested
from dvs_rg.core import provenance
from tests.test_strict_json import strict_loads

pytestmark = pytest.mark.sumo
RUNS = Path(__file__).resolve().parents[1] / "benchmarks" / "results" / "congested_plan" / "training"


def test_the_evaluate_stage_writes_strict_records_that_cover_its_folders(tmp_path, monkeypatch):
    """One test seed gives no interval: the records hold null and the tables n/a, and the
    records of both folders cover the files the stage wrote, the targets in eval/ included."""
    out = tmp_path / "out"
    monkeypatch.setattr(sys, "argv", ["python -m benchmarks.congested"])
    congested.main(["--stage", "evaluate", "--runs", str(RUNS), "--out", str(out), "--policies",
                    str(tmp_path / "policies"), "--experiments", "rg_congested_plan", "--seeds", "0",
                    "--test-seeds", "20001", "--jobs", "1"])  # fmt: skip
    for record in [*out.glob("*.json"), *(out / "eval").glob("*.json")]:
        strict_loads(record.read_text())
    assert "n/a" in (out / "eval" / "targets.md").read_text()
    assert "nan" not in (out / "eval" / "targets.md").read_text().lower()
    for folder in (out, out / "eval"):
        record = json.loads((folder / provenance.RECORD).read_text())
        assert record["digest"] == provenance.digest(folder), folder
    eval_record = json.loads((out / "eval" / provenance.RECORD).read_text())
    assert "dvs_rg" in eval_record["command"] and len(eval_record["then"]) == 1
    assert [p.name for p in (tmp_path / "policies").iterdir()] == ["rg_plan_seed0.pt"]
