"""Figures of merit of simulated time series: settling, residual oscillation, growth, cycles.

Each function takes uniformly or non-uniformly sampled (t, y) and a time window, and states
its definition in its docstring; the scenario reports quote these definitions.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from compliant.errors import ParameterError, ShapeError

__all__ = [
    "EnvelopeFit",
    "LimitCycle",
    "envelope_fit",
    "envelope_growth_rate",
    "limit_cycle",
    "residual_amplitude",
    "settling_time",
]


def _series(t: ArrayLike, y: ArrayLike) -> tuple[NDArray, NDArray]:
    tt, yy = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    if tt.ndim != 1 or yy.shape != tt.shape:
        raise ShapeError(f"t and y must be 1-D of the same length, got {tt.shape} and {yy.shape}")
    return tt, yy


def _window(t: NDArray, window: tuple[float, float]) -> NDArray:
    lo, hi = window
    if not lo < hi:
        raise ParameterError(f"window must be (start, end) with start < end (s), got {window}")
    inside = (t >= lo) & (t <= hi)
    if inside.sum() < 3:
        raise ParameterError(f"the window {window} s holds fewer than 3 samples")
    return inside


def settling_time(
    t: ArrayLike, y: ArrayLike, target: float, tolerance: float, start: float = 0.0
) -> float:
    """Time after ``start`` from which |y − target| ≤ tolerance until the end (s).

    Parameters
    ----------
    t, y : array_like, shape (n,)
        Times (s) and values.
    target : float
        Settled value (unit of y).
    tolerance : float
        Band half-width (unit of y), > 0.
    start : float
        Time the response is measured from (s).

    Returns
    -------
    float
        t_s − start, with t_s the first sample after the last one outside the band; NaN if
        the last sample is outside the band (not settled).
    """
    tt, yy = _series(t, y)
    if not tolerance > 0:
        raise ParameterError(f"tolerance must be positive, got {tolerance!r}")
    after = tt >= start
    outside = np.flatnonzero(after & (np.abs(yy - target) > tolerance))
    if outside.size == 0:
        return 0.0
    last = outside[-1]
    if last == tt.size - 1:
        return float("nan")
    return float(tt[last + 1] - start)


def residual_amplitude(t: ArrayLike, y: ArrayLike, window: tuple[float, float]) -> float:
    """Half the peak-to-peak excursion of y in ``window`` (unit of y).

    Parameters
    ----------
    t, y : array_like, shape (n,)
        Times (s) and values.
    window : tuple of float
        (start, end) (s).
    """
    tt, yy = _series(t, y)
    w = yy[_window(tt, window)]
    return float(0.5 * (w.max() - w.min()))


def _peaks(y: NDArray) -> NDArray:
    """Indices of the strict local maxima of y (plateaus count once, at their start)."""
    d = np.diff(y)
    rising = np.concatenate([[False], d > 0])
    falling = np.concatenate([d < 0, [False]])
    return np.flatnonzero(rising & falling)


@dataclass(frozen=True, kw_only=True)
class EnvelopeFit:
    """An exponential fitted to the oscillation envelope of a signal.

    Attributes
    ----------
    rate : float
        Growth rate σ of log|y − ȳ| at its local maxima (1/s); > 0 grows, < 0 decays; NaN
        with fewer than three peaks.
    r_squared : float
        Coefficient of determination of that least-squares line (1 − SS_res/SS_tot of the
        log-peaks; 1 for peaks on the line, near 0 when they scatter about it); NaN with
        fewer than three peaks.
    peaks : int
        Number of envelope peaks fitted.
    """

    rate: float
    r_squared: float
    peaks: int


def envelope_fit(t: ArrayLike, y: ArrayLike, window: tuple[float, float]) -> EnvelopeFit:
    """Exponential fit of the oscillation envelope of y in ``window``, with its quality.

    The local maxima of |y − ȳ| (ȳ the window mean) are fitted by least squares with
    log|y − ȳ| = log a + σ t; the fit quality is the R² of that line. A σ means exponential
    growth (or decay) only when R² is high: the peaks of a saturated or beating oscillation
    scatter about any line.

    Parameters
    ----------
    t, y : array_like, shape (n,)
        Times (s) and values.
    window : tuple of float
        (start, end) (s).

    Returns
    -------
    EnvelopeFit
    """
    tt, yy = _series(t, y)
    inside = _window(tt, window)
    tw, dev = tt[inside], np.abs(yy[inside] - yy[inside].mean())
    peaks = _peaks(dev)
    peaks = peaks[dev[peaks] > 0]
    if peaks.size < 3:
        return EnvelopeFit(rate=float("nan"), r_squared=float("nan"), peaks=int(peaks.size))
    x, logs = tw[peaks], np.log(dev[peaks])
    slope, intercept = np.polyfit(x, logs, 1)
    residual = float(np.sum((logs - (slope * x + intercept)) ** 2))
    total = float(np.sum((logs - logs.mean()) ** 2))
    r_squared = 1.0 - residual / total if total > 0 else 1.0
    return EnvelopeFit(rate=float(slope), r_squared=float(r_squared), peaks=int(peaks.size))


def envelope_growth_rate(t: ArrayLike, y: ArrayLike, window: tuple[float, float]) -> float:
    """Exponential growth rate σ of the oscillation envelope of y in ``window`` (1/s).

    The rate of :func:`envelope_fit` (without its fit quality).

    Parameters
    ----------
    t, y : array_like, shape (n,)
        Times (s) and values.
    window : tuple of float
        (start, end) (s).

    Returns
    -------
    float
        σ (1/s); NaN with fewer than three envelope peaks or a zero envelope.
    """
    return envelope_fit(t, y, window).rate


@dataclass(frozen=True, kw_only=True)
class LimitCycle:
    """A periodic oscillation measured on a window.

    Attributes
    ----------
    amplitude : float
        Half the mean peak-to-trough excursion of the cycles (unit of y).
    period : float
        Mean time between successive upward crossings of the window mean (s).
    period_spread : float
        Standard deviation of those intervals (s); small for a true limit cycle.
    cycles : int
        Number of complete cycles in the window.
    mean : float
        Mean of y in the window (unit of y).
    """

    amplitude: float
    period: float
    period_spread: float
    cycles: int
    mean: float


def limit_cycle(t: ArrayLike, y: ArrayLike, window: tuple[float, float]) -> LimitCycle:
    """Amplitude and period of the oscillation of y in ``window``.

    Parameters
    ----------
    t, y : array_like, shape (n,)
        Times (s) and values.
    window : tuple of float
        (start, end) (s); it should hold several cycles.

    Returns
    -------
    LimitCycle
        With NaN amplitude and period when fewer than two upward crossings occur.
    """
    tt, yy = _series(t, y)
    inside = _window(tt, window)
    tw, yw = tt[inside], yy[inside]
    mean = float(yw.mean())
    s = yw - mean
    up = np.flatnonzero((s[:-1] < 0) & (s[1:] >= 0))
    if up.size < 2:
        return LimitCycle(
            amplitude=float("nan"),
            period=float("nan"),
            period_spread=float("nan"),
            cycles=0,
            mean=mean,
        )
    crossing = tw[up] - s[up] * (tw[up + 1] - tw[up]) / (s[up + 1] - s[up])
    intervals = np.diff(crossing)
    excursions = [
        0.5 * (yw[a : b + 1].max() - yw[a : b + 1].min()) for a, b in itertools.pairwise(up)
    ]
    return LimitCycle(
        amplitude=float(np.mean(excursions)),
        period=float(intervals.mean()),
        period_spread=float(intervals.std()),
        cycles=int(intervals.size),
        mean=mean,
    )
