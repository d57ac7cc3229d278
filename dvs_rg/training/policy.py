"""A policy file for sharing: the actor's weights, what rebuilds it, and the scenario it knows.

``policy.pt`` (written beside ``best.pt`` by training) holds only

- ``format`` ("dvs-rg-policy") and ``version``;
- ``actor``: the deterministic actor's ``state_dict`` (tensors; empty for the controllers
  that do not learn);
- ``config``: the run's config sections that rebuild the actor and its action path
  (``env`` with ``sim``, ``model``, ``algo.name``, ``experiment``, ``seed``, and ``rule`` /
  ``mtfc`` for DVS-Rule and MTFC);
- ``fingerprint``: the scenario it was trained on (``scenario``, ``network_hash``, the state
  ``lane_ids`` and the ``controlled_lanes``), which evaluation compares with what the config
  builds here before it loads the weights (:func:`check_fingerprint`).

No optimiser, critic, replay buffer or history: a shared file carries nothing else. It is
read with ``torch.load(weights_only=True)``, so a crafted pickle is refused before it runs.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch

from dvs_rg.config.controllers import CONTROLLERS
from dvs_rg.core.files import atomic_path
from dvs_rg.scenario.network import network_hash
from dvs_rg.sim.config import SimConfig
from dvs_rg.sim.layouts import controlled_lanes, scenario_layout
from dvs_rg.training.checkpoint import CONFIG, CheckpointError, require_keys, safe_load
from dvs_rg.training.checkpoint import FORMAT as CHECKPOINT_FORMAT

FORMAT = "dvs-rg-policy"
VERSION = 1
#: The policy file's name in a run folder, beside ``best.pt``.
POLICY = "policy.pt"

REQUIRED: dict[str, type | tuple[type, ...]] = {"actor": dict, "config": dict, "fingerprint": dict}
FINGERPRINT: dict[str, type | tuple[type, ...]] = {
    "scenario": str,
    "network_hash": str,
    "lane_ids": list,
    "controlled_lanes": list,
}


def fingerprint(sim: SimConfig) -> dict[str, Any]:
    """The scenario ``sim`` builds here: its road's name (a shipped road's is its
    ``scenario``; a road file's, its ``name``, wherever the file lies), network hash, state
    and controlled lanes.

    Reads the (cached) network; SUMO is not started.
    """
    spec = sim.spec()
    return {
        "scenario": spec.name,
        "network_hash": network_hash(spec),
        "lane_ids": list(scenario_layout(sim).lane_ids),
        "controlled_lanes": list(controlled_lanes(sim)),
    }


def policy_config(raw: dict) -> dict[str, Any]:
    """The sections of a run's config that rebuild its actor and action path."""
    name = raw["algo"]["name"]
    config = {key: raw[key] for key in ("env", "model", "experiment", "seed")}
    config["algo"] = {"name": name}
    if name in CONTROLLERS:  # its settings: in its algo section (version 1 files: a section of its name)
        config["algo"] = dict(raw["algo"])
        if name in raw:
            config[name] = raw[name]
    return config


def save_policy(path: Path, actor_state: dict, raw_config: dict, layout_info: dict) -> Path:
    """Write the policy file ``path`` atomically (never half-written).

    ``actor_state``: the actor's ``state_dict``; ``raw_config``: the run's whole config (only
    :func:`policy_config`'s sections are kept); ``layout_info``: :func:`fingerprint` of its
    simulation.
    """
    state = {
        "format": FORMAT,
        "version": VERSION,
        "actor": {key: value.detach().cpu() for key, value in actor_state.items()},
        "config": policy_config(raw_config),
        "fingerprint": dict(layout_info),
    }
    with atomic_path(Path(path)) as tmp:
        torch.save(state, tmp)
    return Path(path)


def load_policy(path: Path) -> dict[str, Any]:
    """Read a policy file; a missing, truncated, foreign or unsafe file gets a clear error.

    Only tensors and plain data are unpickled (``torch.load(weights_only=True)``): anything
    else, such as an object that would run code when loaded, is refused before it runs.
    A missing or mistyped key is a :class:`CheckpointError` naming it.
    """
    path = Path(path)
    if path.is_dir():
        path = path / POLICY
    if not path.is_file():
        raise CheckpointError(f"{path}: no policy file there (a {POLICY} or a run folder holding one)")
    state = safe_load(path, "policy file")
    if not isinstance(state, dict) or state.get("format") != FORMAT:
        tag = state.get("format") if isinstance(state, dict) else None
        hint = (
            " (it is a training checkpoint: pass its run folder instead)" if tag == CHECKPOINT_FORMAT else ""
        )
        raise CheckpointError(f"{path} is not a dvs-rg policy file (no format tag {FORMAT!r}){hint}")
    if state.get("version") != VERSION:
        raise CheckpointError(
            f"{path} has policy version {state.get('version')}; this dvs-rg reads {VERSION}"
        )
    require_keys(path, state, REQUIRED, "")
    require_keys(path, state["config"], CONFIG, "config.")
    require_keys(path, state["config"]["algo"], {"name": str}, "config.algo.")
    require_keys(path, state["fingerprint"], FINGERPRINT, "fingerprint.")
    for key, value in state["actor"].items():
        if not isinstance(value, torch.Tensor):
            raise CheckpointError(f"{path}: key 'actor.{key}' is a {type(value).__name__}, not a Tensor")
    return state


def _describe(info: dict) -> str:
    """``'merge' (22 state lanes, 5 controlled: m5_0..m5_4)``."""
    lanes = list(info["controlled_lanes"])
    span = ", ".join(lanes) if len(lanes) <= 2 else f"{lanes[0]}..{lanes[-1]}"
    return f"{info['scenario']!r} ({len(info['lane_ids'])} state lanes, {len(lanes)} controlled" + (
        f": {span})" if lanes else ")"
    )


def check_fingerprint(path: Path, saved: dict, here: dict, any_road: bool = False) -> None:
    """Refuse a policy whose scenario (``saved``) is not the one its config builds ``here``.

    The scenario's name, then its state and controlled lanes, then the network's hash (its
    sources, netconvert's options and version): the first that differs is named. With
    ``any_road`` (replay's ``--any-road``) another road is let through on purpose, where it
    has as many state and controlled lanes as the policy's own (its actor's input and output).
    """
    name = Path(path).name
    if any_road:
        for key, what in (("lane_ids", "state lanes"), ("controlled_lanes", "controlled lanes")):
            if len(saved[key]) != len(here[key]):
                raise CheckpointError(
                    f"{path}: --any-road runs {name} (trained on {_describe(saved)}) only on a road with as "
                    f"many {what}, and {_describe(here)} has {len(here[key])}, not {len(saved[key])}"
                )
        return
    if saved["scenario"] != here["scenario"]:
        raise CheckpointError(
            f"{path}: {name} was trained on scenario {_describe(saved)} but its config builds "
            f"{_describe(here)} here: the policy does not fit this scenario"
        )
    for key, what in (("lane_ids", "state lanes"), ("controlled_lanes", "controlled lanes")):
        if list(saved[key]) != list(here[key]):
            missing = [lane for lane in saved[key] if lane not in here[key]]
            extra = [lane for lane in here[key] if lane not in saved[key]]
            detail = "; ".join(
                part
                for part in (
                    f"not here: {missing}" if missing else "",
                    f"new here: {extra}" if extra else "",
                    "" if missing or extra else "the same lanes in another order",
                )
                if part
            )
            raise CheckpointError(
                f"{path}: the lane layout differs: {name} was trained on {_describe(saved)} but "
                f"its config builds {_describe(here)} here ({what} {detail})"
            )
    if saved["network_hash"] != here["network_hash"]:
        raise CheckpointError(
            f"{path}: the network of scenario {saved['scenario']!r} differs (hash "
            f"{saved['network_hash']} vs {here['network_hash']} here): its sources or "
            "netconvert's version changed since the policy was trained"
        )
