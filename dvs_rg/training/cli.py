"""What ``python -m dvs_rg.train`` refuses before Hydra starts: an unknown config-group
option (``+experiment=rgg``, ``scenario=lanedrp``), named in one line with the options there
are (Hydra's own refusal is a paragraph). The check of every key, type and value is Hydra's
and the schemas' (:mod:`dvs_rg.config.schemas`), also before torch loads.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

CONF = Path(__file__).resolve().parents[2] / "conf"
#: ``[+]GROUP=OPTION`` (``faults@env.faults=...`` too); a dotted key (``algo.lr=``) is not a group.
GROUP = re.compile(r"^\+{0,2}(?P<group>[a-z_]+)(?:@[\w.]+)?=(?P<option>[^,\s]+)$")


def unknown_option(argv: list[str]) -> str | None:
    """The first override that picks a group option no YAML file holds, worded; else None."""
    for arg in argv:
        m = GROUP.match(arg)
        if not m or not (CONF / m["group"]).is_dir() or m["option"] in ("null", "???"):
            continue
        if not (CONF / m["group"] / f"{m['option']}.yaml").is_file():
            known = sorted(p.stem for p in (CONF / m["group"]).glob("*.yaml"))
            return f"{arg} is not allowed: {m['group']} is one of {known} (conf/{m['group']}/)"
    return None


def check_groups(argv: list[str]) -> None:
    """Exit with one ``error:`` line (status 2) on an unknown group option in ``argv``."""
    if "-m" in argv or "--multirun" in argv:  # a sweep's values are lists: Hydra checks each
        return
    message = unknown_option(argv)
    if message:
        print(f"error: {message}", file=sys.stderr)
        sys.exit(2)
