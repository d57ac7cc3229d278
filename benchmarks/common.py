"""What every benchmark shares: timing, machine facts, the JSON result file."""

from __future__ import annotations

import json
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

from dvs_rg.files import atomic_write_text

RESULTS = Path(__file__).resolve().parent / "results"


def timed(fn: Callable[[], object]) -> float:
    """Wall seconds of one call of ``fn``."""
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


def median(values: list[float]) -> float:
    return statistics.median(values)


def write_result(name: str, figures: dict) -> Path:
    """Print ``figures`` and write them, with the machine and the command, as JSON."""
    record = {
        "benchmark": name,
        "command": f"python -m benchmarks.{name} " + " ".join(sys.argv[1:]),
        "machine": {
            "cpus": os.cpu_count(),
            "python": platform.python_version(),
            "platform": platform.platform(),
        },
        "date": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        **figures,
    }
    path = RESULTS / f"{name}.json"
    atomic_write_text(path, json.dumps(record, indent=2) + "\n")
    for key, value in figures.items():
        print(f"{key}: {value}")
    print(f"written: {path}")
    return path
