"""Replay one episode of a policy, a run or a baseline, interval by interval; watch it in sumo-gui.

``python -m dvs_rg.replay POLICY_OR_RUN --seed S [--window-end T] [--gui] [--snapshot DIR] [--every K]``

POLICY_OR_RUN is a policy file (``policy.pt``), a run folder (its ``policy.pt``, else its
``best.pt`` or ``checkpoint.pt``), a ``best.pt``/``checkpoint.pt``, or one of the controllers
that do not learn: ``no_vsl``, ``rule``, ``mtfc``, ``mtfc_lanes`` (on the default scenario).
The episode on demand seed S runs through evaluation's environment and action path (shared
limit, limit steps; the deterministic policy); one line per control interval gives its
time, the posted limit of every controlled lane (m/s), the interval's reward and the
running ``tts_system``, ``tst`` and ``npc``; the episode's metrics close the output.

``--gui`` runs the episode in sumo-gui (through TraCI; libsumo cannot drive the GUI):
lanes are coloured by their allowed speed (red at v_min, yellow, green at v_max; cyan: the
road's own limit) and each controlled lane's posted limit is written beside the road; the
window closes at the episode's end (``--delay MS`` slows each simulated second down).
``--snapshot DIR`` runs the GUI headless under Xvfb and writes a PNG frame every K
intervals (``--every``; frame k: the limits of interval k at its start, plus the final
state) and ``replay.gif`` of the frames.
"""

from __future__ import annotations

import contextlib
import io
import os
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

if __name__ == "__main__":  # a typo is refused before torch and SUMO load (dvs_rg.evaluation.replay_cli)
    from dvs_rg.evaluation.replay_cli import parse as _parse_early

    _parse_early(sys.argv[1:], __doc__)

import numpy as np
import torch
from torchrl.envs.utils import ExplorationType, set_exploration_type, step_mdp
from tqdm import tqdm

from dvs_rg.config.controllers import VARIANTS
from dvs_rg.config.metric_registry import COLUMNS
from dvs_rg.config.schemas import EnvConfig, FaultConfig
from dvs_rg.core import provenance
from dvs_rg.core.errors import ConfigError, SumoNotFoundError
from dvs_rg.evaluation.gui import SCREEN, GuiView, ReplayError, gui_settings, virtual_display, write_gif
from dvs_rg.evaluation.methods import load_policy_method, load_run, variant_policy
from dvs_rg.evaluation.replay_cli import parse
from dvs_rg.rollout.runner import episode_env, episode_policy, seed_faults
from dvs_rg.sim.jams import JAM_MINUTES, NONE, as_fields, jam_start
from dvs_rg.training.checkpoint import BEST, CheckpointError
from dvs_rg.training.policy import POLICY

#: The controllers that do not learn, by name (the registry's variants).
BASELINES = tuple(VARIANTS)
#: The running metrics of each interval's line.
RUNNING = ("tts_system", "tst", "npc")


def resolve(target: str, road: str | None = None, any_road: bool = False) -> tuple[str, str, object, EnvConfig]:
    """``(name, experiment, policy, env_cfg)`` of POLICY_OR_RUN (see the module's doc); with
    ``road``, a policy file on that road (``any_road``: one it was not trained on, on purpose)."""
    if road is not None:
        path = Path(target) / POLICY if Path(target).is_dir() else Path(target)
        if target in VARIANTS or not path.is_file() or path.name in (BEST, "checkpoint.pt"):
            raise ReplayError(f"--road={road!r} is not allowed with {target!r}: it runs a policy file (policy.pt) on a road")
        return load_policy_method(path, road, any_road)
    if target in VARIANTS:  # read now: a controller registered after import is one too
        return target, target, variant_policy(target), EnvConfig()
    path = Path(target)
    if path.is_dir():
        if (path / POLICY).is_file():
            return load_policy_method(path / POLICY)
        if (path / BEST).is_file() or (path / "checkpoint.pt").is_file():
            return load_run(path)
        raise ReplayError(f"{target!r} is a folder without {POLICY}, {BEST} or checkpoint.pt")
    if path.is_file():
        if path.name in (BEST, "checkpoint.pt"):
            return load_run(path.parent, "best" if path.name == BEST else "last")
        return load_policy_method(path)
    raise ReplayError(
        f"POLICY_OR_RUN {target!r} is neither a policy file, a run folder nor one of {', '.join(VARIANTS)}"
    )


def _line(start: int, end: int, lanes, limits, reward: float, metrics) -> str:
    posted = " ".join(f"{lane}={v:5.2f}" for lane, v in zip(lanes, limits, strict=True))
    running = "  ".join(f"{k} {float(metrics[k]):{'.3f' if k == 'tts_system' else '.0f'}}" for k in RUNNING)
    return f"{start}-{end} s  limits (m/s) {posted}  reward {reward:.4f}  {running}"


def replay(
    method: tuple[str, str, object, EnvConfig],
    seed: int,
    window_end: int | None = None,
    gui: bool = False,
    snapshot: Path | None = None,
    every: int = 1,
    delay: int = 0,
    progress: bool = True,
    faults: FaultConfig | None = None,
) -> dict:
    """One episode of ``method`` (:func:`resolve`) on demand ``seed`` (under the sensor-fault
    profile ``faults``, default none); prints a line per interval. Returns
    ``{"rows": [...], "metrics": {...}, "frames": [...], "gif": path}``."""
    name, experiment, policy, env_cfg = method
    sim = env_cfg.sim if window_end is None else replace(env_cfg.sim, window_end=window_end)
    env_cfg = replace(env_cfg, sim=sim)
    if every < 1:
        raise ConfigError(f"--every={every} is not allowed: a number of intervals >= 1")
    with contextlib.ExitStack() as stack:  # closed in reverse: SUMO, then Xvfb, on errors too
        if snapshot is not None:
            snapshot = Path(snapshot)
            snapshot.mkdir(parents=True, exist_ok=True)
            stack.enter_context(virtual_display())
            gui = True
        elif gui and not os.environ.get("DISPLAY"):
            raise ReplayError(
                "--gui needs a display (DISPLAY is not set): use --snapshot DIR to run it under Xvfb"
            )
        env = episode_env(env_cfg, [seed], faults)
        seed_faults(env, faults, seed)
        stack.callback(env.close, raise_if_closed=False)
        session = env.base_env.session
        view: GuiView | None = None
        if gui:
            folder = Path(stack.enter_context(tempfile.TemporaryDirectory(prefix="dvs-rg-gui-")))
            settings = folder / "view.xml"
            settings.write_text(gui_settings(sim, session.layout.road_speed_limit))
            session.gui = True
            width, height = SCREEN
            session.gui_args = ["--gui-settings-file", str(settings), "--start", "--quit-on-end",
                                "--window-size", f"{width},{height}", "--window-pos", "0,0",
                                "--delay", str(delay)]  # fmt: skip
        posted: list[np.ndarray] = []

        def post(limits: np.ndarray) -> None:  # the limits as SUMO gets them, after every action transform
            posted.append(np.asarray(limits, dtype=float))
            if view is not None:
                view.show(limits)

        session.on_post = post
        policy = episode_policy(policy, env)
        lanes = session.controlled_lanes
        tqdm.write(
            f"replay {name} ({experiment}) on scenario {sim.scenario!r}, demand seed {seed}: "
            f"{sim.window_begin}-{sim.window_end} s, {sim.steps_per_episode} intervals of "
            f"{sim.control_interval} s; limits on {', '.join(lanes)}"
            + (f"; sensor faults {faults.kind} at rate {faults.rate:g}" if faults is not None and faults.kind else "")
            + (" in sumo-gui" if gui else "")
        )
        rows = []
        total = 0.0
        jam = NONE
        with set_exploration_type(ExplorationType.DETERMINISTIC), torch.no_grad():
            if gui:
                with contextlib.redirect_stdout(io.StringIO()):  # TraCI's "Retrying" while sumo-gui loads
                    td = env.reset()
                view = GuiView(session._lib, session, snapshot, every)
            else:
                td = env.reset()
            bar = tqdm(
                total=sim.steps_per_episode, desc=name, unit="interval", disable=not progress, leave=False
            )
            stack.callback(bar.close)
            for _ in range(sim.steps_per_episode):
                start = session.time
                td = env.step(policy(td))
                nxt = td["next"]
                reward = float(nxt["reward"])
                total += reward
                metrics = {k: float(v) for k, v in nxt["metrics"].items()}
                row = {"start": start, "end": session.time, "limits": posted[-1].tolist(), "reward": reward,
                       **{k: metrics[k] for k in (*RUNNING, "trips")}}  # fmt: skip
                rows.append(row)
                tqdm.write(_line(start, session.time, lanes, posted[-1], reward, metrics))
                if jam == NONE:
                    jam = jam_start([r["trips"] for r in rows], [r["tst"] for r in rows],
                                    sim.control_interval, sim.window_begin)  # fmt: skip
                    if jam != NONE:
                        stopped = (rows[-1]["tst"] - rows[-2]["tst"]) / sim.control_interval if len(rows) > 1 else 0
                        tqdm.write(f"!! jammed from {jam:.0f} s: no vehicle has arrived since, for {JAM_MINUTES} "
                                   f"min, while about {stopped:.0f} stand still")  # fmt: skip
                bar.update()
                if bool(nxt["done"]):
                    break
                td = step_mdp(td)
            final = {k: metrics[k] for k in COLUMNS if k != "return"}
            final["return"] = total
            final.update(as_fields(jam))
            if view is not None:
                view.finish()
        env.close(raise_if_closed=False)  # waits for sumo-gui to quit: the frames are complete then
        result = {"rows": rows, "metrics": final, "frames": [], "gif": None}
        if snapshot is not None:
            result["frames"] = [p for p in view.written if p.is_file() and p.stat().st_size]
            result["gif"] = write_gif(result["frames"], snapshot / "replay.gif")
            provenance.write(snapshot, seeds=[seed])
        tqdm.write(
            "episode: "
            + "  ".join(f"{k} {v:.4f}" if k == "return" else f"{k} {v:.2f}" for k, v in final.items())
        )
        if rows:  # what the policy did: a plan whose limits never move ignores its state
            posted_all = np.array([r["limits"] for r in rows])
            result["limit_range"] = (posted_all.max(0) - posted_all.min(0)).tolist()
            tqdm.write("limits over the episode (min-max m/s): " + "  ".join(
                f"{lane}={lo:.2f}-{hi:.2f}" for lane, lo, hi in zip(lanes, posted_all.min(0), posted_all.max(0), strict=True)))  # fmt: skip
        if snapshot is not None:
            gif = f" and {result['gif']}" if result["gif"] else " (no GIF: Pillow is not installed)"
            tqdm.write(f"wrote {len(result['frames'])} frames to {snapshot}{gif}")
        return result


def main(argv: list[str] | None = None) -> dict:
    from dvs_rg.evaluation.evaluate import (
        fault_profile,  # the profiles of evaluate --faults, read the same way
    )

    parser, args = parse(argv, __doc__)
    try:
        method = resolve(args.target, args.road, args.any_road)
        faults = None if args.faults is None else fault_profile(args.faults)
    except (ReplayError, CheckpointError, ConfigError) as exc:
        parser.error(str(exc))
    if args.window_end is not None:
        try:
            replace(method[3].sim, window_end=args.window_end)  # checked before SUMO starts
        except ConfigError as exc:
            parser.error(f"--window-end={args.window_end}: {exc}")
    try:
        # the bar only on a terminal: in a file its redraws would mix into the interval lines
        progress = not args.no_progress and sys.stderr.isatty()
        return replay(method, args.seed, args.window_end, args.gui, args.snapshot, args.every, args.delay,
                      progress, faults)  # fmt: skip
    except (ReplayError, ConfigError, SumoNotFoundError) as exc:
        parser.error(str(exc))
    except Exception as exc:  # a SUMO or TraCI failure mid-episode: one line, not a traceback
        if os.environ.get("DVS_RG_DEBUG"):
            raise
        print(f"error: the replay failed: {type(exc).__name__}: {exc}", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
