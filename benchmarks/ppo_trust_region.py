"""How fast the PPO defaults reach the trust region on one synthetic batch (no SUMO steps).

One iteration's batch (2 workers × 80 decisions) of random lane readings is collected from
a fresh DVS-RG policy (the default model), with a clear advantage: +1 where the sampled
mean limit is below the batch's median, −1 elsewhere. The update then runs as
``dvs_rg.algorithms.ppo.PPO.update`` does (epochs of shuffled minibatches, the clipped +
KL loss, per-group gradient clipping, Adam at the full learning rate), and after every
gradient step the analytic KL(π_old ‖ π) and the clip fraction are measured on the whole
batch. Printed per setting: the gradient step at which the KL passes the target (0.01) and
ten times it, and the KL and clip fraction at a few steps (no early stop). Then the update as
it runs now, ``PPO.epochs`` with its early stop (``algo.kl_stop``: the epochs end once a
minibatch's KL passes kl_stop × kl_target), at the default and at lower learning rates: the
gradient steps it takes, and the KL and clip fraction it ends at.

``python -m benchmarks.ppo_trust_region [--out DIR] [--force]``
"""

from __future__ import annotations

import argparse

import torch
from tensordict import TensorDict

from benchmarks.common import parse_args, write_result
from dvs_rg.algorithms.ppo import PPO, build_actor_critic
from dvs_rg.config.schemas import ModelConfig, PPOConfig
from dvs_rg.envs.merge_env import lane_adjacency, make_env
from dvs_rg.sim.config import SimConfig

SETTINGS = {"defaults (30 epochs of 20)": (30, 20), "previous (10 epochs of 40)": (10, 40),
            "10 epochs of 80": (10, 80), "4 epochs of 40": (4, 40)}  # fmt: skip
STEPS = (1, 5, 10, 20, 50, 100, 240)


def batch_of(actor, n: int, lanes: int, generator: torch.Generator) -> TensorDict:
    nodes = torch.rand(n, lanes, 2, generator=generator)
    td = TensorDict({"lane_nodes": nodes}, [n])
    with torch.no_grad():
        td = actor(td)
    mean = td["action"].mean(-1, keepdim=True)
    td["advantage"] = torch.where(mean < mean.median(), 1.0, -1.0)
    td["value_target"] = torch.zeros(n, 1)
    return td


def setup(config: PPOConfig, seed: int = 0) -> tuple[PPO, TensorDict, torch.Generator]:
    """A fresh default DVS-RG PPO and its synthetic batch."""
    torch.manual_seed(seed)
    sim = SimConfig()
    env = make_env(sim, demand_seeds=[0])
    actor, critic = build_actor_critic(ModelConfig(), env, lane_adjacency(sim))
    ppo = PPO.build(actor, critic, config)
    generator = torch.Generator().manual_seed(seed)
    batch = batch_of(actor, 2 * sim.steps_per_episode, env.base_env.layout.num_lanes, generator)
    env.close()
    return ppo, batch, generator


def measure_update(lr: float, kl_stop: float | None = 1.5, seed: int = 0) -> dict:
    """``PPO.epochs`` as training runs it: its gradient steps and where it ends."""
    ppo, batch, generator = setup(PPOConfig(lr=lr, kl_stop=kl_stop), seed)
    stats = ppo.epochs(batch, generator)
    with torch.no_grad():
        full = ppo.loss(batch)
    return {"lr": lr, "kl_stop": kl_stop, "gradient_steps": int(stats["gradient_steps"]),
            "kl": float(full["kl"]), "clip_fraction": float(full["clip_fraction"])}  # fmt: skip


def measure(epochs: int, minibatch: int, seed: int = 0) -> dict:
    config = PPOConfig(epochs=epochs, minibatch_size=minibatch, kl_stop=None)
    ppo, batch, generator = setup(config, seed)
    trace = []

    def after_step() -> None:  # the whole batch's KL and clip fraction after each step
        with torch.no_grad():
            full = ppo.loss(batch)
        trace.append((float(full["kl"]), float(full["clip_fraction"])))

    ppo.epochs(batch, generator, after_step)
    first = {f"step_kl_over_{m}x": next((i + 1 for i, (kl, _) in enumerate(trace) if kl > m * config.kl_target), None)
             for m in (1, 10)}  # fmt: skip
    at = {
        f"step{s}": {"kl": trace[s - 1][0], "clip_fraction": trace[s - 1][1]}
        for s in STEPS
        if s <= len(trace)
    }
    return {
        "gradient_steps": len(trace),
        **first,
        **at,
        "final": {"kl": trace[-1][0], "clip_fraction": trace[-1][1]},
    }


def main(argv: list[str] | None = None) -> None:
    args = parse_args(argparse.ArgumentParser(description=__doc__), "ppo_trust_region", argv)
    figures = {name: measure(*setting) for name, setting in SETTINGS.items()}
    for name, f in figures.items():
        steps = ", ".join(f"{k[4:]}: KL {v['kl']:.3f} / clip {v['clip_fraction']:.2f}" for k, v in f.items()
                          if k.startswith("step") and isinstance(v, dict))  # fmt: skip
        print(f"{name}: {f['gradient_steps']} steps; KL > target at step {f['step_kl_over_1x']}, "
              f"> 10x target at step {f['step_kl_over_10x']}; {steps}")  # fmt: skip
    figures["with the early stop (PPO.epochs, 30 epochs of 20)"] = updates = [
        measure_update(lr) for lr in (3e-4, 1e-4, 3e-5)
    ] + [measure_update(3e-4, kl_stop=None)]
    for u in updates:
        print(f"PPO.epochs at lr {u['lr']:g}, kl_stop {u['kl_stop']}: {u['gradient_steps']} steps, "
              f"KL {u['kl']:.4f} (target 0.01), clip {u['clip_fraction']:.2f}")  # fmt: skip
    write_result("ppo_trust_region", figures, args)


if __name__ == "__main__":
    main()
