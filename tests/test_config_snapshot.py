"""Behaviour unchanged: every experiment composed on every scenario preset gives the config
it gave when this snapshot was taken (a hash per composition, ``tests/data/config_hashes.json``).

The defaults moved from the YAML files into their dataclasses (issue 22) with all 144
compositions identical; this test keeps a later refactor from changing one silently. A
deliberate change of a default updates the snapshot:
``python -m tests.test_config_snapshot --update``.
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from dvs_rg.config.schemas import register_configs

ROOT = Path(__file__).resolve().parents[1]
CONF = ROOT / "conf"
SNAPSHOT = Path(__file__).parent / "data" / "config_hashes.json"


def compositions() -> dict[str, str]:
    """``{overrides: sha256 of the resolved config}`` for the default and every experiment,
    each on its own scenario and on every preset."""
    register_configs()
    found = {}
    experiments = [None, *sorted(p.stem for p in (CONF / "experiment").glob("*.yaml"))]
    presets = [None, *sorted(p.stem for p in (CONF / "scenario").glob("*.yaml"))]
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        for exp in experiments:
            for preset in presets:
                overrides = ([f"+experiment={exp}"] if exp else []) + ([f"scenario={preset}"] if preset else [])
                cfg = compose("config", overrides=[*overrides, "out_dir=/x"])
                text = json.dumps(OmegaConf.to_container(cfg, resolve=True), sort_keys=True)
                found[" ".join(overrides) or "(defaults)"] = hashlib.sha256(text.encode()).hexdigest()[:16]
    return found


def test_every_composed_config_is_the_snapshots():
    want = json.loads(SNAPSHOT.read_text())
    got = compositions()
    changed = sorted(k for k in want.keys() & got.keys() if want[k] != got[k])
    assert not changed, f"these compositions changed: {changed[:8]} (a deliberate change: --update the snapshot)"
    assert got.keys() == want.keys(), f"new or gone: {sorted(got.keys() ^ want.keys())} (--update the snapshot)"


if __name__ == "__main__" and "--update" in sys.argv:
    SNAPSHOT.parent.mkdir(parents=True, exist_ok=True)
    SNAPSHOT.write_text(json.dumps(compositions(), indent=1, sort_keys=True) + "\n")
    print(f"wrote {SNAPSHOT}")
