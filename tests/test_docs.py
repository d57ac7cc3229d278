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
    files = tracked_text_files() + [ROOT / "README.md", *DOCS.rglob("*.md")]
    assert len(files) > 50
    for path in files:
        text = path.read_text(errors="replace")
        for needle in OUTSIDE:
            assert needle not in text, f"{path.relative_to(ROOT)} names {needle!r}"


def test_every_relative_link_of_the_readme_and_the_docs_resolves():
    for doc in [ROOT / "README.md", *DOCS.rglob("*.md")]:
        for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", doc.read_text()):
            if re.match(r"[a-z]+://", target):
                continue
            assert (doc.parent / target).exists(), f"{doc.name} links {target}"


def anchors(doc: Path) -> set[str]:
    """The anchors GitHub gives the headings of ``doc`` (lower case, punctuation dropped)."""
    headings = re.findall(r"^#+ (.+)$", re.sub(r"^```.*?^```", "", doc.read_text(), flags=re.S | re.M), flags=re.M)
    return {re.sub(r"[^\w\- ]", "", h.strip().lower()).replace(" ", "-") for h in headings}


def test_every_link_to_a_section_names_a_heading_that_is_there():
    for doc in [ROOT / "README.md", *DOCS.rglob("*.md")]:
        for target, anchor in re.findall(r"\]\(([^)#\s]*)#([^)\s]+)\)", doc.read_text()):
            page = (doc.parent / target) if target else doc
            if page.suffix == ".md":
                assert anchor in anchors(page), f"{doc.name} links {target}#{anchor}: no such heading"


def test_the_readme_is_a_short_guide():
    """At most about 300 lines (issue 23): the detail is in docs/GUIDE.md, the results in
    docs/RESULTS.md."""
    assert len((ROOT / "README.md").read_text().splitlines()) <= 300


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


#: Checks of programming errors inside the package (shapes, internal arguments), not of a
#: user's input: docs/checks.md lists the rest.
INTERNAL_CHECKS = {
    "corner_groups", "free_speed", "old_log_prob", "beta_low, beta_high", "entropy_coeff", "critic_coeff",
    "samples_mc_entropy", "action_spec", "action_spec.shape", "adjacency.shape", "in_features", "out_features",
    "mlp widths", "encoder.flatten", "episode span", "algo.advantage=paired batch", "env.reward weights",
    "v_low, v_mid", "fixed limits",
}  # fmt: skip


def test_checks_md_lists_every_check_of_a_users_input():
    import ast

    doc = (DOCS / "checks.md").read_text()
    missing = []
    for path in sorted((ROOT / "dvs_rg").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if not (isinstance(node, ast.Call) and getattr(node.func, "id", None) == "check" and len(node.args) >= 2):
                continue
            key = node.args[1]
            if not (isinstance(key, ast.Constant) and isinstance(key.value, str)) or key.value in INTERNAL_CHECKS:
                continue
            name = key.value.lstrip("-")
            if name not in doc and name.split(".")[-1].replace("-", "_") not in doc:
                missing.append(f"{path.relative_to(ROOT)}: {key.value}")
    assert not missing, f"checks not in docs/checks.md: {missing}"
