"""Fault drills for the tests, kept out of the package: a Hydra callback that kills a
training job right after its first checkpoint, once, as a run on a lost node dies
(``tests/test_ray.py``: the Ray launcher's retry must resume it).

``+hydra.callbacks.crash_once._target_=tests.drills.CrashOnce
+hydra.callbacks.crash_once.marker=FILE``: the first job of the command that writes a
``checkpoint.pt`` while FILE is absent creates FILE and exits with status 75.
"""

from __future__ import annotations

import contextlib
import logging
import os
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback


class CrashOnce(Callback):
    def __init__(self, marker: str) -> None:
        self.marker = Path(marker)

    def on_job_start(self, config: Any, **kwargs: Any) -> None:
        import dvs_rg.checkpoint as checkpoint  # its save_checkpoint looks atomic_path up per call

        written, marker = checkpoint.atomic_path, self.marker

        @contextlib.contextmanager
        def atomic_path_then_crash(path: Path):
            with written(path) as tmp:
                yield tmp
            if path.name != "checkpoint.pt":
                return
            try:
                marker.open("x").close()  # exclusive: one job of a sweep crashes, once
            except FileExistsError:
                return
            logging.getLogger("dvs_rg").info("CrashOnce: exiting after the first checkpoint (a fault drill)")
            os._exit(75)

        checkpoint.atomic_path = atomic_path_then_crash
