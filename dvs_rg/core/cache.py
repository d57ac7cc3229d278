"""``python -m dvs_rg.cache show|clear [PART ...]``: what the cache holds, and emptying it.

The cache is :func:`dvs_rg.core.files.cache_dir`: ``$DVS_RG_CACHE``, else ``~/.cache/dvs-rg``.
It holds what every run rebuilds on demand, in four parts:

- ``networks/``: the built ``.net.xml`` of each scenario, keyed by its sources' hash (kB);
- ``demand/``: one five-hour route file per scenario variant and demand seed (about 3 MB
  each: most of the space; a few hundred MB after a study of many seeds);
- ``states/``: one warm-up state per variant and demand seed (about 100 kB each);
- ``native/``: the compiled per-second readings (:mod:`dvs_rg.sim.native`), one library
  per libsumo build and source (about 25 kB).

``clear`` removes those parts (all four, or the ones named) and nothing else in the
folder, so a mistaken ``$DVS_RG_CACHE`` cannot cost other files. Clearing is safe between
runs: the next run rebuilds what it needs (a demand file and a warm-up take a few seconds a
seed). Do not clear it under a running job, whose open network or state would vanish.
"""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

from dvs_rg.core.files import cache_dir

#: The cache's parts and what each holds.
PARTS: dict[str, str] = {
    "networks": "built .net.xml, one per scenario and sources' hash",
    "demand": "route files, one per scenario variant and demand seed",
    "states": "warm-up states, one per scenario variant and demand seed",
    "native": "the compiled per-second readings, one per libsumo build and source",
}


def part_usage(folder: Path) -> tuple[int, int]:
    """(entries, bytes) of one part: its sub-folders (one per key) and their files' total size."""
    if not folder.is_dir():
        return 0, 0
    entries = sum(1 for _ in folder.iterdir())
    size = sum(p.stat().st_size for p in folder.rglob("*") if p.is_file() and not p.is_symlink())
    return entries, size


def _size(size: int) -> str:
    """Bytes as kB, MB or GB (powers of 1000, as ``du --si``)."""
    for unit, scale in (("GB", 1e9), ("MB", 1e6)):
        if size >= scale:
            return f"{size / scale:.1f} {unit}"
    return f"{size / 1e3:.0f} kB"


def show(root: Path) -> str:
    """A table of the cache's parts: entries, size and what each holds; then the total."""
    lines = [f"cache: {root}  (set $DVS_RG_CACHE to move it)"]
    total = 0
    for name, what in PARTS.items():
        entries, size = part_usage(root / name)
        total += size
        lines.append(f"  {name + '/':<10} {entries:>5} entries {_size(size):>10}  {what}")
    lines.append(f"  total {_size(total)}; `python -m dvs_rg.cache clear` empties it (rebuilt on demand)")
    return "\n".join(lines)


def clear(root: Path, parts: list[str] | None = None) -> int:
    """Remove the named parts (default: all) of the cache at ``root``; the bytes freed."""
    freed = 0
    for name in parts or list(PARTS):
        folder = root / name
        freed += part_usage(folder)[1]
        if folder.is_dir():
            shutil.rmtree(folder)
    return freed


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m dvs_rg.cache", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("show", help="where the cache is, and the entries and size of each part")
    remove = sub.add_parser("clear", help="remove the cache's parts (all, or those named)")
    remove.add_argument("parts", nargs="*", metavar="PART", help=f"any of {', '.join(PARTS)} (default: all)")
    args = parser.parse_args(argv)
    unknown = [p for p in getattr(args, "parts", []) if p not in PARTS]
    if unknown:
        parser.error(f"unknown cache part {unknown[0]!r}: the parts are {', '.join(PARTS)}")
    root = cache_dir(create=False)
    if args.command == "show":
        print(show(root))
    else:
        freed = clear(root, args.parts)
        print(f"cleared {', '.join(args.parts or PARTS)} in {root}: {_size(freed)} freed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
