"""A stopped command (Ctrl-C, ``kill PID``, a scheduler's stop) ends as one line and an exit
code, after the ``finally`` blocks on the way out have closed its worker processes."""

from __future__ import annotations

import signal
import sys
from collections.abc import Iterator
from contextlib import contextmanager


class Terminated(BaseException):
    """SIGTERM, raised in the main process so that it closes its workers on the way out, as
    it does on Ctrl-C; a BaseException, so no ``except Exception`` holds it."""


def _terminate(signum: int, frame) -> None:
    raise Terminated(signum)


@contextmanager
def stops_cleanly(how_to_go_on: str) -> Iterator[None]:
    """Turn SIGTERM into :class:`Terminated`; on it or Ctrl-C print ``stopped by NAME:
    how_to_go_on`` to stderr and exit 143 or 130, with no traceback."""
    signal.signal(signal.SIGTERM, _terminate)
    try:
        yield
    except (KeyboardInterrupt, Terminated) as exc:
        name, code = ("SIGTERM", 128 + signal.SIGTERM) if isinstance(exc, Terminated) else ("Ctrl-C", 130)
        print(f"stopped by {name}: {how_to_go_on}", file=sys.stderr)
        sys.exit(code)
