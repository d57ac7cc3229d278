"""Log lines that stay plain in files: torchrl colours its log lines with ANSI codes
whatever its stream is; here they keep the colours on a terminal only."""

from __future__ import annotations

import logging

PLAIN = "%(asctime)s [%(name)s][%(levelname)s] %(message)s"


class PlainUnlessTerminal(logging.Formatter):
    """``coloured``'s line on a terminal, the plain one where ``handler``'s stream is a file
    or a pipe (asked at each line: a stream may be swapped)."""

    def __init__(self, coloured: logging.Formatter | None, handler: logging.StreamHandler) -> None:
        super().__init__(PLAIN)
        self.coloured = coloured
        self.handler = handler

    def format(self, record: logging.LogRecord) -> str:
        isatty = getattr(self.handler.stream, "isatty", None)
        if self.coloured is not None and isatty is not None and isatty():
            return self.coloured.format(record)
        return super().format(record)


def plain_torchrl_logs() -> None:
    """Give torchrl's console handlers :class:`PlainUnlessTerminal` (idempotent)."""
    for handler in logging.getLogger("torchrl").handlers:
        if isinstance(handler, logging.StreamHandler) and not isinstance(handler.formatter, PlainUnlessTerminal):
            handler.setFormatter(PlainUnlessTerminal(handler.formatter, handler))
