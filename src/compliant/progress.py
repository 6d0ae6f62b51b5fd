"""Progress of a long job in stages, written as it goes (the command line's standard error)."""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import TextIO

__all__ = ["Stages"]


class Stages:
    """Announces the stages of a job of known length and how long each took.

    Parameters
    ----------
    name : str
        The job (printed in front of every line).
    total : int
        Number of stages.
    stream : text stream, optional
        Where the lines go; nothing is written without one.
    """

    def __init__(self, name: str, total: int, stream: TextIO | None = None) -> None:
        self.name, self.total, self.stream, self.done = name, total, stream, 0
        self.start = time.perf_counter()

    @contextmanager
    def stage(self, label: str) -> Iterator[None]:
        """Run one stage: print ``name: k/total label…`` and, when it ends, its duration."""
        self.done += 1
        t0 = time.perf_counter()
        self._write(f"{self.name}: {self.done}/{self.total} {label}…")
        yield
        now = time.perf_counter()
        self._write(
            f"{self.name}: {self.done}/{self.total} {label} done in {now - t0:.1f} s "
            f"(elapsed {now - self.start:.1f} s)"
        )

    def _write(self, line: str) -> None:
        if self.stream is not None:
            print(line, file=self.stream, flush=True)
