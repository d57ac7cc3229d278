"""torchrl's log lines carry no ANSI colour codes into a file or a pipe (issue 23), and keep
their colours on a terminal."""

from __future__ import annotations

import io
import logging

import dvs_rg.envs.merge_env  # noqa: F401  (loads torchrl, as every run does)


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_torchrl_log_lines_are_plain_in_files_and_coloured_on_a_terminal():
    logger = logging.getLogger("torchrl")
    handlers = [h for h in logger.handlers if isinstance(h, logging.StreamHandler)]
    assert handlers, "torchrl's console handler"
    for stream, coloured in ((io.StringIO(), False), (Terminal(), True)):
        previous = [h.setStream(stream) for h in handlers]
        try:
            logger.warning("a line for the test")
        finally:
            for h, old in zip(handlers, previous, strict=True):
                h.setStream(old)
        text = stream.getvalue()
        assert "a line for the test" in text
        assert ("\x1b[" in text) == coloured, repr(text)
