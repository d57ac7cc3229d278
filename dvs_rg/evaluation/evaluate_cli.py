"""The command line of ``python -m dvs_rg.evaluate``, read and checked before torch and SUMO
load: a typo or a bad number is one error line at once, not after seconds of imports."""

from __future__ import annotations

import argparse
from pathlib import Path

from dvs_rg.config.controllers import VARIANTS
from dvs_rg.config.seeds import EVALUATE_TEST
from dvs_rg.core.errors import ConfigError, check_out_dir
from dvs_rg.sim.config import SimConfig
from dvs_rg.sim.layouts import controlled_lanes

#: The default test demand seeds (disjoint from training's and from validation's 10001-).
TEST_SEEDS = EVALUATE_TEST
#: The controllers every evaluation runs (unless a run is of that experiment).
ALWAYS = ("no_vsl", "rule")
#: Which policy of a run is evaluated: best.pt (picked on the validation seeds) or the last.
CHECKPOINTS = ("best", "last")


def parse(argv: list[str] | None = None, description: str | None = None):
    """``(parser, args)`` of the evaluate command, the cheap checks done (argparse exits on
    a bad value with one ``error:`` line)."""
    parser = argparse.ArgumentParser(prog="python -m dvs_rg.evaluate", description=description)
    parser.add_argument("runs", nargs="*", type=Path, help="run folders or sweep folders")
    parser.add_argument("--policy", nargs="+", type=Path, default=[], metavar="FILE",
                        help="policy files (policy.pt), evaluated like runs, with or without them")  # fmt: skip
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--seeds", type=int, nargs="+", default=None, help=f"default {TEST_SEEDS}")
    parser.add_argument("--episodes", type=int, default=None, help="the first N test seeds")
    parser.add_argument("--per-run", action="store_true", help="one row per run instead of per method")
    parser.add_argument("--fixed", action="append", default=[], metavar="V1,V2,...",
                        help="also evaluate a fixed plan of limits (m/s, one per lane); repeatable")  # fmt: skip
    parser.add_argument("--jobs", type=int, default=1, help="parallel processes (one episode each)")
    parser.add_argument("--ray", nargs="?", const="local", default=None, metavar="ADDRESS",
                        help="run the episodes as Ray tasks: on a local Ray instance, or on the cluster at "
                             "ADDRESS (needs the [ray] extra); the rows equal a serial run's")  # fmt: skip
    parser.add_argument("--checkpoint", choices=CHECKPOINTS, default="best",
                        help="each run's policy: the best on the validation seeds (best.pt, "
                             "else the last) or the last (checkpoint.pt); default best")  # fmt: skip
    parser.add_argument("--faults", nargs="+", default=None, metavar="PROFILE",
                        help="sensor-fault profiles (conf/faults/*.yaml): one table per profile in "
                             "OUT/PROFILE/ and OUT/robustness.md")  # fmt: skip
    extra = sorted(v for v in VARIANTS if v not in ALWAYS)
    parser.add_argument("--controller", nargs="+", default=[], metavar="NAME",
                        help=f"also evaluate these controllers that do not learn (the registry's variants: "
                             f"{', '.join(extra)}), with their default settings")  # fmt: skip
    parser.add_argument("--mtfc", action="store_true", help="as --controller mtfc: MTFC, one PI loop, default gains")
    parser.add_argument("--mtfc-lanes", action="store_true",
                        help="as --controller mtfc_lanes: lane-differentiated MTFC (a PI loop per lane)")  # fmt: skip
    parser.add_argument("--time-to-teleport", type=int, default=None, metavar="SECONDS",
                        help="every method's SUMO --time-to-teleport instead of its saved one (-1: never, "
                             "the project's default; SUMO's own default is 300)")  # fmt: skip
    parser.add_argument("--keep-episodes", action="store_true",
                        help="keep OUT/episodes.partial.jsonl when done, so that a later evaluation into OUT "
                             "with more methods runs only the new ones")  # fmt: skip
    args = parser.parse_args(argv)
    for name in args.controller:
        if name not in extra:
            parser.error(f"--controller {name} is not allowed: one of {extra} (No-VSL and DVS-Rule always run)")
    args.controller = list(dict.fromkeys([*args.controller, *(["mtfc"] * args.mtfc), *(["mtfc_lanes"] * args.mtfc_lanes)]))
    # every number and path is checked here, before torch and SUMO load: one line each
    if args.jobs < 1:
        parser.error(f"--jobs={args.jobs} is not allowed: a number >= 1")
    for seed in args.seeds or []:
        if not 0 <= seed < 2**31:
            parser.error(f"--seeds {seed} is not allowed: demand seeds in [0, 2**31)")
    if args.time_to_teleport is not None and not (args.time_to_teleport == -1 or args.time_to_teleport > 0):
        parser.error(f"--time-to-teleport={args.time_to_teleport} is not allowed: -1 (never) or seconds > 0")
    if args.episodes is not None and args.episodes < 1:
        parser.error(f"--episodes={args.episodes} is not allowed: a number >= 1")
    try:
        check_out_dir(args.out)
    except ConfigError as exc:
        parser.error(str(exc))
    for path in args.runs:
        if not path.exists():
            parser.error(f"{path}: no such run or sweep folder")
    if not args.runs and not args.policy:  # the plans run on the default scenario: checked now
        from dvs_rg.config.schemas import EnvConfig

        sim = EnvConfig().sim
        for plan in args.fixed:
            try:
                check_plan(plan, sim)
            except ConfigError as exc:
                parser.error(str(exc))
    return parser, args


def check_plan(plan: str, sim: SimConfig) -> list[float]:
    """The limits of ``--fixed PLAN`` (comma-separated m/s): one per controlled lane of
    ``sim``, each in [v_min, v_max], else a :class:`ConfigError` naming the plan as typed."""
    try:
        limits = [float(v) for v in plan.split(",")]
    except ValueError:
        raise ConfigError(f"--fixed {plan} is not allowed: comma-separated speeds in m/s") from None
    lanes = len(controlled_lanes(sim))  # read from the network; SUMO not started
    if len(limits) != lanes:
        raise ConfigError(
            f"--fixed {plan} is not allowed: {lanes} speeds, one per controlled lane ({len(limits)} given)"
        )
    if not all(sim.v_min <= v <= sim.v_max for v in limits):
        raise ConfigError(f"--fixed {plan} is not allowed: speeds in [{sim.v_min:g}, {sim.v_max:g}] m/s")
    return limits

