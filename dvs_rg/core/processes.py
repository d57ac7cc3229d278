"""How dvs-rg starts its worker processes: forked from a server that imported torch once.

A ``spawn``ed worker starts a fresh interpreter and imports torch and torchrl again: about
6 s of CPU per worker here, so a two-worker ParallelEnv took 13 s to start and reset, and
every restart paid it again (``python -m benchmarks.worker_start``). A ``forkserver`` imports
them once, in its server, and forks each worker from it: every ParallelEnv after a process's
first (a restart, a validation pool) starts in about a second. The server is started
(:func:`start_server`) before the process imports torch itself, so that both import at once:
from a process's first line to its first two-worker environment, reset, 8.6 s here against
19.8 s with the server started when the first workers are asked for, and 17.5 s with
``spawn``. Python 3.14 made it the default start method on Linux.

A forked worker inherits the server's environment variables and working folder, not the
parent's at the time the worker starts; :func:`adopt_environment` (called first in every
worker) brings the parent's back, so that a variable set after the server started
(``DVS_RG_READINGS``, ``DVS_RG_CACHE``) or a ``chdir`` reaches the worker as with ``spawn``.

``DVS_RG_START_METHOD=spawn`` goes back to ``spawn`` (where ``forkserver`` is missing, as on
Windows, ``spawn`` is used anyway).
"""

from __future__ import annotations

import multiprocessing
import os
import signal
from collections.abc import Callable
from typing import Any

METHODS = ("forkserver", "spawn")
#: What the server imports before it forks: the script (as ``spawn`` re-imports it, so that
#: its functions unpickle) and the environment, which brings torch, torchrl and tensordict.
PRELOAD = ("__main__", "dvs_rg.envs.merge_env")


def start_method() -> str:
    """``DVS_RG_START_METHOD`` (default ``forkserver``), checked; ``spawn`` where the
    platform has no forkserver."""
    method = os.environ.get("DVS_RG_START_METHOD", "forkserver")
    if method not in METHODS:
        raise ValueError(f"DVS_RG_START_METHOD={method!r}: expected one of {', '.join(METHODS)}")
    if method == "forkserver" and "forkserver" not in multiprocessing.get_all_start_methods():
        return "spawn"
    return method


def worker_context() -> multiprocessing.context.BaseContext:
    """The multiprocessing context of dvs-rg's workers (:func:`start_method`)."""
    method = start_method()
    if method == "forkserver":
        multiprocessing.set_forkserver_preload(list(PRELOAD))  # read when the server starts
    return multiprocessing.get_context(method)


def start_server() -> None:
    """Start the forkserver now, if it is the start method: it imports torch and torchrl
    (:data:`PRELOAD`) while this process imports them for itself, instead of after, when
    the first workers are asked for (``python -m benchmarks.worker_start``: ``forkserver_early``)."""
    if start_method() == "forkserver":
        from multiprocessing import forkserver

        worker_context()
        unset = multiprocessing.get_start_method(allow_none=True) is None
        forkserver.ensure_running()
        if unset:  # CPython's preparation data fixed the global method at ``fork``: a processes
            multiprocessing.set_start_method(None, force=True)  # collector sets its own (collectors.py)


def environment() -> tuple[dict[str, str], str]:
    """This process's environment variables and working folder, for :func:`adopt_environment`."""
    return dict(os.environ), os.getcwd()


def adopt_environment(environ: dict[str, str], cwd: str) -> None:
    """Make this process's environment variables ``environ`` and its working folder ``cwd``
    (the parent's :func:`environment`, taken when the worker was made)."""
    for key in set(os.environ) - set(environ):
        del os.environ[key]
    os.environ.update(environ)
    os.chdir(cwd)


def in_worker(fn: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
    """``fn(*args, **kwargs)`` in a worker, in the environment of the parent that pickled
    this call (``functools.partial(in_worker, ...)`` is made with :func:`worker_call`)."""
    adopt_environment(*kwargs.pop("_environment"))
    return fn(*args, **kwargs)


def worker_call(fn: Callable[..., Any], *args: Any, **kwargs: Any) -> Callable[[], Any]:
    """A picklable call of ``fn`` that first takes on this process's :func:`environment`."""
    from functools import partial

    return partial(in_worker, fn, *args, _environment=environment(), **kwargs)


def pool_initializer(environ: dict[str, str], cwd: str) -> None:
    """A process pool's worker: the parent's environment variables and working folder, and
    Ctrl-C left to the parent (which shuts the pool down)."""
    adopt_environment(environ, cwd)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
