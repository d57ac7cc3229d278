"""Every committed result says where it came from, and is current or named stale.

Each folder under ``benchmarks/results/`` has a ``provenance.json`` (its own, or a folder
above it: a study's subfolders share its record) with the commit, the command, the seeds,
the date and the results version. A record older than ``RESULTS_VERSION`` fails here unless
its folder is in ``STALE``, which says what regenerates it; a table of a current folder that
lacks a current metric column fails too.
"""

from __future__ import annotations

import csv
import json
import re
from pathlib import Path

import pytest

from dvs_rg.core import provenance

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"
#: The metric columns every current table has (issue 24).
CURRENT_COLUMNS = {"tst_paper", "tts_system", "trips"}
#: Results made by older code, each with the command that regenerates it. Issue 24 is done
#: when this is empty: a folder regenerated leaves it (the test below fails until it does).
STALE = {
}


def result_folders() -> list[Path]:
    """Every folder under benchmarks/results that holds a file (not only subfolders)."""
    return sorted(p for p in RESULTS.rglob("*") if p.is_dir() and any(f.is_file() for f in p.iterdir()))


def top(folder: Path) -> str:
    return folder.relative_to(RESULTS).parts[0]


def test_every_results_folder_has_a_record_naming_commit_command_seeds_and_date():
    assert result_folders()
    for folder in result_folders():
        record = provenance.read(folder)  # its own record or its study's
        assert re.fullmatch(r"[0-9a-f]{40}(\+dirty)?", record["commit"]), (folder, record["commit"])
        assert record["command"] and isinstance(record["seeds"], list), folder
        assert re.match(r"\d{4}-\d{2}-\d{2}", record["date"]), folder


@pytest.mark.parametrize("folder", result_folders(), ids=lambda p: str(p.relative_to(RESULTS)))
def test_a_record_is_current_or_its_folder_is_named_stale(folder):
    version = provenance.read(folder)["results_version"]
    if top(folder) in STALE:
        assert version < provenance.RESULTS_VERSION, f"{folder} is current now: take it out of STALE"
    else:
        assert version == provenance.RESULTS_VERSION, (
            f"{folder} was made by results version {version}, the code is at {provenance.RESULTS_VERSION}: "
            "regenerate it, or name it in STALE with the command that does"
        )


def test_every_current_table_has_the_current_metric_columns():
    tables = [t for t in RESULTS.rglob("table.csv") if top(t.parent) not in STALE]
    assert tables
    for table in tables:
        with table.open() as f:
            header = set(next(csv.reader(f)))
        assert header >= CURRENT_COLUMNS, f"{table} lacks {CURRENT_COLUMNS - header}"


def test_the_results_page_says_which_results_are_stale():
    text = (ROOT / "docs" / "results" / "reproducibility.md").read_text()
    section = text.split("## Stale results", 1)
    assert len(section) == 2, "docs/results/reproducibility.md needs its '## Stale results' section"
    for name in STALE:
        assert f"`benchmarks/results/{name}/`" in section[1].split("\n## ", 1)[0], name


def test_a_record_keeps_its_date_while_the_results_stay_the_same(tmp_path):
    (tmp_path / "table.csv").write_text("method,tts_system\nno_vsl,1.0\n")
    first = json.loads(provenance.write(tmp_path, ["python", "-m", "x"], [3, 1, 2]).read_text())
    assert first["seeds"] == [1, 2, 3] and first["results_version"] == provenance.RESULTS_VERSION
    assert first["command"] == "python -m x" and first["digest"] == provenance.digest(tmp_path)
    (tmp_path / "provenance.json").write_text(json.dumps({**first, "date": "2000-01-01"}))
    provenance.write(tmp_path, ["python", "-m", "x"], [1, 2, 3])  # the same tables: kept as it was
    assert json.loads((tmp_path / "provenance.json").read_text())["date"] == "2000-01-01"
    (tmp_path / "table.csv").write_text("method,tts_system\nno_vsl,2.0\n")  # new results: a new record
    assert json.loads(provenance.write(tmp_path, ["python", "-m", "x"]).read_text())["date"] != "2000-01-01"


def test_a_folder_without_a_record_is_named(tmp_path):
    with pytest.raises(FileNotFoundError, match="no provenance.json"):
        provenance.read(tmp_path)


def test_a_command_that_adds_results_to_a_folder_amends_its_record(tmp_path):
    (tmp_path / "table.csv").write_text("method,tts_system\nno_vsl,1.0\n")
    provenance.write(tmp_path, ["python", "-m", "dvs_rg.evaluate"], [1])
    (tmp_path / "targets.md").write_text("| a |\n")
    provenance.amend(tmp_path, ["python", "-m", "benchmarks.congested"])
    record = json.loads((tmp_path / "provenance.json").read_text())
    assert record["command"] == "python -m dvs_rg.evaluate" and record["seeds"] == [1]
    assert [s["command"] for s in record["then"]] == ["python -m benchmarks.congested"]
    assert record["digest"] == provenance.digest(tmp_path)
    provenance.amend(tmp_path, ["python", "-m", "benchmarks.congested"])  # nothing new: unchanged
    assert json.loads((tmp_path / "provenance.json").read_text()) == record


def test_a_paired_table_against_another_baseline_is_covered_by_the_folders_record(tmp_path):
    from dvs_rg.evaluation import paired

    rows = [("no_vsl", 1, 10.0), ("no_vsl", 2, 12.0), ("rule", 1, 9.0), ("rule", 2, 11.5), ("fixed", 1, 9.5),
            ("fixed", 2, 11.0)]  # fmt: skip
    columns = ["method", "run", "seed", *paired.COLUMNS]
    lines = [",".join(columns)] + [",".join([m, m, str(s), *[str(v)] * len(paired.COLUMNS)]) for m, s, v in rows]
    (tmp_path / "episodes.csv").write_text("\n".join(lines) + "\n")
    provenance.write(tmp_path, ["python", "-m", "dvs_rg.evaluate"], [1, 2])
    paired.main([str(tmp_path), "--baseline", "fixed"])
    record = json.loads((tmp_path / "provenance.json").read_text())
    assert (tmp_path / "paired_vs_fixed.md").is_file() and record["digest"] == provenance.digest(tmp_path)
    assert record["command"] == "python -m dvs_rg.evaluate" and len(record["then"]) == 1


@pytest.mark.parametrize("record", sorted(RESULTS.rglob(provenance.RECORD)), ids=lambda p: str(p.parent.relative_to(RESULTS)))
def test_a_committed_record_covers_its_folder_as_it_is(record):
    """A table edited by hand, or written after the record by a command that did not amend it,
    fails here: the record's digest is of other files."""
    assert json.loads(record.read_text()).get("digest") == provenance.digest(record.parent), (
        f"{record} covers other files than its folder holds: rerun the command that made them")
