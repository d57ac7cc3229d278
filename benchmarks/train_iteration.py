"""Wall time of a training iteration, split into collection and update, and the share of
time spent outside SUMO (a worker's time inside ``simulationStep`` against the wall time),
and ``iteration_over_sumo``: the iteration's wall time over its episodes' SUMO time.

Runs ``--iterations`` iterations of an experiment with the default budget per iteration
(one full episode per worker, 2 workers) and no evaluation.
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
from pathlib import Path

from hydra import compose, initialize_config_dir

from benchmarks.common import parse_args, write_result
from dvs_rg.config import register_configs
from dvs_rg.train import run

CONF = str(Path(__file__).resolve().parents[1] / "conf")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--experiment", default="rg")
    parser.add_argument("--iterations", type=int, default=3)
    args = parse_args(parser, "train_iteration", argv)
    register_configs()
    with tempfile.TemporaryDirectory() as out, initialize_config_dir(config_dir=CONF, version_base="1.3"):
        cfg = compose(
            "config",
            overrides=[
                f"+experiment={args.experiment}",
                f"algo.iterations={args.iterations}",
                f"logger.eval_every={args.iterations + 1}",
                "logger.progress=false",
                f"out_dir={out}",
            ],
        )
        run(cfg)
        history = json.loads((Path(out) / "history.json").read_text())
    timing = [r["timing"] for r in history if "timing" in r]

    def mean(key: str) -> float:
        return round(statistics.mean(t[key] for t in timing), 3)

    write_result(
        "train_iteration",
        {
            "experiment": args.experiment,
            "iterations": len(timing),
            "steps_per_iteration": history[-1]["frames"] // len(timing),
            "collect_s": mean("collect_s"),
            "update_s": mean("update_s"),
            "iteration_s": round(mean("collect_s") + mean("update_s"), 3),
            "steps_per_s": mean("steps_per_s"),
            "share_outside_sumo": mean("share_outside_sumo"),
            "iteration_over_sumo": mean("iteration_over_sumo"),
        },
        args,
    )


if __name__ == "__main__":
    main()
