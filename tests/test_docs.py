"""The project's own docs: complete for what they define, and nothing points outside the
repository."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

from dvs_rg.sim.config import SimConfig
from dvs_rg.sim.metrics import METRIC_NAMES

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
#: What pointed outside the repository: the spec folder beside it and the paper's source.
OUTSIDE = ("../" + "shared", "shared" + "/METRICS", "shared" + "/SCENARIO", "paper/" + "dvs-rg-paper")


def tracked_text_files() -> list[Path]:
    """Tracked sources, configs and docs; committed result records are data, not pointers."""
    names = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True)
    keep = (".py", ".md", ".yaml", ".cfg", ".toml", ".xml", "Makefile", ".gitignore")
    return [
        ROOT / n
        for n in names.stdout.splitlines()
        if n.endswith(keep) and not n.startswith("benchmarks/results/") and (ROOT / n).is_file()
    ]


def test_nothing_in_the_repository_points_outside_it():
    files = tracked_text_files() + [ROOT / "README.md", *DOCS.glob("*.md")]
    assert len(files) > 50
    for path in files:
        text = path.read_text(errors="replace")
        for needle in OUTSIDE:
            assert needle not in text, f"{path.relative_to(ROOT)} names {needle!r}"


def test_every_relative_link_of_the_readme_and_the_docs_resolves():
    for doc in [ROOT / "README.md", *DOCS.glob("*.md")]:
        for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", doc.read_text()):
            if re.match(r"[a-z]+://", target):
                continue
            assert (doc.parent / target).exists(), f"{doc.name} links {target}"


def test_metrics_doc_defines_every_metric_with_its_unit():
    text = (DOCS / "METRICS.md").read_text()
    rows = dict(re.findall(r"^\| `(\w+)` \| ([^|]+) \|", text, flags=re.M))
    assert set(METRIC_NAMES) <= set(rows), set(METRIC_NAMES) - set(rows)
    assert rows["tts_system"].strip() == "veh·h" and rows["tst"].strip() == "veh·s"
    for term in ("v_MA", "ttc_threshold", "v_c_min", "reward_form", "leader_lookahead"):
        assert term in text, term


def test_scenario_doc_names_every_preset_and_the_episode_defaults():
    text = (DOCS / "SCENARIO.md").read_text()
    for preset in sorted(p.stem for p in (ROOT / "conf" / "scenario").glob("*.yaml")):
        assert f"| `{preset}` |" in text, preset
    c = SimConfig()
    for value in (c.window_begin, c.window_end, c.warmup_begin, c.control_interval, c.v_min, c.v_max):
        assert str(value) in text, value
    for field in ("demand_scale", "onramp_scale", "offramp_share", "heavy_share", "driver"):
        assert f"`{field}`" in text, field
