"""Measured scaling on this machine, and an Amdahl projection from it (needs the [ray] extra).

- ``sweep``: the same 4 short training jobs (``+experiment=rg smoke=true seed=0..3``, one
  SUMO worker each) on Hydra's basic launcher (one after another) and on the Ray launcher
  (``hydra/launcher=ray_jobs``: each job a Ray task reserving its one CPU).
- ``evaluation``: no-control episodes of ``--seeds`` demand seeds as Ray tasks on a local
  instance of 1 and of 2 CPUs, in episodes per second.
- ``iteration``: training steps per second of ``+experiment=rg`` at ``env.num_workers`` 1
  and 2 (``benchmarks.train_iteration``'s runs, default collector).
- ``projection``: from each measured 2-CPU speedup S, the serial fraction
  f = 2/S - 1 (Amdahl with p = 2), and the speedups 1/(f + (1-f)/n) that Amdahl's law
  projects for n = 8, 32 and 128 cores. A projection, not a measurement: it assumes every
  added core is as fast as these two, which share one machine.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchmarks.common import parse_args, write_result
from dvs_rg.config.seeds import first_test

ROOT = Path(__file__).resolve().parents[1]
CORES = (8, 32, 128)


def sweep_seconds(launcher: str | None, jobs: int) -> float:
    """Wall seconds of a Hydra multirun of ``jobs`` smoke jobs."""
    with tempfile.TemporaryDirectory() as out:
        cmd = [sys.executable, "-m", "dvs_rg.train", "-m", "+experiment=rg", "smoke=true",
               "env.num_workers=1", "logger.eval_jobs=1", f"seed={','.join(map(str, range(jobs)))}",
               f"hydra.sweep.dir={out}"]  # fmt: skip
        if launcher:
            cmd.insert(4, f"hydra/launcher={launcher}")
        start = time.perf_counter()
        proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
        seconds = time.perf_counter() - start
        if proc.returncode != 0:
            raise RuntimeError(f"{' '.join(cmd)} failed:\n{proc.stderr[-3000:]}")
        done = sorted(p.parent.name for p in Path(out).glob("*/history.json"))
        if len(done) != jobs:
            raise RuntimeError(f"{' '.join(cmd)}: {len(done)} of {jobs} jobs finished")
    return seconds


def evaluation_rate(seeds: list[int], cpus: int) -> float:
    """No-control episodes per second as Ray tasks on a local instance of ``cpus`` CPUs."""
    import ray

    from dvs_rg.config.schemas import EnvConfig
    from dvs_rg.rollout.runner import run_all

    ray.init(num_cpus=cpus, include_dashboard=False, log_to_driver=False)
    try:
        run_all([("warm", "warm", None, EnvConfig())], seeds[:cpus], None, 1, "local")  # start the workers
        start = time.perf_counter()
        run_all([("no_vsl", "no_vsl", None, EnvConfig())], seeds, None, 1, "local")
        return len(seeds) / (time.perf_counter() - start)
    finally:
        ray.shutdown()


def steps_per_second(workers: int, iterations: int) -> float:
    from benchmarks.train_iteration import timings
    from dvs_rg.config.schemas import register_configs

    register_configs()
    records = timings("rg", iterations, workers, "parallel", [])
    return sum(r["steps_per_s"] for r in records) / len(records)


def amdahl(speedup: float) -> dict:
    """The serial fraction behind a 2-core ``speedup`` and its projection to :data:`CORES`."""
    serial = min(max(2.0 / speedup - 1.0, 0.0), 1.0)
    return {
        "measured_speedup_2": round(speedup, 3),
        "serial_fraction": round(serial, 3),
        "projected_speedup": {str(n): round(1.0 / (serial + (1.0 - serial) / n), 2) for n in CORES},
    }


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--jobs", type=int, default=4, help="jobs in each sweep")
    parser.add_argument("--seeds", type=int, nargs="+", default=list(first_test(4)))
    parser.add_argument("--iterations", type=int, default=4, help="per run, the first left out")
    args = parse_args(parser, "scaling", argv)
    try:
        import ray  # noqa: F401
    except ImportError:
        parser.error("needs the [ray] extra: pip install -e '.[ray]'")
    basic = sweep_seconds(None, args.jobs)
    on_ray = sweep_seconds("ray_jobs", args.jobs)
    rate = {cpus: evaluation_rate(args.seeds, cpus) for cpus in (1, 2)}
    steps = {workers: steps_per_second(workers, args.iterations) for workers in (1, 2)}
    write_result(
        "scaling",
        {
            "sweep": {
                "jobs": args.jobs,
                "basic_launcher_s": round(basic, 1),
                "ray_launcher_s": round(on_ray, 1),
                "speedup": round(basic / on_ray, 3),
            },
            "evaluation": {
                "seeds": args.seeds,
                "episodes_per_s": {str(c): round(r, 3) for c, r in rate.items()},
                "speedup": round(rate[2] / rate[1], 3),
            },
            "iteration": {
                "steps_per_s": {str(w): round(s, 2) for w, s in steps.items()},
                "speedup": round(steps[2] / steps[1], 3),
            },
            "projection": {
                "note": "Amdahl's law from the 2-core speedups; a projection, not a measurement",
                "evaluation": amdahl(rate[2] / rate[1]),
                "iteration": amdahl(steps[2] / steps[1]),
            },
        },
        args,
    )


if __name__ == "__main__":
    main()
