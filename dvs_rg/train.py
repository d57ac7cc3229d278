"""Train a controller: ``python -m dvs_rg.train +experiment=rg`` (Hydra).

One iteration collects one episode per worker (per ``episodes_per_iteration``) from the
ParallelEnv, estimates advantages with GAE, runs minibatch epochs and adapts λ. Every
``eval_every`` iterations the deterministic policy runs on the held-out demand seeds;
every ``checkpoint_every`` iterations and at the end a checkpoint is written atomically.
``resume=PATH`` continues exactly where the checkpoint stopped: each iteration's demand
and sampling depend only on the seed and the iteration's index.
"""

from __future__ import annotations

import dataclasses
import json
import time
from pathlib import Path

import hydra
import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf
from torch.utils.tensorboard import SummaryWriter
from torchrl.collectors import Collector
from tqdm import tqdm

from dvs_rg.algorithms.ppo import PPO, build_actor_critic
from dvs_rg.checkpoint import load_checkpoint, save_checkpoint
from dvs_rg.config import TrainConfig, register_configs, to_dataclass
from dvs_rg.envs.merge_env import lane_adjacency, make_parallel_env, with_shared_limit
from dvs_rg.evaluate import COLUMNS, run_episodes
from dvs_rg.files import atomic_write_text
from dvs_rg.sim.config import SimConfig

register_configs()

METRICS = ("tst", "awt", "bt", "npc", "delay", "backlog")


def apply_smoke(cfg: TrainConfig) -> TrainConfig:
    """Shrink every budget: a 4-minute window, at most 2 iterations, one evaluation seed."""
    sim = dataclasses.replace(cfg.env.sim, window_end=cfg.env.sim.window_begin + 240)
    env = dataclasses.replace(
        cfg.env, sim=sim, eval_demand_seeds=cfg.env.eval_demand_seeds[:1], demand_pool=2
    )
    algo = dataclasses.replace(cfg.algo, iterations=min(cfg.algo.iterations, 2), epochs=2, minibatch_size=8)
    logger = dataclasses.replace(cfg.logger, eval_every=2, checkpoint_every=1, progress=False)
    return dataclasses.replace(cfg, env=env, algo=algo, logger=logger)


def iteration_seed(seed: int, iteration: int, stream: int) -> int:
    """A seed for iteration ``iteration``: stream 0 drives sampling and minibatches, stream 1
    the workers' demand. Only the run's seed and the index enter, so a resumed run repeats
    an uninterrupted one."""
    return int(np.random.SeedSequence([seed, iteration, stream]).generate_state(1)[0]) % (2**31)


def evaluate(policy, sim: SimConfig, seeds: list[int], cfg: TrainConfig) -> dict[str, float]:
    """Mean return and metrics of the deterministic ``policy`` (None: no control) on ``seeds``."""
    rows = run_episodes(policy, sim, seeds, cfg.env.shared_limit)
    return {k: float(np.mean([r[k] for r in rows])) for k in COLUMNS}


class Run:
    """One training run: env, collector, PPO, logger and checkpoints."""

    def __init__(self, cfg: TrainConfig, raw: dict) -> None:
        self.cfg = cfg
        self.raw = raw
        self.out = Path(cfg.out_dir)
        self.out.mkdir(parents=True, exist_ok=True)
        torch.manual_seed(cfg.seed)
        resumed = load_checkpoint(Path(cfg.resume)) if cfg.resume else None  # fail before SUMO starts
        self.env = make_parallel_env(
            cfg.env.sim, cfg.env.num_workers, demand_pool=cfg.env.demand_pool, seed=cfg.seed
        )
        if cfg.env.shared_limit:
            with_shared_limit(self.env)
        try:
            adjacency = lane_adjacency(cfg.env.sim)
            self.actor, self.critic = build_actor_critic(cfg.model, self.env, adjacency)
            self.ppo = PPO.build(self.actor, self.critic, cfg.algo)
            self.iteration = 0
            self.frames = 0
            self.history: list[dict] = []
            if resumed is not None:
                self._restore(resumed)
            self.writer = SummaryWriter(str(self.out / "tensorboard"))
        except BaseException:
            self.env.close(raise_if_closed=False)  # never leave SUMO workers behind
            raise

    def _restore(self, state: dict) -> None:
        self.actor.load_state_dict(state["actor"])
        self.critic.load_state_dict(state["critic"])
        self.ppo.loss.load_state_dict(state["loss"])
        self.ppo.optimizer.load_state_dict(state["optimizer"])
        self.iteration = state["iteration"]
        self.frames = state["frames"]
        self.history = state["history"]

    def checkpoint(self) -> None:
        save_checkpoint(
            self.out / "checkpoint.pt",
            {
                "actor": self.actor.state_dict(),
                "critic": self.critic.state_dict(),
                "loss": self.ppo.loss.state_dict(),
                "optimizer": self.ppo.optimizer.state_dict(),
                "iteration": self.iteration,
                "frames": self.frames,
                "history": self.history,
                "config": self.raw,
            },
        )
        atomic_write_text(self.out / "history.json", json.dumps(self.history, indent=1))

    def train(self) -> dict:
        cfg = self.cfg
        steps = cfg.env.sim.steps_per_episode * cfg.algo.episodes_per_iteration
        if self.iteration == 0:
            baseline = evaluate(None, cfg.env.sim, cfg.env.eval_demand_seeds, cfg)
            self.history.append({"iteration": 0, "eval_no_control": baseline})
            self._log("eval_no_control", baseline, 0)
        bar = tqdm(
            range(self.iteration, cfg.algo.iterations),
            initial=self.iteration,
            total=cfg.algo.iterations,
            disable=not cfg.logger.progress,
            desc=cfg.experiment,
        )
        for i in bar:
            seed = iteration_seed(cfg.seed, i, 0)
            torch.manual_seed(seed)
            # demand repeats every demand_pool iterations: a bounded number of warm-ups
            self.env.set_seed(iteration_seed(cfg.seed, i % cfg.env.demand_pool, 1))
            collector = Collector(
                self.env, self.actor, frames_per_batch=steps * cfg.env.num_workers, total_frames=-1,
                reset_at_each_iter=True, auto_register_policy_transforms=False,
            )  # fmt: skip
            start = time.perf_counter()
            batch = next(iter(collector))
            collect_s = time.perf_counter() - start
            collector.shutdown(close_env=False)
            start = time.perf_counter()
            self.ppo.set_progress(i)
            stats = self.ppo.update(batch, torch.Generator().manual_seed(seed))
            update_s = time.perf_counter() - start
            self.iteration = i + 1
            self.frames += batch.numel()
            record = self._record(batch, stats, collect_s, update_s)
            if self.iteration % cfg.logger.eval_every == 0 or self.iteration == cfg.algo.iterations:
                with torch.no_grad():
                    record["eval"] = evaluate(self.actor, cfg.env.sim, cfg.env.eval_demand_seeds, cfg)
                self._log("eval", record["eval"], self.iteration)
            self.history.append(record)
            bar.set_postfix(ret=f"{record['train']['return']:.2f}", awt=f"{record['train']['awt']:.1f}")
            if self.iteration % cfg.logger.checkpoint_every == 0 or self.iteration == cfg.algo.iterations:
                self.checkpoint()
        self.writer.add_hparams(_hparams(self.raw), {"hparam/final_eval_return": self._final("return")})
        self.writer.flush()
        return self.history[-1]

    def _final(self, key: str) -> float:
        for record in reversed(self.history):
            if "eval" in record:
                return record["eval"][key]
        return float("nan")

    def _record(self, batch, stats: dict, collect_s: float, update_s: float) -> dict:
        done = batch["next", "done"].squeeze(-1)
        final = batch["next", "metrics"][done]
        train = {"return": float(batch["next", "reward"].sum() / done.sum())}
        train.update({k: float(final[k].mean()) for k in METRICS})
        train["v_ma"] = float(batch["next", "v_ma"].mean())
        train["npc_share"] = float(batch["next", "npc_share"].mean())
        sumo_s = float(batch["next", "sumo_wall_s"][done].sum()) / self.cfg.env.num_workers
        timing = {
            "collect_s": collect_s,
            "update_s": update_s,
            "steps_per_s": batch.numel() / (collect_s + update_s),
            # SUMO runs in the workers in parallel: a worker's SUMO time against the wall time
            "share_outside_sumo": 1.0 - sumo_s / (collect_s + update_s),
        }
        self._log("charts", train, self.iteration)
        self._log("losses", stats, self.iteration)
        self._log("timing", timing, self.iteration)
        return {
            "iteration": self.iteration,
            "frames": self.frames,
            "train": train,
            "losses": stats,
            "timing": timing,
        }

    def _log(self, group: str, values: dict, step: int) -> None:
        for key, value in values.items():
            self.writer.add_scalar(f"{group}/{key}", value, step)

    def close(self) -> None:
        self.writer.close()
        self.env.close(raise_if_closed=False)


def _hparams(raw: dict, prefix: str = "") -> dict:
    flat: dict = {}
    for key, value in raw.items():
        if isinstance(value, dict):
            flat.update(_hparams(value, f"{prefix}{key}."))
        elif isinstance(value, int | float | str | bool):
            flat[f"{prefix}{key}"] = value
        elif value is not None:
            flat[f"{prefix}{key}"] = str(value)
    return flat


def run(cfg: DictConfig) -> dict:
    """Train with a composed config; returns the last history record."""
    typed = to_dataclass(cfg)
    if typed.smoke:
        typed = apply_smoke(typed)
    if typed.resume:  # a resumed run goes on in its own folder, TensorBoard curves included
        folder = Path(typed.resume)
        typed = dataclasses.replace(typed, out_dir=str(folder if folder.is_dir() else folder.parent))
    raw = dataclasses.asdict(typed)
    atomic_write_text(Path(typed.out_dir) / "config.json", json.dumps(raw, indent=1, default=str))
    trainer = Run(typed, raw)
    try:
        return trainer.train()
    finally:
        trainer.close()


@hydra.main(version_base="1.3", config_path="../conf", config_name="config")
def main(cfg: DictConfig) -> None:
    OmegaConf.resolve(cfg)
    run(cfg)


if __name__ == "__main__":
    main()
