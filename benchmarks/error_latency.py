"""How long a command takes to answer a typo or a bad value (issue 23: "within about 2 s").

Each command below is run as a user types it, ``--rounds`` times, and timed from start to
exit: argument and config errors are read and checked before torch, torchrl and SUMO load
(a resume's checkpoint is read with torch, before torchrl and SUMO).
The figure is each command's median wall time and its exit status (2: a usage error).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time

from benchmarks.common import RESULTS, median, parse_args, write_result

#: A typo or a bad value for each command-line entry point.
TYPOS = {
    "train": ["-m", "dvs_rg.train", "+experiment=rgg"],
    "train_scenario": ["-m", "dvs_rg.train", "+experiment=rg", "scenario=lanedrp"],
    "train_value": ["-m", "dvs_rg.train", "+experiment=rg", "env.sim.v_min=50"],
    "train_resume": ["-m", "dvs_rg.train", "+experiment=rg", "resume=no_such_run/"],
    "evaluate": ["-m", "dvs_rg.evaluate", "--seeds", "abc", "--out", "eval/"],
    "evaluate_plan": ["-m", "dvs_rg.evaluate", "--fixed", "20,20,20", "--out", "eval/"],
    "headroom": ["-m", "dvs_rg.headroom", "lanedrp"],
    "replay": ["-m", "dvs_rg.replay", "no_vsl", "--seed", "abc"],
}


def _time(args: list[str]) -> tuple[float, int]:
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, *args], cwd=RESULTS.parents[1], capture_output=True, text=True, timeout=120)
    return time.perf_counter() - start, proc.returncode


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--rounds", type=int, default=3)
    args = parse_args(parser, "error_latency", argv)
    figures = {}
    for name, command in TYPOS.items():
        runs = [_time(command) for _ in range(args.rounds)]
        figures[name] = {"command": "python " + " ".join(command), "median_s": round(median([t for t, _ in runs]), 2),
                         "exit_status": runs[0][1]}  # fmt: skip
    figures["slowest_median_s"] = max(f["median_s"] for f in figures.values())
    write_result("error_latency", figures, args)


if __name__ == "__main__":
    main()
