"""Is the learning signal above the demand noise? ``python -m benchmarks.learning_signal``

A policy-gradient iteration sees the difference between episodes. On the congested
preset (``lanedrop_eidm``) one known improvement exists: lane MTFC against no control
(−6.2 % ``tts_system`` on the test seeds, ``benchmarks/results/headroom/``). This
benchmark runs both on the validation seeds and asks, for each way of building the
signal, how large the improvement is against the episode-to-episode noise:

- **reward**: the paper's return (½(v̄_MA + N̄PC) summed over the decisions) or the
  system-time return (``env.reward.form=system``: −vehicles in the system / 200 per
  decision, i.e. −TTS_system in units of 200 vehicles × 30 s);
- **demand**: each policy's episode on its own demand seed (the workers of an iteration
  today) or both on the same seed (``env.paired_demand``: the difference is the policy's);
- **episodes per iteration** N: the noise of an iteration's mean falls as 1/√N.

Per cell: the effect (MTFC − No-VSL, mean over seeds, sign such that > 0 is better), the
noise (standard deviation of one episode pair's difference: √(var_a + var_b) unpaired,
the paired differences' std paired), their ratio (the signal-to-noise ratio of one pair)
and the episode pairs an iteration needs for a ratio of 2 ((2/SNR)²). Per-seed advantage
normalisation needs no row of its own: within one seed's episodes it subtracts the seed's
mean, which is the paired difference when both policies share the seed, and removes all
between-episode signal when each seed has one episode (the unpaired case).

Episodes are cached in the headroom study's ``episodes.jsonl`` (re-running reads them back).
Writes ``--out/learning_signal.json`` and ``.md``.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from dvs_rg.algorithms.mtfc import MtfcConfig
from dvs_rg.config.presets import scenario_preset
from dvs_rg.config.schemas import EnvConfig, RewardConfig
from dvs_rg.config.seeds import first_validation
from dvs_rg.core.files import atomic_write_text, json_text
from dvs_rg.core.numbers import signed
from dvs_rg.evaluation.methods import mtfc_policy
from dvs_rg.rollout.episode_cache import Episodes
from dvs_rg.sim.config import SimConfig

ROOT = Path(__file__).resolve().parents[1]
PRESET = "lanedrop_eidm"
VALIDATION = first_validation(12)
#: The system-time return of an episode: −tts_system (veh·h) · 3600 / (Δt · system_ref),
#: as env.reward.form=system scores it (dvs_rg.envs.transforms.SystemTimeReward).
SYSTEM_UNITS = 3600.0 / (SimConfig().control_interval * RewardConfig().system_ref)


def returns(rows: list[dict], reward: str) -> np.ndarray:
    if reward == "paper":
        return np.array([r["return"] for r in rows])
    return np.array([-SYSTEM_UNITS * r["tts_system"] for r in rows])


def signal_table(base: list[dict], better: list[dict]) -> list[dict]:
    """One row per reward and demand pairing (see the module's docstring)."""
    out = []
    for reward in ("paper", "system"):
        a, b = returns(base, reward), returns(better, reward)
        effect = float(np.mean(b - a))
        for pairing in ("own seed", "same seed"):
            if pairing == "same seed":
                noise = float(np.std(b - a, ddof=1))
            else:
                noise = float(math.sqrt(np.var(a, ddof=1) + np.var(b, ddof=1)))
            snr = effect / noise
            out.append({
                "reward": reward, "demand": pairing, "effect": effect, "noise": noise, "snr_per_pair": snr,
                "pairs_for_snr_2": (2.0 / snr) ** 2 if snr > 0 else math.inf,
                **{f"snr_N{n}": snr * math.sqrt(n) for n in (1, 2, 4, 8)},
            })  # fmt: skip
    return out


def markdown(rows: list[dict], seeds: list[int]) -> str:
    lines = [
        f"Lane MTFC − No-VSL on {PRESET}, validation seeds {seeds[0]}–{seeds[-1]} ({len(seeds)} seeds)",
        "",
        "| reward | demand | effect | noise (1 pair) | SNR, N=1 | N=2 | N=4 | N=8 | pairs for SNR 2 |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['reward']} | {r['demand']} | {signed(r['effect'], 3)} | {r['noise']:.3f} | {r['snr_N1']:.2f} | "
            f"{r['snr_N2']:.2f} | {r['snr_N4']:.2f} | {r['snr_N8']:.2f} | {r['pairs_for_snr_2']:.1f} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.learning_signal", description=__doc__)
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks/results/congested")
    parser.add_argument("--seeds", type=int, nargs="+", default=list(VALIDATION))
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument(
        "--cache", type=Path, default=ROOT / "benchmarks/results/headroom" / PRESET / "episodes.jsonl"
    )
    args = parser.parse_args(argv)
    if len(args.seeds) < 3 or min(args.seeds) < 0:
        parser.error(f"--seeds {args.seeds} is not allowed: at least 3 seeds, each >= 0")
    _, sim, _ = scenario_preset(PRESET)
    env = EnvConfig(sim=sim)
    episodes = Episodes(args.cache, args.jobs)
    try:
        base = episodes.run(None, env, args.seeds)
        better = episodes.run(mtfc_policy(MtfcConfig(variant="lanes")), env, args.seeds)
    finally:
        episodes.close()
    rows = signal_table(base, better)
    args.out.mkdir(parents=True, exist_ok=True)
    text = markdown(rows, args.seeds)
    record = {"command": "python -m benchmarks.learning_signal", "preset": PRESET, "seeds": args.seeds,
              "computed_episodes": episodes.computed, "rows": rows}  # fmt: skip
    atomic_write_text(args.out / "learning_signal.json", json_text(record, indent=1))
    atomic_write_text(args.out / "learning_signal.md", text)
    print(text)


if __name__ == "__main__":
    main()
