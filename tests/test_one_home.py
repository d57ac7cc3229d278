"""One home for every default and every seed split (issue 22): the group YAMLs name only
what differs from their dataclass, and no module spells a seed range of its own."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import pytest
import yaml

from dvs_rg.config import metric_registry, seeds
from dvs_rg.config import schemas as config
from dvs_rg.envs.episodes import DemandSchedule
from dvs_rg.sim.config import SimConfig

ROOT = Path(__file__).resolve().parents[1]
CONF = ROOT / "conf"
#: Each config group and the dataclass that holds its defaults.
SCHEMAS = {"algo": config.AlgoConfig, "model": config.ModelConfig, "env": config.EnvConfig,
           "logger": config.LoggerConfig, "scenario": SimConfig}  # fmt: skip
#: Keys a group file may restate: the option's identity.
IDENTITY = {"algo": {"name"}, "scenario": {"scenario"}}


def restated(cls, data: dict, prefix: str = ""):
    """The keys of ``data`` whose value equals ``cls``'s default (nested dataclasses too)."""
    known = {f.name: f for f in dataclasses.fields(cls)}
    for key, value in data.items():
        assert key in known, f"{prefix}{key} is not a field of {cls.__name__}"
        f = known[key]
        default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
        if dataclasses.is_dataclass(default) and isinstance(value, dict):
            yield from restated(type(default), value, f"{prefix}{key}.")
        elif value == default:
            yield f"{prefix}{key}"


@pytest.mark.parametrize("path", sorted(p for g in SCHEMAS for p in (CONF / g).glob("*.yaml")), ids=str)
def test_a_group_file_names_only_what_differs_from_its_dataclass(path):
    group = path.parent.name
    data = yaml.safe_load(path.read_text()) or {}
    schema = SCHEMAS[group]
    if group == "algo":  # each algorithm's own schema, which the file's defaults list names
        by_key = {key: cls for cls, key in config.schema_keys().items()}
        named = [d for d in data.pop("defaults", []) if d in by_key]
        assert len(named) == 1, f"{path.relative_to(ROOT)} names none of {sorted(by_key)} in its defaults"
        schema = by_key[named[0]]
    twice = [k for k in restated(schema, data) if k not in IDENTITY.get(group, set())]
    assert not twice, f"{path.relative_to(ROOT)} restates the defaults of {schema.__name__}: {twice}"


def test_the_check_catches_a_restated_default():
    assert list(restated(config.PPOConfig, {"gamma": 0.99, "lr": 1.0})) == ["gamma"]
    assert list(restated(config.EnvConfig, {"sim": {"v_min": 12.88}, "num_workers": 4})) == ["sim.v_min"]


#: A seed range or list spelled in code: range(10001, ...), [20001, 20002, ...].
SPELLED = re.compile(r"range\(\s*[12]000\d|\[\s*[12]000\d\s*,")


def test_no_module_spells_a_seed_split_of_its_own():
    files = [*(ROOT / "dvs_rg").rglob("*.py"), *(ROOT / "benchmarks").glob("*.py")]
    offenders = [str(p.relative_to(ROOT)) for p in files
                 if p.name != "seeds.py" and SPELLED.search(p.read_text())]  # fmt: skip
    assert not offenders, f"seed splits spelled outside dvs_rg/config/seeds.py: {offenders}"


def test_every_configured_validation_set_is_a_prefix_of_the_split():
    for path in CONF.rglob("*.yaml"):
        for found in re.findall(r"eval_demand_seeds:\s*\[([^\]]*)\]", path.read_text()):
            listed = tuple(int(s) for s in found.split(","))
            assert listed == seeds.first_validation(len(listed)), path
    assert tuple(config.EnvConfig().eval_demand_seeds) == seeds.TRAIN_VALIDATION


def test_the_splits_are_disjoint_and_training_never_draws_a_held_out_seed():
    held_out = set(seeds.first_validation(seeds.SPLIT_SIZE)) | set(seeds.first_test(seeds.SPLIT_SIZE))
    assert len(held_out) == 2 * seeds.SPLIT_SIZE
    for base in range(64):  # run seeds 0-63, every demand of their pools
        schedule = DemandSchedule(pool=16, base=base)
        assert not {schedule.next_seed() for _ in range(16)} & held_out
    with pytest.raises(Exception, match="test seeds"):
        seeds.first_test(0)


def test_every_episode_metric_is_registered_once_and_documented():
    from dvs_rg.sim.metrics import METRIC_NAMES

    # what an episode reports is what every table shows (teleports and clipped actions are
    # diagnostics, 0 in every committed run)
    assert set(metric_registry.EPISODE) == set(METRIC_NAMES) - {"teleports", "clipped_actions"}
    doc = (ROOT / "docs" / "METRICS.md").read_text()
    for m in metric_registry.METRICS.values():
        if m.name != "return":
            assert f"| `{m.name}` | {m.unit} |" in doc, f"docs/METRICS.md's table lacks {m.name} in {m.unit}"
    assert metric_registry.SELECT == {"return": 1.0, "tts_system": -1.0}
    assert set(metric_registry.HIGHER_IS_BETTER) == {"return", "bt", "trips"}
    assert dict(metric_registry.BOX_METRICS)["tst"] == "TST (veh·s)"


def test_no_module_keeps_a_metric_list_of_its_own():
    # a view may pick a few metrics by name (replay's running ones, the robustness table's);
    # a list of (nearly) all of them, which a new metric would have to join, lives in the
    # registry alone
    names = set(metric_registry.COLUMNS)
    tuples = re.compile(r"\(([^()]*)\)")
    offenders = []
    for path in [*(ROOT / "dvs_rg").rglob("*.py"), *(ROOT / "benchmarks").glob("*.py")]:
        if path.name == "metric_registry.py":
            continue
        for body in tuples.findall(path.read_text()):
            items = {s.strip().strip("\"'") for s in body.split(",")}
            if len(items & names) >= 8:
                offenders.append(str(path.relative_to(ROOT)))
    assert not offenders, f"metric lists outside dvs_rg/config/metric_registry.py: {offenders}"


def test_a_controller_is_one_registry_entry(monkeypatch, tmp_path):
    """A new controller that does not learn, registered once, is built on a real scenario's
    layout and runs an episode through the one runner (a planted constant: every lane at
    20 m/s, which the episode must post)."""
    from dataclasses import dataclass as dc

    from dvs_rg.config import controllers
    from dvs_rg.config.schemas import EnvConfig
    from dvs_rg.evaluation.methods import variant_policy
    from dvs_rg.rollout.runner import run_episodes

    @dc
    class HoldConfig:
        limit: float = 25.0

    from tests.test_planted_controller import MODULE  # the planted controller's module, written once

    (tmp_path / "hold_controller.py").write_text(MODULE)
    monkeypatch.syspath_prepend(str(tmp_path))
    spec = controllers.ControllerSpec("hold", "Hold", "hold", HoldConfig, "hold_controller:Hold", {"hold": HoldConfig})
    monkeypatch.setitem(controllers.CONTROLLERS, "hold", spec)
    monkeypatch.setitem(controllers.VARIANTS, "hold", ("hold", HoldConfig))
    sim = SimConfig(window_end=3060)
    speeds: list = []
    factory = variant_policy("hold", limit=20.0)
    assert factory.config == HoldConfig(20.0)
    row = run_episodes(factory, EnvConfig(sim=sim), [20001], speeds)[0]
    free = run_episodes(None, EnvConfig(sim=sim), [20001])[0]
    assert row["tts_system"] != free["tts_system"]  # the held limits changed the traffic
    with pytest.raises(Exception, match="controller 'holdd' is not allowed"):
        variant_policy("holdd")
