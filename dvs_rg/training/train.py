"""Train a controller: ``python -m dvs_rg.train +experiment=rg`` (Hydra).

One iteration collects one episode per worker (per ``episodes_per_iteration``) from the
ParallelEnv and hands it to the learner (``algo.name``): PPO estimates advantages with
GAE, runs minibatch epochs and adapts λ; TD3/DDPG store it in their replay buffer and take
their gradient steps; DVS-Rule and no control only collect. A crashed or hung worker
restarts the workers and repeats the iteration (``env.max_worker_restarts``). Every
``eval_every`` iterations the deterministic policy runs on the held-out demand seeds;
every ``checkpoint_every`` iterations and at the end a checkpoint is written atomically,
and the policy of the best validation score so far (``logger.select``) goes to ``best.pt``.
``resume=PATH`` continues exactly where the checkpoint stopped: each iteration's demand
and sampling depend only on the seed and the iteration's index. A resume goes on in the
run's own folder and is checked before anything is written (:func:`~dvs_rg.training.resume_rules.check_resume`): a
run's experiment, seed and smoke are what it is; its other settings may change only with
``resume_with_changes=true``. Every run prints its folder when it starts and ends.

The config is composed and checked before torch, torchrl and SUMO load, and a resumed
checkpoint before torchrl and SUMO do (the run itself is :mod:`dvs_rg.training.run`): a bad
value is refused in about a second, and ``resume=auto`` of a finished run does nothing in
a few.
"""

from __future__ import annotations

import sys

if __name__ == "__main__":  # a typo in a config group is refused before torch loads (dvs_rg.training.cli)
    from dvs_rg.training.cli import check_groups

    check_groups(sys.argv[1:])

import dataclasses
from pathlib import Path

import hydra
from omegaconf import DictConfig, OmegaConf

from dvs_rg.config.schemas import TrainConfig, apply_smoke, register_configs, to_dataclass
from dvs_rg.core.distributed import ray_module
from dvs_rg.core.errors import CheckpointError, ConfigError, WorkerFailure, check_out_dir
from dvs_rg.core.processes import start_server
from dvs_rg.core.stopping import stops_cleanly
from dvs_rg.training.resume_rules import check_resume
from dvs_rg.training.run_folders import adopt_hydra_output, hydra_output_dir, iterations, remove_if_empty, say

register_configs()


def run(cfg: DictConfig) -> dict:
    """Train with a composed config; returns the last history record.

    ``resume=PATH`` continues the checkpoint in PATH (a folder or its ``checkpoint.pt``) in
    its own folder; ``resume=auto`` continues the run folder's own checkpoint if there is
    one (a sweep re-run then finishes what a crash left and skips finished runs). A resume
    checks the checkpoint, the run's identity and settings
    (:func:`~dvs_rg.training.resume_rules.check_resume`) and the budget before it writes anything; a refusal is a :class:`ConfigError` or
    :class:`CheckpointError` that leaves the run folder as it was.
    """
    typed = to_dataclass(cfg)
    if typed.smoke:
        typed = apply_smoke(typed)
    if typed.env.collector == "ray":
        ray_module("env.collector=ray")  # without the [ray] extra: one clear error, nothing written
    if typed.resume == "auto":
        own = Path(typed.out_dir) / "checkpoint.pt"
        typed = dataclasses.replace(typed, resume=str(own) if own.exists() else None)
    resumed, changed = None, []
    if typed.resume:  # a resumed run goes on in its own folder, TensorBoard curves included
        typed, resumed, changed = _resume(typed)
        if resumed["iteration"] >= typed.algo.iterations:
            say(f"run folder: {typed.out_dir} is complete ({iterations(resumed['iteration'])}): nothing to do")
            return resumed["history"][-1]
    check_out_dir(Path(typed.out_dir), "out_dir")
    if typed.env.collector != "ray":  # Ray's actors are not forked from it
        start_server()  # the workers' forkserver imports torch beside this process
    from dvs_rg.training.run import train  # torchrl and SUMO load for a run that passed every check

    return train(typed, resumed, changed)


def _resume(typed: TrainConfig) -> tuple[TrainConfig, dict, list[str]]:
    """The config moved to the checkpoint's folder, the checkpoint, and the settings it
    changes (``resume_with_changes=true``); a checkpoint that cannot be read, another run's,
    or an archived one with iterations left is refused before anything is written."""
    from dvs_rg.training.archive import ARCHIVED
    from dvs_rg.training.checkpoint import (
        load_checkpoint,  # torch loads once a checkpoint file is there to read
    )

    where = typed.resume
    folder = Path(where)
    try:
        resumed = load_checkpoint(folder, resume=True)  # fails clearly before SUMO starts
    except CheckpointError as exc:
        text = str(exc)  # named as typed: resume=PATH ...
        raise CheckpointError(text if text.startswith("resume=") else f"resume={text}") from None
    changed = check_resume(where, resumed["config"], typed)
    typed = dataclasses.replace(typed, out_dir=str((folder if folder.is_dir() else folder.parent).absolute()))
    adopt_hydra_output(Path(typed.out_dir))
    if resumed["iteration"] < typed.algo.iterations and resumed.get(ARCHIVED):
        raise CheckpointError(
            f"resume={where}: the run was archived once finished (python -m dvs_rg.archive): its "
            f"learner state is gone, so it cannot train on to {typed.algo.iterations} iterations; "
            "start a new run"
        )
    return typed, resumed, changed


@hydra.main(version_base="1.3", config_path="../../conf", config_name="config")
def main(cfg: DictConfig) -> None:
    """``python -m dvs_rg.train``: bad input is one ``error:`` line (exit 2), no traceback;
    Ctrl-C or SIGTERM closes the workers and says how to go on (exit 130 or 143)."""
    OmegaConf.resolve(cfg)
    try:
        with stops_cleanly("the run folder keeps its last checkpoint; the same command with resume=auto goes on from it"):
            run(cfg)
    except (ConfigError, CheckpointError) as exc:
        remove_if_empty(hydra_output_dir())  # a refused job leaves no folder behind
        print(f"error: {exc}", file=sys.stderr)
        sys.exit(2)
    except WorkerFailure as exc:
        print(f"error: {exc}", file=sys.stderr)
        sys.exit(3)


if __name__ == "__main__":
    main()
