"""One training run (:class:`Run`: env, collector, learner, logger and checkpoints) and
:func:`train`, which resumes or starts it from a checked config. ``python -m dvs_rg.train``
(:mod:`dvs_rg.training.train`) checks the config, and a resumed checkpoint, before this module, and
with it torchrl and SUMO, loads.
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import torch
from tqdm import tqdm

from dvs_rg.algorithms.registry import build_learner
from dvs_rg.config.metric_registry import EPISODE
from dvs_rg.config.schemas import TrainConfig
from dvs_rg.core.distributed import WorkerPoolLost
from dvs_rg.core.errors import CheckpointError, WorkerFailure
from dvs_rg.core.files import atomic_write_text, json_text
from dvs_rg.envs.merge_env import lane_adjacency
from dvs_rg.sim.layouts import scenario_layout
from dvs_rg.training.checkpoint import BEST, save_checkpoint
from dvs_rg.training.collection import Collection, spec_env
from dvs_rg.training.logger import RunLogger
from dvs_rg.training.policy import POLICY, fingerprint, save_policy
from dvs_rg.training.resume_rules import hparams, task_overrides
from dvs_rg.training.run_folders import iterations, say
from dvs_rg.training.seeding import IterationSeeds
from dvs_rg.training.timing import iteration_timing
from dvs_rg.training.validation import (
    beats,
    mean_scores,
    validate,
    validation_rows,
    validation_runner,
    validation_score,
)


class Run:
    """One training run: env, collector, learner, logger and checkpoints."""

    def __init__(self, cfg: TrainConfig, raw: dict, resumed: dict | None = None) -> None:
        self.cfg = cfg
        self.raw = raw
        self.out = Path(cfg.out_dir)
        self.out.mkdir(parents=True, exist_ok=True)
        torch.manual_seed(cfg.seed)
        self.seeds = IterationSeeds(cfg.seed, cfg.env.demand_pool, cfg.env.paired_demand)
        self.collection: Collection | None = None
        self.validation = validation_runner(cfg)  # its processes are kept for the run
        # parallel: the ParallelEnv; processes/ray: the specs only (SUMO starts on a reset);
        # a restart of the workers replaces it in the collection
        self.env = spec_env(cfg)
        try:
            adjacency = lane_adjacency(cfg.env.sim)
            layout = scenario_layout(cfg.env.sim)  # read from the network; SUMO not started
            self.actor, self.learner = build_learner(
                cfg.model, cfg.algo, self.env, adjacency, layout, (cfg.env.sim.window_begin, cfg.env.sim.window_end),
            )
            self.iteration = 0
            self.frames = 0
            self.history: list[dict] = []
            if resumed is not None:
                self._restore(resumed)
            c = cfg.logger
            self.writer = RunLogger(self.out, c.backend, c.csv, f"{cfg.experiment}_seed{cfg.seed}")
            self.collection = Collection(cfg, self.env, self.learner.policy, self.seeds, self._restarted,
                                         self._failure_message)  # fmt: skip
        except BaseException:
            self._shut_down()  # never leave SUMO workers (or validation processes) behind
            raise

    def _shut_down(self) -> None:
        try:
            self.validation.close()
        finally:
            if self.collection is not None:
                self.collection.close()  # its env may be a restarted one
            else:
                self.env.close(raise_if_closed=False)

    def _restore(self, state: dict) -> None:
        try:
            self.actor.load_state_dict(state["actor"])
            self.learner.load_state_dict(state["learner"])
        except (KeyError, RuntimeError) as exc:
            raise CheckpointError(
                f"the checkpoint's networks do not fit this run's config ({exc}); resume with the "
                "config the run was started with"
            ) from None
        self.iteration = state["iteration"]
        self.frames = state["frames"]
        self.history = state["history"]

    def checkpoint(self) -> None:
        save_checkpoint(
            self.out / "checkpoint.pt",
            {
                "actor": self.actor.state_dict(),
                "learner": self.learner.state_dict(),
                "iteration": self.iteration,
                "frames": self.frames,
                "history": self.history,
                "config": self.raw,
            },
        )
        atomic_write_text(self.out / "history.json", json_text(self.history, indent=1))

    def _score(self, scores: dict) -> float:
        return validation_score(scores, self.cfg.logger.select)

    def _best_score(self) -> float:
        """The best validation score of the evaluations so far (``-inf`` before the first)."""
        return max((self._score(r["eval"]) for r in self.history if "eval" in r), default=float("-inf"))

    def _evaluate(self, record: dict, i: int) -> None:
        """Validate the actor into ``record`` (``eval``: the means; ``eval_seeds``: the
        selection score per validation seed) and keep it in ``best.pt`` if it beats the best
        (:func:`~dvs_rg.training.validation.beats`, by ``logger.select_margin`` standard errors). A
        lost pool during iteration ``i`` is one line with the resume command, not a traceback."""
        try:
            with torch.no_grad():
                rows = validation_rows(self.actor, self.cfg, self.validation)
        except WorkerPoolLost as exc:
            raise WorkerFailure(self._failure_message(f"validation: {exc}", i, self.validation.restarts)) from None
        record["eval"] = mean_scores(rows)
        record["eval_seeds"] = [self._score(r) for r in rows]
        best = next((r for r in reversed(self.history) if r.get("selected")), None)
        if best is None or "eval_seeds" not in best:  # a history from before per-seed selection
            better = self._score(record["eval"]) > self._best_score()
        else:
            better = beats(record["eval_seeds"], best["eval_seeds"], self.cfg.logger.select_margin)
        if better:
            record["selected"] = True
            self.save_best(record["eval"])

    def save_best(self, scores: dict) -> None:
        """Keep the policy of the best validation score so far in ``best.pt`` (model
        selection on the validation seeds; the test seeds stay unseen)."""
        save_checkpoint(
            self.out / BEST,
            {
                "actor": self.actor.state_dict(),
                "iteration": self.iteration,
                "frames": self.frames,
                "eval": scores,
                "config": self.raw,
            },
        )
        # the same actor for sharing: weights, the config that rebuilds it, the scenario's fingerprint
        save_policy(self.out / POLICY, self.actor.state_dict(), self.raw, fingerprint(self.cfg.env.sim))

    def _restarted(self, restarts: int, i: int) -> None:
        self._log("faults", {"worker_restarts": restarts}, i)

    def _failure_message(self, failure: str, i: int, restarts: int) -> str:
        saved = self.out / "checkpoint.pt"
        where = (
            f"the last checkpoint ({saved}) holds iteration {self.iteration}"
            if saved.exists()
            else "no checkpoint was written yet"
        )
        overrides = " ".join(task_overrides())
        return (
            f"{failure} during iteration {i + 1} after {restarts} restart(s) "
            f"(env.max_worker_restarts={self.cfg.env.max_worker_restarts}); {where}. "
            f"Resume with: python -m dvs_rg.train {overrides} resume={self.out}".replace("  ", " ")
        )

    def train(self) -> dict:
        cfg = self.cfg
        if self.iteration == 0:
            baseline = validate(None, cfg, self.validation)
            first = {"iteration": 0, "eval_no_control": baseline}
            self._log("eval_no_control", baseline, 0)
            if cfg.logger.select_initial:  # the initial policy is a candidate for best.pt
                self._evaluate(first, 0)
                self._log("eval", first["eval"], 0)
            self.history.append(first)
        bar = tqdm(
            range(self.iteration, cfg.algo.iterations),
            initial=self.iteration,
            total=cfg.algo.iterations,
            disable=not cfg.logger.progress,
            desc=cfg.experiment,
        )
        for i in bar:
            start = time.perf_counter()
            seed, batch = self.collection.collect(i)
            collect_s = time.perf_counter() - start
            start = time.perf_counter()
            self.learner.set_progress(i)
            stats = self.learner.update(batch, torch.Generator().manual_seed(seed))
            self.collection.sync_weights()
            update_s = time.perf_counter() - start
            self.iteration = i + 1
            self.frames += batch.numel()
            record = self._record(batch, stats, collect_s, update_s)
            if self.iteration % cfg.logger.eval_every == 0 or self.iteration == cfg.algo.iterations:
                start = time.perf_counter()
                self._evaluate(record, i)
                record["timing"]["validation_s"] = time.perf_counter() - start
                self._log("timing", {"validation_s": record["timing"]["validation_s"]}, self.iteration)
                self._log("eval", record["eval"], self.iteration)
            self.history.append(record)
            bar.set_postfix(ret=f"{record['train']['return']:.2f}", awt=f"{record['train']['awt']:.1f}")
            if self.iteration % cfg.logger.checkpoint_every == 0 or self.iteration == cfg.algo.iterations:
                self.checkpoint()
        self.writer.hparams(hparams(self.raw), {"hparam/final_eval_return": self._final("return")})
        return self.history[-1]

    def _final(self, key: str) -> float:
        for record in reversed(self.history):
            if "eval" in record:
                return record["eval"][key]
        return float("nan")

    def _record(self, batch, stats: dict, collect_s: float, update_s: float) -> dict:
        done = batch["next", "done"].squeeze(-1)
        final = batch["next", "metrics"][done]
        episodes = done.sum()
        train = {"return": float(batch["next", "reward"].sum() / episodes)}
        # the paper's reward ½(v̄_MA + N̄PC), whatever reward the learner trains on
        paper = 0.5 * (batch["next", "v_ma"] + batch["next", "npc_share"])
        train["paper_return"] = float(paper.sum() / episodes)
        train.update({k: float(final[k].mean()) for k in EPISODE})
        train["v_ma"] = float(batch["next", "v_ma"].mean())
        train["npc_share"] = float(batch["next", "npc_share"].mean())
        # the posted limits (m/s): a policy stuck at its initial limits shows here first
        limits = batch["action"].reshape(-1, batch["action"].shape[-1])
        train["limit_mean"] = float(limits.mean())
        train.update({f"limit_lane{j}": float(v) for j, v in enumerate(limits.mean(0))})
        # a ParallelEnv stepped from here waits for every worker at every step
        timing = iteration_timing(batch, collect_s, update_s, per_step_sync=self.collection.per_step_sync)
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
            self.writer.scalar(f"{group}/{key}", value, step)

    def close(self) -> None:
        self.writer.close()
        self._shut_down()


def train(typed: TrainConfig, resumed: dict | None = None, changed: list[str] = ()) -> dict:
    """Train with a checked config, from the checkpoint ``resumed`` if one (its settings
    ``changed``; :func:`dvs_rg.training.train.run` checked both); returns the last history record."""
    # The learner's math on one thread: a multi-threaded reduction sums in an order that
    # depends on the machine's load, so the same run (or its resume) drifted by ~1e-7 per
    # update, which PPO and SUMO amplify into different runs. The networks are small; the
    # simulation runs in the worker processes.
    torch.set_num_threads(1)
    out = Path(typed.out_dir)
    start = resumed["iteration"] if resumed else 0
    what = f"resuming at iteration {start} of" if resumed else "training for"
    smoke = ", smoke" if typed.smoke else ""
    raw = dataclasses.asdict(typed)
    trainer = Run(typed, raw, resumed)  # a checkpoint that does not fit is refused here, before any write
    try:
        say(
            f"run folder: {out} ({typed.experiment}, seed {typed.seed}{smoke}: {what} {typed.algo.iterations})"
        )
        if changed:
            say(f"resuming with changed settings (resume_with_changes=true): {', '.join(changed)}")
        atomic_write_text(out / "config.json", json_text(raw, indent=1, default=str))
        last = trainer.train()
    finally:
        trainer.close()
    say(f"run folder: {out} (complete: {iterations(trainer.iteration)})")
    return last

