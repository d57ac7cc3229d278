"""Finished episodes kept as they finish, so that a stopped evaluation goes on where it stopped.

An evaluation of several methods on 24 seeds takes hours; a late failure or a Ctrl-C used
to lose all of it. :class:`EpisodeJournal` appends each finished episode to
``OUT/episodes.partial.jsonl`` (one JSON line; a torn last line is ignored), keyed by what
the episode depends on: the method's name, its weights (a trained policy) or its settings,
the environment config, the sensor-fault profile and the demand seed; a trained policy's
key names the action path too (:data:`~dvs_rg.rollout.action_path.ACTION_PATH`). Rerunning the same
command reads them back and runs only the rest; the journal is removed once the results are
written. A journal that holds episodes of another action path is refused
(:class:`~dvs_rg.core.errors.ConfigError`): its rows could not be compared with new ones.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch

from dvs_rg.core.errors import ConfigError
from dvs_rg.rollout.action_path import ACTION_PATH, learned

JOURNAL = "episodes.partial.jsonl"


def policy_id(policy) -> str:
    """What a policy is: no control, a trained module (a hash of its weights, and the action
    path that posts its limits) or a controller factory (its type and settings)."""
    if policy is None:
        return "no_vsl"
    if isinstance(policy, torch.nn.Module):
        digest = hashlib.sha256()
        for name, tensor in policy.state_dict().items():
            digest.update(name.encode())
            digest.update(tensor.detach().cpu().contiguous().numpy().tobytes())
        path = f"@{ACTION_PATH}" if learned(policy) else ""
        return f"module:{digest.hexdigest()[:20]}{path}"
    settings = getattr(policy, "config", None) or getattr(policy, "limits", None)
    cached = getattr(policy, "cache_name", None)  # a factory's name where it was first defined
    if cached is None:
        name = getattr(policy, "__qualname__", type(policy).__qualname__)
        cached = f"{getattr(policy, '__module__', '')}.{name}"
    return f"{cached}({settings!r})"


def episode_key(name: str, policy, env_cfg, seed: int, faults) -> str:
    """What an episode depends on, hashed: the policy, the environment, the sensor faults
    (none, however given) and the demand seed. ``name`` is not in it: the same policy under
    another name (a run folder and its shipped policy file) runs the same episode, so one
    evaluation's journal serves another's."""
    del name
    no_faults = faults is None or getattr(faults, "kind", None) in (None, "none")
    text = f"{policy_id(policy)}|{env_cfg!r}|{'none' if no_faults else repr(faults)}|{seed}"
    return hashlib.sha256(text.encode()).hexdigest()[:24]


class EpisodeJournal:
    """``(row, speeds)`` of finished episodes by key, appended to ``path`` as they finish
    (``speeds`` None where they were not kept: the headroom study's cache)."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self.done: dict[str, tuple[dict, np.ndarray | None]] = {}
        if self.path.exists():
            for line in self.path.read_text().splitlines():
                try:
                    record = json.loads(line)
                except json.JSONDecodeError:  # a line torn by a crash
                    continue
                made = record.get("action_path", ACTION_PATH)
                if made != ACTION_PATH:
                    raise ConfigError(
                        f"{self.path} holds episodes made under action path {made!r}, not this code's "
                        f"{ACTION_PATH!r}: remove it (or pick another --out) to evaluate afresh"
                    )
                speeds = record.get("speeds")
                self.done[record["key"]] = (
                    record["row"], None if speeds is None else np.asarray(speeds, dtype=np.float32)
                )
        self.resumed = len(self.done)
        #: Called after each :meth:`add` (a progress line).
        self.on_add: Callable[[], None] | None = None

    def add(self, key: str, row: dict, speeds: np.ndarray | None = None) -> None:
        self.done[key] = (row, speeds)
        record = {"key": key, "action_path": ACTION_PATH, "row": row}
        if speeds is not None:
            record["speeds"] = np.asarray(speeds).tolist()
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with self.path.open("a") as f:
            f.write(json.dumps(record) + "\n")
            f.flush()
        if self.on_add is not None:
            self.on_add()

    def remove(self) -> None:
        self.path.unlink(missing_ok=True)
