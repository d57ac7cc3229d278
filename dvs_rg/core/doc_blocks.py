"""Tables in the docs that are copies of committed result files, kept equal to them.

A block in a Markdown page::

    <!-- from benchmarks/results/reproduction/comparison.md -->
    ...the file's text...
    <!-- end -->

holds the named file's text. ``python -m dvs_rg.core.doc_blocks`` rewrites every block of the
README and ``docs/`` from its file (after a study is regenerated), ``--check`` lists the
blocks that differ (``tests/test_headlines.py`` fails on any), so no table in the docs is
typed by hand or left from an older run.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
#: The pages whose blocks are kept.
PAGES = ("README.md", "docs/RESULTS.md", "docs/METRICS.md", "docs/GUIDE.md",
         *sorted(str(p.relative_to(ROOT)) for p in (ROOT / "docs").glob("*/*.md")))
BLOCK = re.compile(r"(<!-- from (?P<file>\S+) -->\n)(?P<body>.*?)(<!-- end -->)", re.S)


def blocks(text: str) -> list[tuple[str, str]]:
    """``(file, body)`` of every block in ``text``."""
    return [(m["file"], m["body"]) for m in BLOCK.finditer(text)]


def synced(text: str, root: Path = ROOT) -> str:
    """``text`` with every block's body replaced by its file's text."""

    def body(m: re.Match) -> str:
        content = (root / m["file"]).read_text()
        return m.group(1) + content + ("" if content.endswith("\n") else "\n") + m.group(4)

    return BLOCK.sub(body, text)


def stale(root: Path = ROOT) -> list[str]:
    """``page: file`` for every block that differs from its file (or whose file is missing)."""
    out = []
    for page in PAGES:
        text = (root / page).read_text()
        for file, body in blocks(text):
            path = root / file
            if not path.is_file():
                out.append(f"{page}: {file} (no such file)")
            elif body.rstrip("\n") != path.read_text().rstrip("\n"):
                out.append(f"{page}: {file}")
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m dvs_rg.core.doc_blocks", description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true", help="list the blocks that differ; exit 1 if any")
    args = parser.parse_args(argv)
    if args.check:
        found = stale()
        print("\n".join(found) or "every block equals its file")
        return 1 if found else 0
    for page in PAGES:
        path = ROOT / page
        text = path.read_text()
        new = synced(text)
        if new != text:
            path.write_text(new)
            print(f"rewrote the blocks of {page}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
