"""Every headline figure in the README and the results page comes from a committed file:
its tables are copies of result files (:mod:`dvs_rg.core.doc_blocks`), and every figure with a
confidence interval in the prose is found in a committed result table."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from dvs_rg.core import doc_blocks

ROOT = Path(__file__).resolve().parents[1]
NUMBER = r"[+\-−]?\d+(?:\.\d+)?"
#: A figure with its CI: ``−14.28 veh·h [−15.97, −12.59]``, ``+3.7 % [+0.4, +7.0]``.
FIGURE = re.compile(rf"({NUMBER})(?: %| veh·h)? \[({NUMBER})(?: %)?, ({NUMBER})(?: %)?\]")
#: The sections whose prose figures are checked: the README's results, and the results
#: page's sections of the studies regenerated on the exact action path.
SECTIONS = [
    ("README.md", "## Results"),
    ("docs/results/reproducibility.md", "## Results that hold twice"),
    ("docs/results/feedback.md", "## Does reading the traffic pay? A peak that comes and goes (`make state-dependent-peak`)"),
    ("docs/results/table2.md", "## Reproducing Table II"),
    ("docs/results/learning.md", "## Learning with the defaults"),
    ("docs/results/table2.md", "### Robustness to sensor faults (`make robustness`)"),
    ("docs/results/congested.md", "### Results on the 24 test seeds"),
    ("docs/results/congested.md", "### Started as the whole-box plan (issue 35, `make congested-plan`)"),
    ("docs/results/congested.md", "### Tuning (`python -m dvs_rg.tune`)"),
    ("docs/results/congested.md", "### Robustness to sensor faults on the congested preset"),
    ("docs/results/paper_merge.md", "## The congested settings on the paper's merge"),
]


def _norm(text: str) -> str:
    return text.replace("−", "-")


def _triples(text: str) -> set[tuple[str, str, str]]:
    return {tuple(_norm(g) for g in m.groups()) for m in FIGURE.finditer(text)}


def _committed() -> set[tuple[str, str, str]]:
    """Every figure with a CI in a committed result table (Markdown) of benchmarks/results."""
    found: set[tuple[str, str, str]] = set()
    for path in (ROOT / "benchmarks/results").rglob("*.md"):
        found |= _triples(path.read_text())
    return found


def _section(page: str, heading: str) -> str:
    text = (ROOT / page).read_text()
    start = text.index("\n" + heading) + 1
    level = len(heading.split(" ")[0])
    rest = text[start + len(heading):]
    end = re.search(rf"^#{{1,{level}}} ", rest, re.M)  # the next heading of this level or above
    return heading + (rest if end is None else rest[: end.start()])


def test_every_table_copied_into_the_docs_equals_its_committed_file():
    assert doc_blocks.stale() == []


@pytest.mark.parametrize("page, heading", SECTIONS)
def test_every_figure_with_a_ci_in_the_headlines_is_a_committed_one(page, heading):
    figures = _triples(_section(page, heading))
    assert figures, f"{page}: no figure with a CI under {heading!r}"
    missing = sorted(figures - _committed())
    assert not missing, f"{page}, {heading!r}: figures in no committed result table: {missing}"


def test_a_figure_typed_by_hand_is_caught():
    assert ("-14.27", "-15.97", "-12.59") not in _committed()
    assert _triples("saves −14.27 veh·h [−15.97, −12.59] a seed") == {("-14.27", "-15.97", "-12.59")}
    synced = doc_blocks.synced("<!-- from README.md -->\nold\n<!-- end -->\n")
    assert synced.startswith("<!-- from README.md -->\n# dvs-rg")
