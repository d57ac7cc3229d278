"""Fault drills for the tests, kept out of the package: a Hydra callback that kills a
training job right after its first checkpoint, once, as a run on a lost node dies
(``tests/test_ray.py``: the Ray launcher's retry must resume it), and a command stopped
after its first checkpoint as a user or a scheduler stops it (:func:`stop_after_checkpoint`).

``+hydra.callbacks.crash_once._target_=tests.drills.CrashOnce
+hydra.callbacks.crash_once.marker=FILE``: the first job of the command that writes a
``checkpoint.pt`` while FILE is absent creates FILE and exits with status 75.
"""

from __future__ import annotations

import contextlib
import logging
import os
import signal
import subprocess
import time
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback


class CrashOnce(Callback):
    def __init__(self, marker: str) -> None:
        self.marker = Path(marker)

    def on_job_start(self, config: Any, **kwargs: Any) -> None:
        import dvs_rg.training.checkpoint as checkpoint  # its save_checkpoint looks atomic_path up per call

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


def stop_after_checkpoint(cmd: list[str], cwd: Path, folder: Path, how: str) -> tuple[int, str]:
    """Run ``cmd``; once a ``checkpoint.pt`` exists under ``folder``, stop it ``how``
    (``sigterm``: the main process alone, as ``kill PID`` does; ``ctrl-c``: SIGINT to the
    whole process group, as a terminal does); ``(exit code, stderr)`` once no process of its
    group is left (its workers included)."""
    # SIGINT as a terminal leaves it: a shell's background job (nohup make test &) ignores
    # SIGINT, its children inherit that, and Python then installs no KeyboardInterrupt
    proc = subprocess.Popen(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))  # fmt: skip
    deadline = time.time() + 240
    while time.time() < deadline and not any(folder.rglob("checkpoint.pt")):
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.5)
    assert any(folder.rglob("checkpoint.pt")), "no checkpoint within the time allowed"
    if how == "sigterm":
        proc.send_signal(signal.SIGTERM)
    else:
        os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    deadline = time.time() + 30
    while time.time() < deadline:
        try:
            os.killpg(proc.pid, 0)
        except ProcessLookupError:
            return proc.returncode, err
        time.sleep(0.5)
    raise AssertionError(f"the worker processes of {cmd[:3]} outlived it")
