"""Progress of a study run on a terminal: units done of total, rate and time left."""

from __future__ import annotations

import time
from typing import TextIO

__all__ = ["Progress", "format_duration"]


def format_duration(seconds: float) -> str:
    """``3725`` → ``"1h02m05s"``; ``42.3`` → ``"42s"``.

    Parameters
    ----------
    seconds : float
        A duration (s), ≥ 0.
    """
    s = round(seconds)
    h, rest = divmod(s, 3600)
    m, s = divmod(rest, 60)
    if h:
        return f"{h}h{m:02d}m{s:02d}s"
    return f"{m}m{s:02d}s" if m else f"{s}s"


class Progress:
    """Report units done, rate and estimated time left of one stage of a run.

    On a terminal the line is redrawn in place; otherwise a line is written at most every
    ``interval`` seconds and at the end of the stage.

    Parameters
    ----------
    stream : text stream or None
        Where to write (standard error for the command line); None writes nothing.
    interval : float
        Seconds between lines when ``stream`` is not a terminal.
    """

    def __init__(self, stream: TextIO | None, interval: float = 5.0) -> None:
        self.stream = stream
        self.interval = interval
        self.tty = bool(stream is not None and getattr(stream, "isatty", lambda: False)())
        self.label = ""
        self.total = self.done = self.reused = 0
        self.t0 = self.last = 0.0

    def _write(self, text: str, end: str) -> None:
        if self.stream is not None:
            self.stream.write(("\r\x1b[K" if self.tty else "") + text + end)
            self.stream.flush()

    def message(self, text: str) -> None:
        """Write a line of its own.

        Parameters
        ----------
        text : str
            The line.
        """
        self._write(text, "\n")

    def start(self, label: str, total: int, reused: int) -> None:
        """Begin a stage of ``total`` units of which ``reused`` were finished before.

        Parameters
        ----------
        label : str
            Name of the stage.
        total, reused : int
            Units of the stage, and those taken from the store.
        """
        self.label, self.total, self.reused, self.done = label, total, reused, reused
        self.t0 = self.last = time.perf_counter()
        self.message(f"{label}: {total} units, {reused} reused from the store")

    def line(self) -> str:
        """The current status line."""
        elapsed = time.perf_counter() - self.t0
        computed = self.done - self.reused
        rate = computed / elapsed if elapsed > 0 else 0.0
        left = self.total - self.done
        eta = format_duration(left / rate) if rate > 0 else "?"
        return (
            f"{self.label}: {self.done}/{self.total} units, {rate:.2f} units/s, "
            f"elapsed {format_duration(elapsed)}, ETA {eta}"
        )

    def advance(self) -> None:
        """Count one more finished unit."""
        self.done += 1
        now = time.perf_counter()
        if self.tty:
            self._write(self.line(), "")
        elif now - self.last >= self.interval:
            self._write(self.line(), "\n")
            self.last = now

    def finish(self) -> None:
        """End the stage with a final status line (none when every unit was reused)."""
        if self.done > self.reused:
            self._write(self.line(), "\n")
