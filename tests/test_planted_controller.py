"""Adding a controller that does not learn is its module, its registry line and its YAML
(issue 36): a planted controller, written to a folder outside the package and registered
with :func:`dvs_rg.config.controllers.register`, appears in ``evaluate``'s command line and
table, in ``replay`` and as a headroom row with a column of its own, and its
``conf/algo/hold.yaml`` (in a folder on Hydra's search path) composes and trains, with no
other change."""

from __future__ import annotations

import csv
import json
import sys
import textwrap
from dataclasses import dataclass

import pytest

from dvs_rg.config import controllers
from dvs_rg.config.algo_configs import ControllerConfig
from dvs_rg.config.schemas import EnvConfig

#: The planted controller's module: every controlled lane at ``config.limit``.
MODULE = textwrap.dedent(
    """
    import torch


    class Hold:
        def __init__(self, layout, v_min, v_max, config):
            self.action = torch.full((len(layout.controlled_lanes),), config.limit)

        def __call__(self, td):
            td["action"] = self.action.expand(*td.batch_size, self.action.shape[-1]).clone()
            return td
    """
)


@dataclass
class HoldConfig:
    limit: float = 20.0


@dataclass
class HoldSchema(HoldConfig, ControllerConfig):
    """``algo`` for the planted controller: its setting beside a controller's run settings."""

    NAMES = ("hold",)
    SCHEMA = "hold_schema"
    name: str = "hold"


#: Its YAML, as ``conf/algo/hold.yaml`` would hold it.
YAML = "defaults:\n  - hold_schema\n  - _self_\nname: hold\nlimit: 17.5\n"


@pytest.fixture
def planted(tmp_path, monkeypatch):
    """The ``hold`` controller, registered for one test (the registry restored after it)."""
    (tmp_path / "planted_hold.py").write_text(MODULE)
    monkeypatch.syspath_prepend(str(tmp_path))
    saved, saved_specs = dict(controllers.VARIANTS), dict(controllers.CONTROLLERS)
    controllers.register(
        controllers.ControllerSpec("hold", "Hold", HoldSchema, HoldConfig, build="planted_hold:Hold",
                                   variants={"hold": HoldConfig}, headroom={"hold": controllers.HeadroomRow("Hold")})
    )  # fmt: skip
    yield "hold"
    controllers.VARIANTS.clear()
    controllers.VARIANTS.update(saved)
    controllers.CONTROLLERS.clear()
    controllers.CONTROLLERS.update(saved_specs)
    sys.modules.pop("planted_hold", None)


def test_a_planted_controller_is_evaluated(planted, tmp_path, short_config, monkeypatch):
    from dvs_rg.evaluation import evaluate as evaluate_module
    from dvs_rg.evaluation.evaluate_cli import parse
    from dvs_rg.evaluation.methods import variant_policy

    _, args = parse(["--out", str(tmp_path / "eval"), "--controller", "hold"])
    assert args.controller == ["hold"]
    with pytest.raises(SystemExit):
        parse(["--out", str(tmp_path / "eval"), "--controller", "holdd"])
    monkeypatch.setattr(evaluate_module, "baseline_env", lambda runs: EnvConfig(sim=short_config))
    evaluate_module.evaluate([], [20001], tmp_path / "eval", controllers=[(v, variant_policy(v)) for v in args.controller])
    with open(tmp_path / "eval" / "episodes.csv") as f:
        rows = {r["method"]: r for r in csv.DictReader(f)}
    assert set(rows) == {"no_vsl", "rule", "hold"}
    assert float(rows["hold"]["tts_system"]) != float(rows["no_vsl"]["tts_system"])  # its limits changed the traffic


def test_a_planted_controller_is_replayed(planted, capsys):
    from dvs_rg.evaluation.replay import replay, resolve

    out = replay(resolve("hold"), seed=20001, window_end=3120, progress=False)
    assert out["rows"] and all(abs(v - 20.0) < 1e-6 for r in out["rows"] for v in r["limits"])


def test_a_planted_controller_is_a_headroom_row(planted, tmp_path, short_config):
    from dvs_rg.studies.headroom import Study
    from dvs_rg.studies.headroom_cli import Budget
    from dvs_rg.studies.headroom_summary import headline_table

    budget = Budget(fixed=2, fixed_sobol=1, piecewise=2, piecewise_sobol=1, corners=0, feedback=1,
                    per_seed_seeds=1, per_seed_evals=2, segments=2)  # fmt: skip
    study = Study("short", EnvConfig(sim=short_config), {"window_end": 3120}, tmp_path, budget, val_seeds=[10001],
                  test_seeds=[20001, 20002], objectives=("efficiency",), kinds=("feedback",), jobs=1,
                  progress=False)  # fmt: skip
    rows = study.run()
    assert [r["method"] for r in rows] == ["rule", "mtfc_uniform", "mtfc_lanes", "switch", "hold"]
    hold = rows[-1]
    assert hold["evaluations"] == 0 and "gains" not in hold  # untuned: run as it is
    assert study.factory_of(hold) is not None
    table = headline_table([{**r, "scenario": "short"} for r in rows], [])
    assert "Hold" in [c.strip() for c in table.splitlines()[0].split("|")]  # a column of its own


def test_a_planted_controllers_yaml_composes_and_trains(planted, tmp_path):
    from pathlib import Path

    from hydra import compose, initialize_config_dir

    from dvs_rg.config.schemas import register_configs, to_dataclass
    from dvs_rg.training.train import run

    (tmp_path / "conf" / "algo").mkdir(parents=True)
    (tmp_path / "conf" / "algo" / "hold.yaml").write_text(YAML)
    register_configs()
    conf = Path(__file__).resolve().parents[1] / "conf"
    with initialize_config_dir(str(conf), version_base="1.3"):
        search = f"hydra.searchpath=[file://{tmp_path / 'conf'}]"
        cfg = compose("config", ["algo=hold", search, f"out_dir={tmp_path / 'run'}", "smoke=true"])
    typed = to_dataclass(cfg)
    assert isinstance(typed.algo, HoldSchema) and typed.algo.limit == 17.5  # the YAML's value, not the default
    run(cfg)
    history = json.loads((tmp_path / "run" / "history.json").read_text())
    assert history[-1]["eval"]["tts_system"] > 0
    assert history[-1]["train"]["limit_mean"] == pytest.approx(17.5)  # it posted the YAML's limit
