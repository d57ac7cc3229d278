"""The studies' episode cache: each episode's row by (controller, scenario, seed), computed in
a pool of SUMO processes (or as Ray tasks) and appended to a JSONL file as it ends, so a
stopped study reruns nothing it finished (an :class:`~dvs_rg.rollout.journal.EpisodeJournal`)."""

from __future__ import annotations

import hashlib
from pathlib import Path

from dvs_rg.config.schemas import EnvConfig
from dvs_rg.core.distributed import TaskRunner


def describe(factory) -> str:
    """A stable text for a controller: a function by its name, an object by its repr."""
    if factory is None:
        return "no_vsl"
    if hasattr(factory, "config"):  # a factory holding a config dataclass (mtfc_policy)
        return f"{type(factory).__name__}({factory.config!r})"
    if callable(factory) and hasattr(factory, "__qualname__"):
        # a factory's name where it was first defined (the committed caches are keyed by it)
        return getattr(factory, "cache_name", f"{factory.__module__}.{factory.__qualname__}")
    return repr(factory)


def _episode(task: tuple) -> dict:
    """One episode's row (evaluate's picklable unit of work, without faults or speeds)."""
    from dvs_rg.rollout.runner import run_episode

    factory, env_cfg, seed = task
    return run_episode((factory, env_cfg, seed, None))[0]


class Episodes:
    """Episode results by (controller, scenario, seed), computed in ``jobs`` processes and
    appended to ``path`` one JSON line each (an :class:`~dvs_rg.rollout.journal.EpisodeJournal`
    without lane speeds; a torn last line is ignored on reading)."""

    def __init__(self, path: Path, jobs: int, ray: str | None = None) -> None:
        from dvs_rg.rollout.journal import EpisodeJournal

        self.path = path
        self.jobs = jobs
        self.ray = ray
        self.journal = EpisodeJournal(path)
        self.computed = 0
        self._runner = TaskRunner(jobs, ray)  # its process pool is kept across calls

    @property
    def done(self) -> dict:
        """The cached episodes by key."""
        return self.journal.done

    @staticmethod
    def key(factory, env_cfg: EnvConfig, seed: int) -> str:
        text = f"{describe(factory)}|{env_cfg.sim!r}|{env_cfg.action_step}|{seed}"
        return hashlib.sha256(text.encode()).hexdigest()[:20]

    def run(self, factory, env_cfg: EnvConfig, seeds: list[int]) -> list[dict]:
        keys = [self.key(factory, env_cfg, s) for s in seeds]
        todo = [(k, s) for k, s in zip(keys, seeds, strict=True) if k not in self.done]
        if todo:
            rows = self._runner.map(_episode, [(factory, env_cfg, s) for _, s in todo])
            for (k, _), row in zip(todo, rows, strict=True):
                self.journal.add(k, row)
            self.computed += len(todo)
        return [self.done[k][0] for k in keys]

    def close(self) -> None:
        self._runner.close()
