"""A reset (restart from the saved warm-up state) against a cold start with warm-up.

Cold: an empty cache, so the demand is generated, the network filled from ``warmup_begin``
in a fresh ``sumo`` process and its state saved, then loaded. Warm: the state is cached,
so a reset is one ``--load-state`` start plus the lead-in interval before the window.
"""

from __future__ import annotations

import argparse
import os
import tempfile

from benchmarks.common import median, parse_args, timed, write_result
from dvs_rg.sim.config import SimConfig
from dvs_rg.sim.session import SumoSession


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--rounds", type=int, default=5)
    args = parse_args(parser, "reset", argv)
    config = SimConfig()
    session = SumoSession(config)  # the network is built (or taken from the cache) here
    previous = os.environ.get("DVS_RG_CACHE")
    cold, warm = [], []
    try:
        for k in range(args.rounds):
            with tempfile.TemporaryDirectory() as tmp:
                os.environ["DVS_RG_CACHE"] = tmp
                cold.append(timed(lambda k=k: session.reset(100 + k)))
                warm.append(median([timed(lambda k=k: session.reset(100 + k)) for _ in range(3)]))
    finally:
        session.close()
        if previous is None:
            os.environ.pop("DVS_RG_CACHE", None)
        else:
            os.environ["DVS_RG_CACHE"] = previous
    write_result(
        "reset",
        {
            "warmup_s_simulated": config.window_begin - config.control_interval - config.warmup_begin,
            "lead_in_s_simulated": config.control_interval,
            "cold_start_s": round(median(cold), 4),
            "reset_s": round(median(warm), 4),
            "cold_over_reset": round(median(cold) / median(warm), 1),
            "rounds": args.rounds,
        },
        args,
    )


if __name__ == "__main__":
    main()
