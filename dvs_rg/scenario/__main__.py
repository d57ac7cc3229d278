"""``python -m dvs_rg.scenario build --seed S --out DIR``: the scenario on disk."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from dvs_rg.core.errors import ConfigError, check_out_dir
from dvs_rg.scenario.export import write_scenario
from dvs_rg.scenario.road import SCENARIOS, get_scenario


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m dvs_rg.scenario", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    build = sub.add_parser("build", help="write the network, the routes of one seed and a .sumocfg")
    build.add_argument("--scenario", default="merge", help=f"a shipped road {sorted(SCENARIOS)} or a road file (.yaml)")
    build.add_argument(
        "--preset", default=None, help="a preset of conf/scenario/ (demand, drivers); overrides --scenario"
    )
    build.add_argument("--seed", type=int, default=0, help="demand and SUMO seed (>= 0)")
    build.add_argument("--out", type=Path, required=True, help="output folder")
    args = parser.parse_args(argv)
    try:
        if not 0 <= args.seed < 2**31:
            raise ConfigError(f"--seed={args.seed} is not allowed: a whole number in [0, 2**31)")
        check_out_dir(args.out)
        if args.preset is not None:
            from dvs_rg.config.presets import scenario_preset

            spec = scenario_preset(args.preset)[1].spec(args.seed)  # the seed's own demand level
        else:
            spec = get_scenario(args.scenario)
        paths = write_scenario(spec, args.seed, args.out)
    except ConfigError as exc:
        parser.error(str(exc))
    for kind, path in paths.items():
        print(f"{kind}: {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
