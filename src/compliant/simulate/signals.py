"""Time profiles of exogenous inputs: operator forces, position commands, stiffness schedules.

A :class:`Profile` passes through breakpoints (t_i, y_i) and holds its end values outside
them. Between breakpoints it is a straight line (``"linear"``: the ramps of Figs. 6-13, 6-14
and 6-16) or a C¹ cosine blend (``"smooth"``: a hand's force rising without a jerk step).
A ``period`` repeats the breakpoints (the periodic ramp of Fig. 6-16).
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from compliant.errors import ParameterError, ShapeError

__all__ = ["Profile"]


@dataclass(frozen=True, kw_only=True)
class Profile:
    """Piecewise profile through breakpoints, optionally periodic.

    Parameters
    ----------
    times : array_like, shape (n,)
        Breakpoint times t_i (s), strictly increasing, n ≥ 1.
    values : array_like, shape (n,) or (n, m)
        Values y_i at the breakpoints (any unit; a vector per breakpoint for m channels).
    shape : {"linear", "smooth"}
        Straight segments, or y_i + (y_{i+1} − y_i)(1 − cos πs)/2 with s the fraction of the
        segment (zero slope at every breakpoint).
    period : float, optional
        Repeat the breakpoints every ``period`` seconds (> t_n − t_1 is not required; the
        profile is evaluated at t_1 + ((t − t_1) mod period)).

    Raises
    ------
    ShapeError
        If ``times`` is not 1-D or ``values`` does not have one row per time.
    ParameterError
        If the times are not strictly increasing and finite, a value is not finite, the
        shape is unknown or the period not positive.

    Examples
    --------
    >>> ramp = Profile(times=[0.0, 1.0], values=[0.0, 2.0])
    >>> [float(v) for v in ramp([-1.0, 0.25, 5.0])]
    [0.0, 0.5, 2.0]
    >>> saw = Profile(times=[0.0, 1.0], values=[0.0, 1.0], period=1.0)
    >>> float(saw(2.5))
    0.5
    """

    times: NDArray
    values: NDArray
    shape: Literal["linear", "smooth"] = "linear"
    period: float | None = None
    _time_list: list[float] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        t = np.asarray(self.times, dtype=float)
        y = np.asarray(self.values, dtype=float)
        if t.ndim != 1 or t.size == 0:
            raise ShapeError(f"times must be a non-empty 1-D array (s), got shape {t.shape}")
        if y.shape[:1] != t.shape or y.ndim > 2:
            raise ShapeError(f"values must have shape ({t.size},) or ({t.size}, m), got {y.shape}")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(y))):
            raise ParameterError("times and values must be finite")
        if np.any(np.diff(t) <= 0):
            raise ParameterError(f"times must be strictly increasing (s), got {t.tolist()}")
        if self.shape not in ("linear", "smooth"):
            raise ParameterError(f"shape must be 'linear' or 'smooth', got {self.shape!r}")
        if self.period is not None and not (np.isfinite(self.period) and self.period > 0):
            raise ParameterError(f"period must be positive (s), got {self.period!r}")
        for name, value in (("times", t), ("values", y)):
            value.setflags(write=False)
            object.__setattr__(self, name, value)
        object.__setattr__(self, "_time_list", t.tolist())

    def __call__(self, t: ArrayLike) -> NDArray:
        """The profile at times ``t`` (s), shape ``t.shape + values.shape[1:]``.

        Parameters
        ----------
        t : array_like
            Times (s).
        """
        if isinstance(t, float | int) and not isinstance(t, bool):
            return self._at(float(t))
        tt = np.asarray(t, dtype=float)
        if self.period is not None:
            tt = self.times[0] + np.mod(tt - self.times[0], self.period)
        if self.times.size == 1:
            return np.broadcast_to(self.values[0], (*tt.shape, *self.values.shape[1:])).copy()
        i = np.clip(np.searchsorted(self.times, tt, side="right") - 1, 0, self.times.size - 2)
        t0, t1 = self.times[i], self.times[i + 1]
        s = np.clip((tt - t0) / (t1 - t0), 0.0, 1.0)
        if self.shape == "smooth":
            s = 0.5 * (1.0 - np.cos(np.pi * s))
        y0, y1 = self.values[i], self.values[i + 1]
        if self.values.ndim == 2:
            s = s[..., None]
        return y0 + (y1 - y0) * s

    def _at(self, t: float) -> NDArray:
        """The profile at one time: the same formula without array dispatch (a hot path)."""
        times = self.times
        if self.period is not None:
            t = times[0] + (t - times[0]) % self.period
        if times.size == 1 or t <= times[0]:
            return self.values[0].copy() if self.values.ndim == 2 else self.values[0]
        if t >= times[-1]:
            return self.values[-1].copy() if self.values.ndim == 2 else self.values[-1]
        i = bisect.bisect_right(self._time_list, t) - 1
        s = (t - times[i]) / (times[i + 1] - times[i])
        if self.shape == "smooth":
            s = 0.5 * (1.0 - math.cos(math.pi * s))
        return self.values[i] + (self.values[i + 1] - self.values[i]) * s
