"""Stability-robustness test against unstructured uncertainty (seed 001, §5.4, app. E).

The nominal loop G_p is perturbed multiplicatively at the plant input, G_p' = G_p (I + E)
(eq. 4.23), with σ_max[E(jω)] < e(ω) (eq. 4.24). The perturbed loop stays stable if
σ_min[G_o(jω)] > e(ω) for all ω, G_o = I + [G (jωI − A)⁻¹ B]⁻¹ (eqs. 5.43, E.4). The
test is sufficient, not necessary: a violation does not imply instability.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from compliant._frequency import state_space_response
from compliant._validation import freeze_arrays, frequency_grid, positive_frequencies
from compliant.errors import NonFiniteError, ParameterError, ShapeError

__all__ = [
    "BendingModeBound",
    "RobustnessCheck",
    "check_robustness",
    "return_difference_singular_values",
]


def return_difference_singular_values(
    A: NDArray, B: NDArray, G: NDArray, omega: ArrayLike
) -> NDArray:
    """Singular values of G_o(jω) = I + [G (jωI − A)⁻¹ B]⁻¹ (seed 001, eq. 5.43).

    Parameters
    ----------
    A, B : ndarray
        Open-loop model, shapes (k, k) and (k, m).
    G : ndarray, shape (m, k)
        State-feedback gain.
    omega : array_like, shape (n_omega,)
        Frequencies in rad/s, positive (the loop has poles at s = 0 without gravity).

    Returns
    -------
    ndarray, shape (n_omega, m)
        Singular values, largest first.

    Raises
    ------
    ParameterError
        If ``omega`` has a zero or negative entry.
    """
    w = positive_frequencies(omega, "the loop transfer is singular at s = 0")
    loop = state_space_response(A, B, G, w)
    m = B.shape[1]
    Go = np.eye(m) + np.linalg.inv(loop)
    return np.linalg.svd(Go, compute_uv=False)


@dataclass(frozen=True, kw_only=True)
class BendingModeBound:
    """Uncertainty bound e(ω) from a floor and one unmodelled, lightly damped mode.

    e(ω) = e₀ + |E_v(jω)|, where E_v(s) = ω_v² / (s² + 2ζ ω_v s + ω_v²) − 1 is the
    multiplicative error of neglecting a bending mode at ω_v, and e₀ covers the
    parameter uncertainty at all frequencies (seed 001, §4.2, Fig. 4-2). ζ is set so that
    e(ω_v) = e_peak: at resonance |E_v| = √(1 + 1/(4ζ²)).

    Parameters
    ----------
    e0 : float
        Low-frequency level (dimensionless), 0 < e0 < e_peak − 1.
    omega_v : float
        Frequency of the first unmodelled mode (rad/s).
    e_peak : float
        e(ω_v) (dimensionless), > e0 + 1.

    Raises
    ------
    NonFiniteError
        If a parameter is not finite.
    ParameterError
        If e0 ≤ 0, omega_v ≤ 0 or e_peak − e0 ≤ 1.

    Examples
    --------
    Example 6.1's bound (0.4 at low frequency, 2 at the 35 Hz bending mode):

    >>> e = BendingModeBound(e0=0.4, omega_v=220.0, e_peak=2.0)
    >>> round(float(e(220.0)[0]), 6), round(float(e(0.01)[0]), 3)
    (2.0, 0.4)
    """

    e0: float
    omega_v: float
    e_peak: float

    def __post_init__(self) -> None:
        if not (np.isfinite(self.e0) and np.isfinite(self.omega_v) and np.isfinite(self.e_peak)):
            raise NonFiniteError(
                "e0, omega_v and e_peak must be finite, got "
                f"e0={self.e0!r}, omega_v={self.omega_v!r}, e_peak={self.e_peak!r}"
            )
        if self.e0 <= 0 or self.omega_v <= 0 or self.e_peak - self.e0 <= 1.0:
            raise ParameterError(
                "need e0 > 0, omega_v > 0 (rad/s) and e_peak - e0 > 1 (a resonant mode), got "
                f"e0={self.e0!r}, omega_v={self.omega_v!r}, e_peak={self.e_peak!r}"
            )

    @property
    def zeta(self) -> float:
        """Damping ratio of the unmodelled mode."""
        peak = self.e_peak - self.e0
        return 0.5 / float(np.sqrt(peak**2 - 1.0))

    def __call__(self, omega: ArrayLike) -> NDArray:
        """e(ω) at the frequencies ``omega`` (rad/s), shape (n_omega,)."""
        s = 1j * frequency_grid(omega)
        wv = self.omega_v
        Ev = wv**2 / (s**2 + 2.0 * self.zeta * wv * s + wv**2) - 1.0
        return self.e0 + np.abs(Ev)


@dataclass(frozen=True, kw_only=True)
class RobustnessCheck:
    """Outcome of the test σ_min[G_o(jω)] > e(ω) (eq. 5.43) on a frequency grid.

    Attributes
    ----------
    omega : ndarray, shape (n_omega,)
        Frequencies tested (rad/s).
    sigma_min : ndarray, shape (n_omega,)
        σ_min[G_o(jω)].
    bound : ndarray, shape (n_omega,)
        e(ω).
    satisfied : bool
        Whether the inequality holds at every tested frequency.
    violated_bands : list of (float, float)
        Frequency bands (first and last grid frequency) where it fails.
    ratio : float
        min over ω of σ_min / e; > 1 when satisfied.
    worst_frequency : float
        Frequency of that minimum.
    """

    omega: NDArray
    sigma_min: NDArray
    bound: NDArray
    satisfied: bool
    violated_bands: list[tuple[float, float]]
    ratio: float
    worst_frequency: float

    def __post_init__(self) -> None:
        freeze_arrays(self)


def check_robustness(
    sigma_min: ArrayLike,
    bound: ArrayLike | Callable[[NDArray], ArrayLike],
    omega: ArrayLike,
) -> RobustnessCheck:
    """Compare σ_min[G_o(jω)] with the uncertainty bound e(ω) (eq. 5.43).

    Parameters
    ----------
    sigma_min : array_like, shape (n_omega,)
        σ_min[G_o(jω)] on ``omega``.
    bound : array_like of shape (n_omega,), or callable
        e(ω) on the same grid, or a function of ω returning it.
    omega : array_like, shape (n_omega,)
        Frequencies (rad/s).

    Raises
    ------
    ShapeError
        If the arrays do not match.
    ParameterError
        If e(ω) is not finite and positive.
    """
    w = frequency_grid(omega)
    sig = np.asarray(sigma_min, dtype=float)
    e = np.asarray(bound(w) if callable(bound) else bound, dtype=float)
    if sig.shape != w.shape or e.shape != w.shape:
        raise ShapeError(f"sigma_min {sig.shape} and e(omega) {e.shape} must match omega {w.shape}")
    if not np.all(np.isfinite(e)) or np.any(e <= 0):
        raise ParameterError(
            f"e(omega) must be finite and positive (dimensionless), got minimum {np.min(e)!r}"
        )
    ok = sig > e
    bands: list[tuple[float, float]] = []
    bad = np.flatnonzero(~ok)
    if bad.size:
        splits = np.flatnonzero(np.diff(bad) > 1) + 1
        for run in np.split(bad, splits):
            bands.append((float(w[run[0]]), float(w[run[-1]])))
    r = sig / e
    k = int(np.argmin(r))
    return RobustnessCheck(
        omega=w,
        sigma_min=sig,
        bound=e,
        satisfied=bool(ok.all()),
        violated_bands=bands,
        ratio=float(r[k]),
        worst_frequency=float(w[k]),
    )
