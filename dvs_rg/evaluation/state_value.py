"""What reading the state is worth to a policy: the policy minus its own constant projection.

``python -m dvs_rg.state_value POLICY_OR_RUN [--validation S ...] [--test-seeds S ...] [--sampled] [--jobs 2] [--episodes JOURNAL] [--out FILE]``

A policy whose limits do not move is an open-loop plan, whatever its state. This tool

1. replays the policy (evaluation's action path) on the validation seeds and takes its
   **constant projection**: the mean limit it posts on each lane over those episodes
   (on the 0.01 m/s grid), with the std of each lane's limit within an episode;
2. scores the policy and the projection, held all episode, on the test seeds, paired:
   ``policy_minus_projection`` (``tts_system`` and the other metrics, 95 % CIs). Below zero:
   the state is worth something; a tie: the state did nothing.
3. with ``--sampled`` (a PPO run: its ``config.json`` gives the noise), scores the policy as
   training collected with it, sampled with the run's exploration noise
   (:class:`~dvs_rg.models.exploration.SampledPolicy`), on the same test seeds:
   ``sampled_minus_policy`` is what the evaluated mean differs from what training optimised.

Writes ``--out`` (default ``RUN/state_value.json`` beside a run or policy file) atomically.
POLICY_OR_RUN is what :mod:`dvs_rg.evaluation.replay` takes.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import sys
from pathlib import Path

import numpy as np

from dvs_rg.algorithms.baselines import PiecewisePlan
from dvs_rg.config.metric_registry import COLUMNS
from dvs_rg.config.seeds import STUDY_TEST, first_validation
from dvs_rg.core.distributed import TaskRunner
from dvs_rg.core.errors import ConfigError
from dvs_rg.core.files import atomic_write_text, json_text
from dvs_rg.core.numbers import signed
from dvs_rg.evaluation.paired import paired_differences
from dvs_rg.rollout.action_path import LIMIT_RESOLUTION
from dvs_rg.rollout.journal import EpisodeJournal
from dvs_rg.rollout.runner import run_all

#: Validation seeds replayed for the projection by default (issue 35: at least 12).
VALIDATION = 12


def posted_limits(method: tuple, seeds: list[int], runner: TaskRunner | None = None) -> list[np.ndarray]:
    """The limits ``method`` posts on each of ``seeds``: one ``[intervals, lanes]`` array each,
    replayed wherever ``runner`` runs tasks (default: here, one after another)."""
    return (runner or TaskRunner()).map(_posted, [(method, seed) for seed in seeds])


def _posted(task: tuple) -> np.ndarray:
    """One replay's posted limits (a picklable unit of work for a :class:`TaskRunner`)."""
    from dvs_rg.evaluation.replay import replay

    method, seed = task
    with contextlib.redirect_stdout(io.StringIO()):  # replay's line per interval
        result = replay(method, seed, progress=False)
    return np.array([r["limits"] for r in result["rows"]], dtype=float)


def projection(limits: list[np.ndarray]) -> tuple[float, ...]:
    """The constant projection of posted ``limits``: each lane's mean, on the limit grid."""
    mean = np.concatenate(limits).mean(0)
    return tuple(round(float(np.round(v / LIMIT_RESOLUTION) * LIMIT_RESOLUTION), 2) for v in mean)


def run_exploration(target: Path) -> tuple[str, float]:
    """``(mode, rho)`` of the PPO run that holds ``target`` (a run folder or a file in one),
    read from its ``config.json``."""
    folder = target if target.is_dir() else target.parent
    path = folder / "config.json"
    if not path.is_file():
        raise ConfigError(f"--sampled is not allowed for {str(target)!r}: no run config.json beside it to give "
                          "the training's exploration noise (pass a run folder or a file inside one)")  # fmt: skip
    algo = json.loads(path.read_text())["algo"]
    if algo.get("name") != "ppo":
        raise ConfigError(f"--sampled is not allowed for {str(target)!r}: a PPO run's (this one is {algo.get('name')!r})")
    return algo.get("exploration", "step"), float(algo.get("exploration_rho", 0.9))


def state_value(method: tuple, validation: list[int], test_seeds: list[int], jobs: int = 1,
                sampled: tuple[str, float] | None = None, journal: EpisodeJournal | None = None) -> dict:  # fmt: skip
    """The record of the module's steps for ``method`` = ``(name, experiment, policy, env_cfg)``;
    ``sampled``: the training's ``(mode, rho)`` noise, for the third. The replays and
    episodes run in ``jobs`` processes; the scored episodes that ``journal`` holds (an
    evaluation's, of the same policy) are not run again, and the others are added to it."""
    runner = TaskRunner(jobs)  # one pool for the replays and the scored episodes
    try:
        return _record(method, validation, test_seeds, runner, sampled, journal)
    finally:
        runner.close()


def _record(method: tuple, validation: list[int], test_seeds: list[int], runner: TaskRunner,
            sampled: tuple[str, float] | None, journal: EpisodeJournal | None) -> dict:  # fmt: skip
    name, experiment, policy, env_cfg = method
    limits = posted_limits(method, validation, runner)
    plan = projection(limits)
    sim = env_cfg.sim
    constant = PiecewisePlan((plan,), sim.window_begin, sim.window_end)
    methods = [("policy", experiment, policy, env_cfg), ("projection", "projection", constant, env_cfg)]
    if sampled is not None:
        from dvs_rg.models.exploration import SampledPolicy

        methods.append(("sampled", experiment, SampledPolicy(policy, *sampled), env_cfg))
    results = run_all(methods, test_seeds, None, runner=runner, journal=journal)
    rows = [{**row, "method": m[0], "seed": s}
            for (row, _), (m, s) in zip(results, [(m, s) for m in methods for s in test_seeds], strict=True)]  # fmt: skip
    metrics = tuple(m for m in COLUMNS if all(m in r for r in rows))
    gap = paired_differences([r for r in rows if r["method"] != "sampled"], metrics, baseline="projection")
    noisy = paired_differences([r for r in rows if r["method"] != "projection"], metrics, baseline="policy")
    return {
        "policy": name,
        "experiment": experiment,
        "validation_seeds": list(validation),
        "test_seeds": list(test_seeds),
        "projection": list(plan),
        "limit_std_within_episode": [float(np.mean([a[:, j].std() for a in limits])) for j in range(len(plan))],
        "limit_range_within_episode": [float(np.max([np.ptp(a[:, j]) for a in limits])) for j in range(len(plan))],
        "policy_minus_projection": gap[0] if gap else None,
        **({"sampled": {"mode": sampled[0], "rho": sampled[1]},
            "sampled_minus_policy": noisy[0] if noisy else None} if sampled is not None else {}),
        "rows": rows,
    }


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(prog="python -m dvs_rg.state_value", description=__doc__.split("\n\n")[0])
    parser.add_argument("target", metavar="POLICY_OR_RUN")
    parser.add_argument("--validation", type=int, nargs="+", default=list(first_validation(VALIDATION)))
    parser.add_argument("--test-seeds", type=int, nargs="+", default=list(STUDY_TEST))
    parser.add_argument("--sampled", action="store_true",
                        help="also score the policy sampled with its run's training noise")  # fmt: skip
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--episodes", type=Path, default=None, metavar="JOURNAL",
                        help="an evaluation's kept episodes (its OUT/episodes.partial.jsonl, --keep-episodes): "
                             "the policy's test episodes it holds are not run again; the new ones are added")  # fmt: skip
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args(argv)
    if args.jobs < 1:
        parser.error(f"--jobs {args.jobs} is not allowed: a number >= 1")
    from dvs_rg.evaluation.replay import ReplayError, resolve

    try:
        method = resolve(args.target)
        sampled = run_exploration(Path(args.target)) if args.sampled else None
    except (ReplayError, ConfigError) as exc:
        sys.exit(f"error: {exc}")
    try:
        journal = None if args.episodes is None else EpisodeJournal(args.episodes)
    except ConfigError as exc:  # episodes of another action path
        sys.exit(f"error: --episodes: {exc}")
    record = state_value(method, args.validation, args.test_seeds, args.jobs, sampled, journal)
    path = Path(args.target)
    out = args.out or ((path if path.is_dir() else path.parent) / "state_value.json")
    atomic_write_text(out, json_text(record, indent=1))
    g = record["policy_minus_projection"]
    print(f"{record['policy']}: projection {record['projection']} m/s; limit std within an episode "
          f"{[round(v, 3) for v in record['limit_std_within_episode']]} m/s")  # fmt: skip
    if g:
        print(f"policy - projection on {len(args.test_seeds)} test seeds: tts_system {signed(g['tts_system_diff'])} "
              f"veh·h [{signed(g['tts_system_lo'])}, {signed(g['tts_system_hi'])}]; wrote {out}")  # fmt: skip
    n = record.get("sampled_minus_policy")
    if n:
        print(f"sampled with its training noise ({record['sampled']['mode']}) - policy: tts_system "
              f"{signed(n['tts_system_diff'])} veh·h [{signed(n['tts_system_lo'])}, {signed(n['tts_system_hi'])}]")  # fmt: skip
    return record


if __name__ == "__main__":
    main()
