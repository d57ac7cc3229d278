"""Evaluate trained runs and no control on the same held-out demand seeds.

``python -m dvs_rg.evaluate RUN_OR_SWEEP... --out DIR [--seeds 20001 ... | --episodes 8]``

No control (every lane at v_max), DVS-Rule and every trained run run the same episodes
(one per seed) through the same environment; a trained run's deterministic policy is read
from its ``checkpoint.pt``. Writes
``episodes.csv`` (one row per method and seed), ``table.csv`` and ``table.md`` (TST, AWT,
BT, NPC, delay, backlog and return as mean ± std, and the change against No-VSL in percent:
the shape of the paper's Table II).
"""

from __future__ import annotations

import argparse
import csv
import io
import json
from collections import defaultdict
from pathlib import Path

import numpy as np
import torch
from torchrl.envs import EnvBase
from torchrl.envs.utils import ExplorationType, set_exploration_type

from dvs_rg.algorithms.baselines import fixed_limits_policy, no_control_policy
from dvs_rg.algorithms.ppo import build_actor_critic
from dvs_rg.algorithms.rule import RuleController
from dvs_rg.checkpoint import load_checkpoint
from dvs_rg.config import ModelConfig
from dvs_rg.envs.merge_env import lane_adjacency, make_env, with_shared_limit
from dvs_rg.figures import box_plots, time_space
from dvs_rg.files import atomic_write_text
from dvs_rg.sim.config import SimConfig
from dvs_rg.sim.session import SumoSession

#: Test demand seeds: disjoint from training's SeedSequence draws and from the validation
#: seeds 10001-10004 that training evaluates on.
TEST_SEEDS = tuple(range(20001, 20009))
COLUMNS = ("tst", "awt", "bt", "npc", "delay", "backlog", "return")


def _env(sim: SimConfig, seeds: list[int], shared_limit: bool) -> EnvBase:
    env = make_env(sim, demand_seeds=seeds, seed=0)
    return with_shared_limit(env) if shared_limit else env


def load_run(run_dir: Path):
    """A trained run's name, deterministic policy and simulation config."""
    state = load_checkpoint(run_dir)
    raw = state["config"]
    sim = SimConfig(**raw["env"]["sim"])
    model = ModelConfig(**raw["model"])
    shared = bool(raw["env"].get("shared_limit", False))
    env = _env(_spec_window(sim), [0], shared)
    try:
        actor, _ = build_actor_critic(model, env, lane_adjacency(sim))
    finally:
        env.close()
    actor.load_state_dict(state["actor"])
    return f"{raw['experiment']}_seed{raw['seed']}", raw["experiment"], actor, sim, shared


def _spec_window(sim: SimConfig) -> SimConfig:
    """``sim`` with a one-interval window: enough to read the specs without a long run."""
    from dataclasses import replace

    return replace(sim, window_end=sim.window_begin + sim.control_interval)


def rule_policy(env: EnvBase) -> RuleController:
    """DVS-Rule with its default thresholds, on ``env``'s layout and limits."""
    spec = env.full_action_spec_unbatched["action"].space
    return RuleController(env.base_env.layout, float(spec.low.min()), float(spec.high.max()))


def run_episodes(
    policy, sim: SimConfig, seeds: list[int], shared: bool, speeds: list | None = None
) -> list[dict]:
    """One episode per seed. ``policy`` is a module (run deterministically), ``None`` for no
    control, or a function of the environment that returns a policy (``rule_policy``).
    With ``speeds`` the lane speeds ``[decisions, lanes]`` of each episode are appended."""
    env = _env(sim, seeds, shared)
    rows = []
    try:
        if policy is None:
            policy = no_control_policy(env)
        elif not isinstance(policy, torch.nn.Module):
            policy = policy(env)
        for seed in seeds:
            with set_exploration_type(ExplorationType.DETERMINISTIC), torch.no_grad():
                td = env.rollout(sim.steps_per_episode, policy=policy)
            if speeds is not None:
                speeds.append(td["next", "lane_speed"].numpy())
            final = td["next", "metrics"][-1]
            row = {"seed": seed, "return": float(td["next", "reward"].sum())}
            row.update({k: float(final[k]) for k in COLUMNS if k != "return"})
            rows.append(row)
    finally:
        env.close()
    return rows


def find_run_dirs(paths: list[Path]) -> list[Path]:
    found = []
    for path in paths:
        found += sorted(p.parent for p in Path(path).rglob("checkpoint.pt"))
    return found


def table(rows: list[dict], baseline: str = "no_vsl") -> list[dict]:
    """Mean ± std per method over its episodes, and the change against ``baseline`` (%)."""
    by_method: dict[str, list[dict]] = defaultdict(list)
    for row in rows:
        by_method[row["method"]].append(row)
    base = {k: np.mean([r[k] for r in by_method[baseline]]) for k in COLUMNS} if baseline in by_method else {}
    out = []
    for method, group in by_method.items():
        entry: dict = {"method": method, "episodes": len(group)}
        for k in COLUMNS:
            values = np.array([r[k] for r in group])
            entry[k] = float(values.mean())
            entry[f"{k}_std"] = float(values.std())
            if base and base[k]:
                entry[f"{k}_change_%"] = float(100.0 * (values.mean() - base[k]) / abs(base[k]))
        out.append(entry)
    return out


def markdown(entries: list[dict]) -> str:
    head = "| method | episodes | " + " | ".join(COLUMNS) + " |"
    lines = [head, "|" + "---|" * (len(COLUMNS) + 2)]
    for e in entries:
        cells = []
        for k in COLUMNS:
            change = e.get(f"{k}_change_%")
            suffix = f" ({change:+.1f} %)" if change is not None and e["method"] != "no_vsl" else ""
            cells.append(f"{e[k]:.2f} ± {e[f'{k}_std']:.2f}{suffix}")
        lines.append(f"| {e['method']} | {e['episodes']} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _csv(rows: list[dict]) -> str:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(rows[0]))
    writer.writeheader()
    writer.writerows(rows)
    return buffer.getvalue()


def evaluate(
    run_dirs: list[Path], seeds: list[int], out: Path, group: bool = True, fixed: list[list[float]] = ()
) -> list[dict]:
    """Evaluate no control, DVS-Rule and every run on ``seeds``; write the episodes, the
    table and the figures (box plots; time-space diagram of the first seed per method)."""
    runs = [load_run(d) for d in run_dirs]
    sim = runs[0][3] if runs else SimConfig()
    methods = [("no_vsl", "no_vsl", None, sim, False), ("rule", "rule", rule_policy, sim, False)]
    for limits in fixed:
        name = "fixed[" + ",".join(f"{v:g}" for v in limits) + "]"
        methods.append((name, name, fixed_limits_policy(limits), sim, False))
    methods += [(name, experiment, actor, s, shared) for name, experiment, actor, s, shared in runs]
    rows: list[dict] = []
    first_speeds: dict[str, np.ndarray] = {}
    for name, method, policy, run_sim, shared in methods:
        label = method if group else name
        speeds: list = []
        for r in run_episodes(policy, run_sim, seeds, shared, speeds):
            rows.append({"method": label, "run": name, **r})
        first_speeds.setdefault(label, speeds[0])
    entries = table(rows)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "episodes.csv", _csv(rows))
    atomic_write_text(out / "table.csv", _csv(entries))
    atomic_write_text(out / "table.md", markdown(entries))
    atomic_write_text(
        out / "evaluation.json", json.dumps({"seeds": seeds, "runs": [str(d) for d in run_dirs]})
    )
    box_plots(rows, out)
    layout = SumoSession(sim).layout
    time_space(first_speeds, list(layout.lane_ids), sim.control_interval, sim.window_begin, out, layout.areas)
    return entries


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m dvs_rg.evaluate", description=__doc__)
    parser.add_argument("runs", nargs="*", type=Path, help="run folders or sweep folders")
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--seeds", type=int, nargs="+", default=None, help=f"default {TEST_SEEDS}")
    parser.add_argument("--episodes", type=int, default=None, help="the first N test seeds")
    parser.add_argument("--per-run", action="store_true", help="one row per run instead of per method")
    parser.add_argument("--fixed", action="append", default=[], metavar="V1,V2,...",
                        help="also evaluate a fixed plan of limits (m/s, one per lane); repeatable")  # fmt: skip
    args = parser.parse_args(argv)
    seeds = list(args.seeds or TEST_SEEDS)
    if args.episodes is not None:
        if args.episodes < 1:
            parser.error(f"--episodes={args.episodes} is not allowed: a number >= 1")
        seeds = seeds[: args.episodes]
    run_dirs = find_run_dirs(args.runs)
    if args.runs and not run_dirs:
        parser.error(f"no checkpoint.pt under {[str(p) for p in args.runs]}")
    try:
        fixed = [[float(v) for v in plan.split(",")] for plan in args.fixed]
    except ValueError:
        parser.error(f"--fixed {args.fixed} is not allowed: comma-separated speeds in m/s")
    print(markdown(evaluate(run_dirs, seeds, args.out, group=not args.per_run, fixed=fixed)))


if __name__ == "__main__":
    main()
