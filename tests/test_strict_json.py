"""Records are strict JSON: a number that does not exist is ``null``, never Python's ``NaN``,
which jq, JavaScript and most other readers refuse; tables print it as ``n/a``."""

from __future__ import annotations

import json
import math
import subprocess
from pathlib import Path

import pytest

from dvs_rg.core.files import json_text
from dvs_rg.core.numbers import MISSING, signed
from dvs_rg.evaluation.paired import paired_differences, paired_markdown

ROOT = Path(__file__).resolve().parents[1]


def _refuse(token: str):
    raise ValueError(f"not strict JSON: {token}")


def strict_loads(text: str):
    """``json.loads`` as a strict reader: NaN, Infinity and -Infinity are errors."""
    return json.loads(text, parse_constant=_refuse)


def test_a_missing_number_is_written_as_null_at_any_depth():
    value = {"a": math.nan, "b": [1.0, math.inf, {"c": -math.inf}], "d": (2.5, math.nan), "e": "NaN"}
    text = json_text(value)
    assert strict_loads(text) == {"a": None, "b": [1.0, None, {"c": None}], "d": [2.5, None], "e": "NaN"}
    assert json_text({"x": 1.5, "y": [1, 2]}, indent=2) == json.dumps({"x": 1.5, "y": [1, 2]}, indent=2)


def test_a_missing_number_is_printed_as_n_a_whether_read_back_or_in_memory():
    assert signed(1.234) == "+1.23" and signed(-0.05, 1) == "-0.1"
    assert signed(None) == signed(math.nan) == signed(math.inf) == MISSING
    # one seed gives no interval, a baseline mean of zero no change in %
    rows = [{"method": "no_vsl", "seed": 1, "tts_system": 10.0, "backlog": 0.0},
            {"method": "rule", "seed": 1, "tts_system": 8.0, "backlog": 0.0}]  # fmt: skip
    entries = paired_differences(rows, ("tts_system", "backlog"))
    assert math.isnan(entries[0]["tts_system_lo"]) and math.isnan(entries[0]["backlog_diff_%"])
    read_back = strict_loads(json_text(entries))
    assert read_back[0]["tts_system_lo"] is None and read_back[0]["backlog_diff_%"] is None
    table = paired_markdown(read_back, ("tts_system", "backlog"))
    assert table == paired_markdown(entries, ("tts_system", "backlog"))
    assert "-2.00 [n/a, n/a] (-20.0 %; 1/1)" in table and "+0.00 [n/a, n/a] (n/a %; 0/1)" in table
    assert "nan" not in table


def _committed_json() -> list[str]:
    listed = subprocess.run(["git", "ls-files", "*.json", "*.jsonl"], cwd=ROOT, capture_output=True, text=True,
                            check=True).stdout.split()  # fmt: skip
    return [p for p in listed if (ROOT / p).is_file()]


def test_every_committed_json_file_is_strict_json():
    files = _committed_json()
    assert len(files) > 100, files[:5]
    bad = []
    for name in files:
        text = (ROOT / name).read_text()
        lines = text.splitlines() if name.endswith(".jsonl") else [text]
        try:
            for line in lines:
                if line.strip():
                    strict_loads(line)
        except ValueError as err:
            bad.append(f"{name}: {err}")
    assert not bad, bad[:10]


def test_the_strict_reader_refuses_what_python_writes_by_default():
    with pytest.raises(ValueError, match="NaN"):
        strict_loads(json.dumps({"a": math.nan}))
