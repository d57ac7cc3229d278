"""Wall time of a training iteration for each way of collecting (``env.collector``), side by
side: collection and update, the share of time outside SUMO (a worker's time inside
``simulationStep`` against the wall time), and ``iteration_over_sumo``, the iteration's
wall time over its episodes' SUMO time (target <= 1.3). Beside it, the split of
``dvs_rg.training.timing``: the workers' time reading SUMO every second (``readings_s``), their own
time on the critical path (``critical_s``, SUMO plus readings, waiting for the slowest) and
``floor_over_sumo``, the ratio an iteration would reach if everything else took no time.
``--python-readings`` adds, in the same rounds, runs of those collectors with the Python
per-second readings (``DVS_RG_READINGS=python``, inherited by the workers) under
``<collector>/python``.

Each collector runs ``--iterations`` iterations of an experiment with the default budget
per iteration (one full episode per worker, ``--workers`` workers) and no evaluation; the
first iteration (which starts SUMO and warms the caches) is left out of the means, and the
runs alternate ``--rounds`` times. The top-level ``iteration_over_sumo`` is the default
collector's (``env.collector`` of the composed config).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import statistics
import tempfile
from collections.abc import Iterator
from pathlib import Path

from hydra import compose, initialize_config_dir

from benchmarks.common import parse_args, write_result
from dvs_rg.config.schemas import COLLECTORS, register_configs
from dvs_rg.sim.native import NativeBuildError, library_path
from dvs_rg.training.train import run

CONF = str(Path(__file__).resolve().parents[1] / "conf")
KEYS = (
    "collect_s", "update_s", "steps_per_s", "sumo_s", "readings_s", "critical_s", "pipeline_s",
    "share_outside_sumo", "iteration_over_sumo", "readings_over_sumo", "floor_over_sumo",
)  # fmt: skip


def timings(
    experiment: str, iterations: int, workers: int, collector: str, extra: list[str], readings: str = "auto"
) -> list[dict]:
    """The timing records of one short run's iterations after its first."""
    with (
        tempfile.TemporaryDirectory() as out,
        initialize_config_dir(config_dir=CONF, version_base="1.3"),
        readings_pass(readings),
    ):
        cfg = compose(
            "config",
            overrides=[
                f"+experiment={experiment}",
                f"algo.iterations={iterations}",
                f"logger.eval_every={iterations + 1}",
                "logger.progress=false",
                f"env.num_workers={workers}",
                f"env.collector={collector}",
                f"out_dir={out}",
                *extra,
            ],
        )
        run(cfg)
        history = json.loads((Path(out) / "history.json").read_text())
    return [r["timing"] for r in history if "timing" in r][1:]


@contextlib.contextmanager
def readings_pass(readings: str) -> Iterator[None]:
    """``DVS_RG_READINGS`` set to ``readings`` for this process and the workers it starts."""
    before = os.environ.get("DVS_RG_READINGS")
    os.environ["DVS_RG_READINGS"] = readings
    try:
        yield
    finally:
        if before is None:
            os.environ.pop("DVS_RG_READINGS")
        else:
            os.environ["DVS_RG_READINGS"] = before


def compiled_readings() -> bool:
    """Whether the compiled per-second readings build here (else "auto" ran Python)."""
    try:
        library_path()
    except NativeBuildError:
        return False
    return True


def default_collector(experiment: str) -> str:
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        return compose("config", overrides=[f"+experiment={experiment}", "out_dir=."]).env.collector


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--experiment", default="rg")
    parser.add_argument("--iterations", type=int, default=4, help="per run, the first left out")
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--collectors", nargs="+", default=["parallel", "processes"], choices=COLLECTORS)
    parser.add_argument("--python-readings", nargs="*", default=["parallel"], choices=COLLECTORS,
                        help="collectors to run once more with the Python per-second readings")  # fmt: skip
    parser.add_argument("--override", nargs="*", default=[], help="more Hydra overrides for every run")
    args = parse_args(parser, "train_iteration", argv)
    register_configs()
    runs = [(c, c, "auto") for c in args.collectors] + [
        (f"{c}/python", c, "python") for c in args.python_readings
    ]
    records: dict[str, list[dict]] = {name: [] for name, _, _ in runs}
    for _ in range(args.rounds):
        for name, collector, readings in runs:
            records[name] += timings(
                args.experiment, args.iterations, args.workers, collector, args.override, readings
            )
    by_collector = {}
    for collector, timing in records.items():
        means = {k: round(statistics.mean(t[k] for t in timing), 3) for k in KEYS}
        means["iteration_s"] = round(means["collect_s"] + means["update_s"], 3)
        means["iterations_measured"] = len(timing)
        by_collector[collector] = means
    default = default_collector(args.experiment)
    headline = by_collector.get(default) or next(iter(by_collector.values()))
    write_result(
        "train_iteration",
        {
            "experiment": args.experiment,
            "workers": args.workers,
            "default_collector": default,
            "iteration_over_sumo": headline["iteration_over_sumo"],
            "target_iteration_over_sumo": 1.3,
            # what the ratio would be if the policy, plumbing, resets and update took no time
            "floor_over_sumo": headline["floor_over_sumo"],
            "compiled_readings": compiled_readings(),
            "collectors": by_collector,
        },
        args,
    )


if __name__ == "__main__":
    main()
