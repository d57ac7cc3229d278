"""An outside reference: Stable-Baselines3's PPO and TD3 on the congested preset, unchanged.

``python -m benchmarks.sb3_reference [--preset lanedrop_eidm] [--algos ppo td3] [--seeds 0 1 2] [--episodes N]``

Each run trains SB3's own algorithm, with its defaults but for the sizes below, on the
Gymnasium env ``dvs_rg/Merge-v0`` with ``preset=lanedrop_eidm`` (or ``--preset``: the
preset where feedback pays, ``lanedrop_eidm_peak_wide``, writes to
``benchmarks/results/sb3/PRESET``) and ``reward="system"``:
the scenario, demand schedule and training reward that DVS-RG trains on (its own demand
pool of 16 seeds per training seed). The budget is the project's: ``--episodes`` training
episodes (default: the project's counterpart's, 300 for PPO as DVS-RG/DVS-PPO, 100 for TD3
as DVS-TD3). The final policy (SB3 keeps no validation selection)
then runs deterministically on the test seeds, and No-VSL on the same seeds through the
same env; the rows go to ``--out/episodes.csv`` and the paired table to ``--out/paired.md``.
A finished run (its ``model.zip`` and rows) is skipped on a rerun; ``--out/sb3.json``
records the commands, seeds, sizes and wall times.

Beside No-VSL, each run is paired with the state-dependent study's references on the same
preset (``benchmarks/results/state_dependent/PRESET/summary.json``: the best constant plan,
the clock plan, the switching reference, lane MTFC and, where it has one, the oracle), in
``--out/references.md``, but only where the study's No-VSL episodes are this run's, seed for
seed; otherwise that file says which seeds differ. ``--out/limits.md`` shows what each final
policy posts over the first test episode (each lane's mean, its std within the episode and
the share of intervals at a bound), from the run's ``model.zip``.

A run saves a checkpoint every :data:`CHUNK` episodes (``checkpoint.zip``, TD3's
``replay_buffer.pkl`` and ``progress.json``, each replaced whole), so a stopped one goes on
from its last checkpoint when the same command runs again. Trained in one go, the chunks
give the weights of one uninterrupted ``learn``; a resumed run starts SB3's random streams
afresh, so it is a different draw of the same run: ``progress.json`` and the run's
``rows.json`` list the episodes at which it resumed.

PPO acts on the box rescaled to [-1, 1] (Gymnasium's ``RescaleAction``, SB3's advice): its
Gaussian starts at mean 0 with σ 1, which on the box in m/s ([12.88, 30.76]) clipped every
action to v_min (the rows before this change). TD3 rescales its tanh output to the box
itself and acts on the box unchanged. A run's ``rows.json`` names its action space
(:data:`ACTION_SPACE`); rows of another space are refused, not reused.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

from benchmarks.common import other_no_vsl_seeds
from dvs_rg.config.seeds import STUDY_TEST
from dvs_rg.core import provenance
from dvs_rg.core.files import atomic_write_text, content_hash, json_text

ROOT = Path(__file__).resolve().parents[1]
PRESET = "lanedrop_eidm"
TEST_SEEDS = STUDY_TEST
ALGOS = ("ppo", "td3")
#: Training episodes per run: those of the project's learner of the same kind (on another
#: preset: the 400 of issue 35's budget).
BUDGET = {"ppo": 300, "td3": 100}
OTHER_BUDGET = 400
#: Training episodes between two checkpoints (a multiple of PPO's two-episode rollout).
CHUNK = 20
#: The action space each algorithm acts on (named in its rows; rows without one: "box").
ACTION_SPACE = {"ppo": "[-1, 1]", "td3": "box"}
#: The state-dependent study's references each run is paired with, in this order.
REFERENCES = ("constant", "clock", "switch", "oracle", "mtfc_lanes")
STUDIES = ROOT / "benchmarks/results/state_dependent"
METRICS = ("tts_system", "trips", "tst", "awt", "npc", "delay")


def make_env(seed: int, demand_seeds=None, preset: str = PRESET, rescaled: bool = False, **overrides):
    """The congested preset (or ``preset``) with the system reward, as DVS-RG's runs train on
    it; ``rescaled``: its action box rescaled to [-1, 1] (what PPO acts on)."""
    import gymnasium as gym

    import dvs_rg  # registers the env

    env = gym.make(dvs_rg.ENV_ID, demand_seeds=demand_seeds, preset=preset, reward="system", **overrides)
    if rescaled:
        env = gym.wrappers.RescaleAction(env, np.float32(-1.0), np.float32(1.0))
    env.reset(seed=seed)
    return env


def load_model(algo: str, path: Path, **kwargs):
    """SB3's saved ``algo`` model (PPO or TD3) from ``path``, on the CPU."""
    from stable_baselines3 import PPO, TD3

    return (PPO if algo == "ppo" else TD3).load(path, device="cpu", **kwargs)


def build(algo: str, env, seed: int, steps_per_episode: int):
    """SB3's algorithm with its defaults, sized to the episode: PPO collects two episodes a
    rollout (DVS-PPO's batch) with observation and reward normalisation left to its
    defaults; TD3 starts learning after two episodes, with Gaussian exploration of 0.1 of
    the range (SB3's examples)."""
    from stable_baselines3 import PPO, TD3
    from stable_baselines3.common.noise import NormalActionNoise

    if algo == "ppo":
        return PPO("MlpPolicy", env, n_steps=2 * steps_per_episode, batch_size=max(2, steps_per_episode // 2),
                   seed=seed, verbose=0, device="cpu")  # fmt: skip
    span = env.action_space.high - env.action_space.low
    noise = NormalActionNoise(np.zeros_like(span), 0.1 * span)
    return TD3("MlpPolicy", env, action_noise=noise, learning_starts=2 * steps_per_episode, seed=seed,
               verbose=0, device="cpu")  # fmt: skip


def _save(model, folder: Path, progress: dict) -> None:
    """The checkpoint of ``progress["episodes"]`` episodes: each file written beside its
    place and moved there whole, ``progress.json`` last (a crash leaves the previous one)."""
    tmp = folder / "checkpoint.tmp.zip"
    model.save(tmp)
    os.replace(tmp, folder / "checkpoint.zip")
    if hasattr(model, "replay_buffer") and model.replay_buffer is not None:
        tmp = folder / "replay_buffer.tmp.pkl"
        model.save_replay_buffer(tmp)
        os.replace(tmp, folder / "replay_buffer.pkl")
    atomic_write_text(folder / "progress.json", json_text(progress, indent=1))


def train(algo: str, env, seed: int, episodes: int, folder: Path, chunk: int = CHUNK):
    """Train ``algo`` for ``episodes`` on ``env``, checkpointed every ``chunk`` episodes into
    ``folder``, going on from a checkpoint there; the model and ``progress.json``'s record
    (episodes, training wall s over every session, the episodes it resumed at)."""
    from stable_baselines3.common.logger import Logger

    if chunk < 2 or chunk % 2:
        raise ValueError(f"chunk={chunk} is not allowed: an even number of episodes (PPO collects two a rollout)")
    steps = env.unwrapped.config.steps_per_episode
    folder.mkdir(parents=True, exist_ok=True)
    progress_file = folder / "progress.json"
    progress = {"episodes": 0, "train_wall_s": 0.0, "resumed_at": []}
    if progress_file.is_file():
        progress = json.loads(progress_file.read_text())
    if progress["episodes"] > episodes:
        sys.exit(f"error: {folder} holds a checkpoint of {progress['episodes']} episodes, more than the "
                 f"{episodes} asked: use another --out")  # fmt: skip
    if progress["episodes"] > 0:
        try:
            model = load_model(algo, folder / "checkpoint.zip", env=env)
        except ValueError as error:  # SB3: the checkpoint's spaces are not the env's
            sys.exit(f"error: {folder}'s checkpoint does not fit this env ({error}): use another --out")
        if algo == "td3":
            model.load_replay_buffer(folder / "replay_buffer.pkl")
        progress["resumed_at"].append(progress["episodes"])
        print(f"[sb3] {folder.name}: going on from its checkpoint at {progress['episodes']} episodes",
              file=sys.stderr, flush=True)  # fmt: skip
    else:
        model = build(algo, env, seed, steps)
    # SB3's default logger makes an empty SB3-<time> folder in the temp dir on every learn
    model.set_logger(Logger(folder=None, output_formats=[]))
    while progress["episodes"] < episodes:
        n = min(chunk, episodes - progress["episodes"])
        start = time.perf_counter()
        model.learn(total_timesteps=n * steps, reset_num_timesteps=False)
        progress["train_wall_s"] += time.perf_counter() - start
        progress["episodes"] += n
        _save(model, folder, progress)
    return model, progress


def episode(env, policy, seed: int) -> dict:
    """One deterministic episode on demand seed ``seed``; its final metrics."""
    obs, _ = env.reset(options={"demand_seed": seed})
    done, info = False, {}
    while not done:
        action = env.action_space.high if policy is None else policy.predict(obs, deterministic=True)[0]
        obs, _, terminated, truncated, info = env.step(action)
        done = terminated or truncated
    return {k: float(v) for k, v in info.items() if k in METRICS}


def posted_limits(env, policy, seed: int) -> np.ndarray:
    """The limits ``policy`` posts at each interval of one deterministic episode on demand seed
    ``seed``, as the env posted them (intervals × lanes, m/s)."""
    obs, _ = env.reset(options={"demand_seed": seed})
    limits, done = [], False
    while not done:
        obs, _, terminated, truncated, info = env.step(policy.predict(obs, deterministic=True)[0])
        limits.append(info["limits"])
        done = terminated or truncated
    return np.array(limits)


def limits_markdown(out: Path, runs: list[str], seed: int, overrides: dict) -> str:
    """What each run's final policy posts over one test episode (``seed``): each lane's mean
    limit, its std within the episode and the share of intervals at v_min or v_max. Read from
    the run's ``limits.json``, made from its ``model.zip`` once and again whenever that file's
    digest or ``seed`` is not the one ``limits.json`` names."""
    lines = [f"What each run's final policy posts on test seed {seed} (m/s, per lane).\n",
             "| run | mean limit | std within the episode | intervals at a bound |", "|---|---|---|---|"]  # fmt: skip
    for name in runs:
        folder, algo = out / name, name.split("_")[1]
        cache = folder / "limits.json"
        saved = json.loads(cache.read_text()) if cache.is_file() else None
        digest = content_hash([folder / "model.zip"]) if (folder / "model.zip").is_file() else None
        if saved is None or saved["seed"] != seed or (digest is not None and saved.get("model") != digest):
            if digest is None:
                lines.append(f"| {name} | no model.zip here: not replayed | | |")
                continue
            model = load_model(algo, folder / "model.zip")
            env = make_env(0, rescaled=ACTION_SPACE[algo] == "[-1, 1]", **overrides)
            try:
                posted = posted_limits(env, model, seed)
                box = env.unwrapped.config.v_min, env.unwrapped.config.v_max
            finally:
                env.close()
            saved = {"seed": seed, "model": digest, "limits": posted.tolist(), "box": list(box)}
            atomic_write_text(cache, json_text(saved, indent=1))
        posted, (low, high) = np.array(saved["limits"]), saved["box"]
        bound = np.mean((posted <= low + 1e-3) | (posted >= high - 1e-3), axis=0)
        cells = [", ".join(f"{v:.2f}" for v in values) for values in (posted.mean(0), posted.std(0), bound)]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def run(algo: str, seed: int, episodes: int, out: Path, test_seeds, overrides: dict) -> tuple[list[dict], float]:
    """Train (or load) one run and score it on ``test_seeds``; its rows and training wall s."""
    folder = out / f"sb3_{algo}_seed{seed}"
    rows_file = folder / "rows.json"
    if rows_file.is_file():
        saved = json.loads(rows_file.read_text())
        if saved.get("action_space", "box") != ACTION_SPACE[algo]:
            sys.exit(f"error: {folder} acted on the action space {saved.get('action_space', 'box')!r}, "
                     f"not {ACTION_SPACE[algo]!r} as {algo} does now: use another --out")  # fmt: skip
        if saved.get("episodes") != episodes or [r["seed"] for r in saved["rows"]] != list(test_seeds):
            sys.exit(f"error: {folder} was trained for {saved.get('episodes')} episodes and scored on other "
                     f"seeds than asked ({episodes} episodes now): use another --out")  # fmt: skip
        return saved["rows"], saved["train_wall_s"]
    folder.mkdir(parents=True, exist_ok=True)
    rescaled = ACTION_SPACE[algo] == "[-1, 1]"
    env = make_env(seed, rescaled=rescaled, **overrides)
    try:
        model, progress = train(algo, env, seed, episodes, folder)
    finally:
        env.close()
    wall = progress["train_wall_s"]
    tmp = folder / "model.tmp.zip"
    model.save(tmp)
    os.replace(tmp, folder / "model.zip")
    model = load_model(algo, folder / "model.zip")
    test_env = make_env(0, rescaled=rescaled, **overrides)
    try:
        rows = [{"method": f"sb3_{algo}", "run": folder.name, "seed": s, **episode(test_env, model, s)}
                for s in test_seeds]  # fmt: skip
    finally:
        test_env.close()
    saved = {"rows": rows, "train_wall_s": wall, "episodes": episodes, "resumed_at": progress["resumed_at"],
             "action_space": ACTION_SPACE[algo]}  # fmt: skip
    atomic_write_text(rows_file, json_text(saved, indent=1))
    return rows, wall


def no_vsl(out: Path, test_seeds, overrides: dict) -> list[dict]:
    cache = out / "no_vsl_rows.json"
    if cache.is_file():
        rows = json.loads(cache.read_text())
        if [r["seed"] for r in rows] == list(test_seeds):
            return rows
    env = make_env(0, **overrides)
    try:
        rows = [{"method": "no_vsl", "run": "no_vsl", "seed": s, **episode(env, None, s)} for s in test_seeds]
    finally:
        env.close()
    atomic_write_text(cache, json_text(rows, indent=1))
    return rows


def study_references(rows: list[dict], study: Path) -> tuple[list[dict], str]:
    """The rows of ``study``'s references (:data:`REFERENCES`) on ``rows``' test seeds, and a
    line that says where they come from; none, and why, unless the study's No-VSL episodes
    are ``rows``' own, seed for seed."""
    where = study.relative_to(ROOT) if study.is_relative_to(ROOT) else study
    if not study.is_file():
        return [], f"no state-dependent study for this preset ({where} absent): paired with No-VSL only"
    record = json.loads(study.read_text())
    differ = other_no_vsl_seeds(rows, record["rows"])
    if differ:
        return [], (f"not paired with {where}: its No-VSL episodes differ from these on test seeds "
                    f"{differ[:6]}{' ...' if len(differ) > 6 else ''}")  # fmt: skip
    ours = {r["seed"] for r in rows if r["method"] == "no_vsl"}
    refs = [{**r, "run": r["method"]} for r in record["rows"] if r["method"] in REFERENCES and r["seed"] in ours]
    return refs, f"References from {where} (at {str(record.get('commit', '?'))[:7]}), on the same No-VSL episodes"


def references_markdown(rows: list[dict], refs: list[dict], source: str) -> str:
    """Each SB3 method (the mean of its runs) and each run minus each reference, paired."""
    from dvs_rg.evaluation.paired import paired_differences, paired_markdown

    learned = [r for r in rows if r["method"] != "no_vsl"]
    runs = [{**r, "method": r["run"]} for r in learned]
    parts = [f"{source}.\n"]
    for name in [m for m in REFERENCES if any(r["method"] == m for r in refs)]:
        base = [r for r in refs if r["method"] == name]
        entries = paired_differences(learned + base, METRICS, baseline=name)
        entries += paired_differences(runs + base, METRICS, baseline=name)
        parts.append(paired_markdown(entries, METRICS, baseline=name))
    return "\n".join(parts)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.sb3_reference", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    parser.add_argument("--preset", default=PRESET, help="a preset of conf/scenario/ (default %(default)s)")
    parser.add_argument("--algos", nargs="+", choices=ALGOS, default=list(ALGOS))
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--episodes", type=int, default=None,
                        help=f"training episodes per run (default per algorithm: {BUDGET})")  # fmt: skip
    parser.add_argument("--test-seeds", type=int, nargs="+", default=list(TEST_SEEDS))
    parser.add_argument("--window-end", type=int, default=None, help="a shorter window (tests)")
    parser.add_argument("--out", type=Path, default=None,
                        help="default: benchmarks/results/congested/sb3, or benchmarks/results/sb3/PRESET")  # fmt: skip
    args = parser.parse_args(argv)
    if args.episodes is not None and args.episodes < 1:
        parser.error(f"--episodes {args.episodes} is not allowed: a number of episodes >= 1")
    congested = args.preset == PRESET
    if args.out is None:
        args.out = ROOT / ("benchmarks/results/congested/sb3" if congested else f"benchmarks/results/sb3/{args.preset}")
    budget = {a: args.episodes or (BUDGET[a] if congested else OTHER_BUDGET) for a in args.algos}
    try:
        import stable_baselines3  # noqa: F401
    except ImportError:
        sys.exit("error: benchmarks.sb3_reference needs stable-baselines3: pip install -e '.[test]'")
    overrides = {} if args.window_end is None else {"window_end": args.window_end}
    if not congested:
        overrides["preset"] = args.preset
    args.out.mkdir(parents=True, exist_ok=True)
    from dvs_rg.evaluation.paired import paired_differences, paired_markdown

    rows = no_vsl(args.out, args.test_seeds, overrides)
    walls = {}
    for seed in args.seeds:
        for algo in args.algos:
            got, walls[f"sb3_{algo}_seed{seed}"] = run(algo, seed, budget[algo], args.out, args.test_seeds, overrides)
            rows += got
    header = ["method", "run", "seed", *METRICS]
    atomic_write_text(args.out / "episodes.csv", "\n".join(
        [",".join(header)] + [",".join(str(r[k]) for k in header) for r in rows]) + "\n")  # fmt: skip
    entries = paired_differences(rows, METRICS)
    per_run = paired_differences([{**r, "method": r["run"]} for r in rows], METRICS)
    text = paired_markdown(entries + per_run, METRICS)
    atomic_write_text(args.out / "paired.md", text)
    refs, source = study_references(rows, STUDIES / args.preset / "summary.json")
    atomic_write_text(args.out / "references.md", references_markdown(rows, refs, source))
    runs = [f"sb3_{algo}_seed{seed}" for algo in args.algos for seed in args.seeds]
    atomic_write_text(args.out / "limits.md", limits_markdown(args.out, runs, args.test_seeds[0], overrides))
    record = {"preset": args.preset, "reward": "system", "episodes": budget, "seeds": args.seeds,
              "algos": args.algos, "test_seeds": args.test_seeds, "train_wall_s": walls,
              "window_end": args.window_end, "references": source, "command": " ".join(["python -m benchmarks.sb3_reference", *(argv or sys.argv[1:])])}  # fmt: skip
    atomic_write_text(args.out / "sb3.json", json_text(record, indent=1))
    provenance.write(args.out, command=record["command"].split(), seeds=args.test_seeds, training_seeds=args.seeds)
    print(text)


if __name__ == "__main__":
    main()
