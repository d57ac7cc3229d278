"""A learned policy posts the same limits on every CPU: float64 and a 0.01 m/s grid
(:mod:`dvs_rg.rollout.action_path`), named in the journal's keys and records."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from dvs_rg.core.errors import ConfigError
from dvs_rg.evaluation.methods import load_run
from dvs_rg.rollout import action_path
from dvs_rg.rollout.action_path import ACTION_PATH, LIMIT_RESOLUTION, ExactActor, exact_actor
from dvs_rg.rollout.journal import EpisodeJournal, episode_key, policy_id

ROOT = Path(__file__).resolve().parents[1]
RUN = ROOT / "benchmarks/results/reproduction/training/rg_seed1"
#: PyTorch's and MKL's portable kernels instead of the ones this CPU's instruction set picks.
PORTABLE = {"ATEN_CPU_CAPABILITY": "default", "MKL_ENABLE_INSTRUCTIONS": "SSE4_2"}

ACTIONS = """
import sys
from pathlib import Path
from tests.test_action_path import first_actions
print([a.tolist() for a in first_actions(Path(sys.argv[1]))])
"""


def first_actions(run: Path) -> tuple[torch.Tensor, torch.Tensor]:
    """The limits a run's policy posts on the first observations of demand seed 20007
    (float64, every bit kept): raw, and through the exact path."""
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    from dvs_rg.evaluation.methods import spec_window
    from dvs_rg.rollout.runner import episode_env

    method = load_run(run)
    env = episode_env(spec_window(method.env_cfg), [20007])
    try:
        td = env.reset()
        with set_exploration_type(ExplorationType.DETERMINISTIC), torch.no_grad():
            # the observations of the first interval, and slightly moved ones: many actions
            obs = td["lane_nodes"]
            batch = torch.stack([obs * (1 + 0.01 * k) for k in range(64)])
            td = td.expand(64).clone()
            td["lane_nodes"] = batch
            raw = method.policy(td.clone())["action"].double()
            return raw, exact_actor(method.policy, env)(td.clone())["action"].double()
    finally:
        env.close()


def _in_subprocess(env: dict) -> list:
    """``[raw, exact]`` limits, computed in a process with the environment variables ``env``."""
    out = subprocess.run([sys.executable, "-c", ACTIONS, str(RUN)],
                         cwd=ROOT, env={**os.environ, **env}, capture_output=True, text=True, timeout=300)  # fmt: skip
    assert out.returncode == 0, out.stderr[-2000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.sumo
def test_the_exact_path_posts_the_same_limits_with_other_cpu_kernels_and_the_raw_one_does_not():
    # the planted difference: the raw float32 actor's limits move in their last bits with
    # the kernels, which is what made the committed Table II rows differ between machines
    (raw, exact), (raw_portable, exact_portable) = _in_subprocess({}), _in_subprocess(PORTABLE)
    assert raw != raw_portable
    assert exact == exact_portable
    limits = torch.tensor(exact)
    assert torch.allclose(limits / LIMIT_RESOLUTION, (limits / LIMIT_RESOLUTION).round(), atol=1e-3)


def test_exact_actor_rounds_to_the_grid_and_keeps_the_bounds():
    class Linear(torch.nn.Module):
        in_keys, out_keys = ["x"], ["action"]

        def __init__(self):
            super().__init__()
            self.w = torch.nn.Parameter(torch.ones(()))

        def forward(self, td):
            td.set("action", td.get("x") * self.w)
            return td

    from tensordict import TensorDict

    actor = ExactActor(Linear(), torch.tensor([13.0]), torch.tensor([30.0]))
    td = actor(TensorDict({"x": torch.tensor([[12.0], [17.123456], [29.996], [31.0]])}, [4]))
    assert td["action"].dtype == torch.float32
    assert td["action"].flatten().tolist() == pytest.approx([13.0, 17.12, 30.0, 30.0])
    with pytest.raises(ValueError, match="resolution=0"):
        ExactActor(Linear(), torch.tensor([13.0]), torch.tensor([30.0]), resolution=0)


def test_a_learned_policys_key_names_the_action_path(monkeypatch):
    module = torch.nn.Linear(2, 2)
    before = episode_key("rg_seed0", module, "env", 20001, None)
    assert policy_id(module).endswith(f"@{ACTION_PATH}")
    monkeypatch.setattr("dvs_rg.rollout.journal.ACTION_PATH", "another-path")
    assert episode_key("rg_seed0", module, "env", 20001, None) != before
    # controllers and no control keep their keys: the committed episode caches stay valid
    assert policy_id(None) == "no_vsl"
    assert "@" not in policy_id(torch.nn.Module())


def test_a_journal_of_another_action_path_is_refused_in_one_line(tmp_path):
    journal = EpisodeJournal(tmp_path / "episodes.partial.jsonl")
    journal.add("k1", {"seed": 20001, "tts_system": 1.0})
    assert json.loads(journal.path.read_text())["action_path"] == ACTION_PATH
    assert EpisodeJournal(journal.path).resumed == 1
    with journal.path.open("a") as f:
        f.write(json.dumps({"key": "k2", "action_path": "float32-v0", "row": {}}) + "\n")
    with pytest.raises(ConfigError, match="action path 'float32-v0', not this code's") as info:
        EpisodeJournal(journal.path)
    assert "\n" not in str(info.value)
    assert action_path.ACTION_PATH in str(info.value)
