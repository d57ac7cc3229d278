"""``python -m dvs_rg.replay``'s command line, read and checked before torch and SUMO load:
a typo is refused at once (``benchmarks/error_latency.py``)."""

from __future__ import annotations

import argparse
from pathlib import Path

from dvs_rg.core.errors import ConfigError, check_out_dir


def parse(argv: list[str] | None, doc: str | None) -> tuple[argparse.ArgumentParser, argparse.Namespace]:
    """The parser and its arguments, the numbers and ``--snapshot`` checked (a usage error)."""
    parser = argparse.ArgumentParser(prog="python -m dvs_rg.replay", description=doc,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    parser.add_argument("target", metavar="POLICY_OR_RUN",
                        help="a policy.pt, a run folder, best.pt, checkpoint.pt or a controller that does not "
                             "learn (no_vsl, rule, mtfc, ...)")  # fmt: skip
    parser.add_argument("--seed", type=int, required=True, help="the demand seed of the episode")
    parser.add_argument("--window-end", type=int, default=None, metavar="T",
                        help="end the episode at T s (default: the config's window end)")  # fmt: skip
    parser.add_argument("--faults", default=None, metavar="PROFILE",
                        help="a sensor-fault profile (conf/faults/*.yaml, default none): the episode that "
                             "python -m dvs_rg.evaluate --faults PROFILE runs on the same seed")  # fmt: skip
    parser.add_argument("--road", default=None, metavar="ROAD",
                        help="run a policy file on this road (a shipped name or a road file) instead of its own: "
                             "refused, both roads named, unless --any-road")  # fmt: skip
    parser.add_argument("--any-road", action="store_true",
                        help="with --road: try the policy on a road it was not trained on, on purpose (it "
                             "needs as many state and controlled lanes as its own road)")  # fmt: skip
    parser.add_argument("--gui", action="store_true", help="watch the episode in sumo-gui")
    parser.add_argument("--snapshot", type=Path, default=None, metavar="DIR",
                        help="run sumo-gui headless under Xvfb; PNG frames and replay.gif into DIR")  # fmt: skip
    parser.add_argument("--every", type=int, default=1, metavar="K", help="a frame every K intervals (default 1)")
    parser.add_argument("--delay", type=int, default=0, metavar="MS",
                        help="sumo-gui's delay per simulated second in ms (default 0)")  # fmt: skip
    parser.add_argument("--no-progress", action="store_true",
                        help="no progress bar (there is none when stderr is not a terminal)")  # fmt: skip
    args = parser.parse_args(argv)
    if not 0 <= args.seed < 2**31:
        parser.error(f"--seed={args.seed} is not allowed: a demand seed in [0, 2**31)")
    if args.any_road and args.road is None:
        parser.error("--any-road is not allowed without --road: it lets a policy run on the road --road names")
    if args.every < 1:
        parser.error(f"--every={args.every} is not allowed: a number of intervals >= 1")
    if args.delay < 0:
        parser.error(f"--delay={args.delay} is not allowed: milliseconds >= 0")
    if args.snapshot is not None:
        try:
            check_out_dir(args.snapshot, "--snapshot")
        except ConfigError as exc:
            parser.error(str(exc))
    return parser, args
