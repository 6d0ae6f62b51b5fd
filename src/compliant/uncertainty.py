"""Uncertain port impedances and their LFT (seed 000, §2.4.1, eqs. 2.4–2.10).

An operator or environment is a mass-damper-spring with interval parameters,
m = m_n + m_d δ_m, c = c_n + c_d δ_c, k = k_n + k_d δ_k with |δ| ≤ 1 (eqs. 2.7–2.8).
With the two-port (2.3), which maps forces to velocities, the impedance is force over
velocity, Z(s) = m s + c + k/s (ERRATA seed 000 item 1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from compliant._validation import frequency_grid
from compliant.errors import ParameterError, ShapeError

__all__ = ["PARAMETER_NAMES", "UncertainImpedance", "lft_matrix"]

#: Order of the six real perturbations of Δ_x (eq. 2.9).
PARAMETER_NAMES = ("m_o", "c_o", "k_o", "m_e", "c_e", "k_e")


def _interval(name: str, value: tuple[float, float]) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a (low, high) pair, got {value!r}") from None
    if not (np.isfinite(lo) and np.isfinite(hi)):
        raise ParameterError(f"{name} range must be finite, got ({lo}, {hi})")
    if lo > hi:
        raise ParameterError(f"{name} range has low > high: ({lo}, {hi})")
    return lo, hi


@dataclass(frozen=True, kw_only=True)
class UncertainImpedance:
    """Interval mass-damper-spring impedance Z(s) = m s + c + k/s (seed 000, eqs. 2.6–2.8).

    Parameters
    ----------
    m : tuple of float
        (low, high) mass (kg), low > 0: the mass is the leading coefficient, so the
        closed loop's degree is fixed only while it stays positive.
    c : tuple of float
        (low, high) damping (N·s/m).
    k : tuple of float
        (low, high) stiffness (N/m).

    Raises
    ------
    ParameterError
        If a range has low > high, is not finite, or the mass is not positive.

    Examples
    --------
    >>> z = UncertainImpedance.human()
    >>> z.nominal, z.deviation
    ((2.1, 20.505, 201.0), (2.0, 20.495, 200.0))
    """

    m: tuple[float, float]
    c: tuple[float, float]
    k: tuple[float, float]

    def __post_init__(self) -> None:
        for name in ("m", "c", "k"):
            object.__setattr__(self, name, _interval(name, getattr(self, name)))
        if self.m[0] <= 0:
            raise ParameterError(f"mass range must be positive, got {self.m}")

    @classmethod
    def human(cls) -> UncertainImpedance:
        """The human operator of §2.5.2 (Buerger and Hogan 2007).

        m ∈ [0.1, 4.1] kg, c ∈ [0.01, 41] N·s/m, k ∈ [1, 401] N/m.
        """
        return cls(m=(0.1, 4.1), c=(0.01, 41.0), k=(1.0, 401.0))

    @classmethod
    def stiff_environment(cls) -> UncertainImpedance:
        """The stiff environment of §2.5.2.

        m ∈ [0.1, 1] kg, c ∈ [50, 300] N·s/m, k ∈ [4e4, 2.6e5] N/m.
        """
        return cls(m=(0.1, 1.0), c=(50.0, 300.0), k=(4e4, 2.6e5))

    @property
    def nominal(self) -> tuple[float, float, float]:
        """(m_n, c_n, k_n), the interval centres (eqs. 2.7–2.8)."""
        return tuple(0.5 * (lo + hi) for lo, hi in (self.m, self.c, self.k))

    @property
    def deviation(self) -> tuple[float, float, float]:
        """(m_d, c_d, k_d), the interval half-widths (eqs. 2.7–2.8)."""
        return tuple(0.5 * (hi - lo) for lo, hi in (self.m, self.c, self.k))

    @property
    def mass_limit(self) -> float:
        """Scale κ of the box at which the mass reaches zero, m_n/m_d (∞ for a fixed mass)."""
        mn, md = self.nominal[0], self.deviation[0]
        return np.inf if md == 0 else mn / md

    def scaled(self, kappa: float) -> UncertainImpedance:
        """The box scaled by ``kappa`` about its nominal values.

        Parameters
        ----------
        kappa : float
            Non-negative scale; below :attr:`mass_limit`.
        """
        if not (np.isfinite(kappa) and 0 <= kappa < self.mass_limit):
            raise ParameterError(f"kappa must lie in [0, {self.mass_limit:g}), got {kappa}")
        (mn, cn, kn), (md, cd, kd) = self.nominal, self.deviation
        return UncertainImpedance(
            m=(mn - kappa * md, mn + kappa * md),
            c=(cn - kappa * cd, cn + kappa * cd),
            k=(kn - kappa * kd, kn + kappa * kd),
        )

    def response(self, omega: ArrayLike, m: ArrayLike, c: ArrayLike, k: ArrayLike) -> NDArray:
        """Z(jω) = m jω + c + k/(jω) for given parameter values (broadcast with ω last)."""
        w = frequency_grid(omega)
        if np.any(w == 0):
            raise ShapeError("omega must be positive (Z has a pole at s = 0)")
        s = 1j * w
        return (
            np.asarray(m)[..., None] * s + np.asarray(c)[..., None] + np.asarray(k)[..., None] / s
        )

    def nominal_response(self, omega: ArrayLike) -> NDArray:
        """Z_n(jω) of the nominal parameters, shape (n_omega,)."""
        return self.response(omega, *self.nominal)

    def rectangle(self, omega: ArrayLike) -> tuple[NDArray, NDArray, NDArray]:
        """The value set {Z(jω)} over the box: a rectangle in ℂ (seed 000, app. 2.9.2).

        Re Z = c and Im Z = m ω − k/ω vary independently, so the set is
        Z_n(jω) + [−a, a] + j[−b, b] with a = c_d, b = m_d ω + k_d/ω.

        Returns
        -------
        center : ndarray, shape (n_omega,), complex
        a, b : ndarray, shape (n_omega,)
            Half-widths of the real and imaginary sides.
        """
        w = frequency_grid(omega)
        md, cd, kd = self.deviation
        return self.nominal_response(w), np.full(w.shape, cd), md * w + kd / w


def lft_matrix(
    Y: ArrayLike,
    operator: UncertainImpedance,
    environment: UncertainImpedance,
    omega: ArrayLike,
) -> NDArray:
    """M_x(jω) of the LFT with Δ_x = diag(δ_mo, δ_co, δ_ko, δ_me, δ_ce, δ_ke) (eqs. 2.9–2.11).

    det(I + Y Z) = det(I + Y Z_n) det(I − Δ_x M_x) with Z = Z_n + E Δ_x W, so the loop is
    robustly stable for ‖Δ_x‖ ≤ 1 iff μ_Γ(M_x) < 1 at every ω (given a stable nominal loop).
    M_x = −W (I + Y Z_n)⁻¹ Y E with W = [[m_d s, c_d, k_d/s, 0, 0, 0], [0, 0, 0, …]]ᵀ and
    E = [[1, 1, 1, 0, 0, 0], [0, 0, 0, 1, 1, 1]].

    Parameters
    ----------
    Y : array_like, shape (..., n_omega, 2, 2)
        Per-axis two-port frequency response (eq. 2.3).
    operator, environment : UncertainImpedance
    omega : array_like, shape (n_omega,)
        Frequencies (rad/s), positive.

    Returns
    -------
    ndarray, shape (..., n_omega, 6, 6), complex
    """
    w = frequency_grid(omega)
    Y = np.asarray(Y, dtype=complex)
    if Y.shape[-2:] != (2, 2) or Y.shape[-3] != w.size:
        raise ShapeError(f"Y must have shape (..., {w.size}, 2, 2), got {Y.shape}")
    s = 1j * w
    Zn = np.zeros((w.size, 2, 2), dtype=complex)
    Zn[:, 0, 0] = operator.nominal_response(w)
    Zn[:, 1, 1] = environment.nominal_response(w)
    loop = np.linalg.solve(np.eye(2) + Y @ Zn, Y)  # (I + Y Z_n)⁻¹ Y
    Wm = np.zeros((w.size, 6, 2), dtype=complex)
    for port, imp in ((0, operator), (1, environment)):
        md, cd, kd = imp.deviation
        Wm[:, 3 * port, port] = md * s
        Wm[:, 3 * port + 1, port] = cd
        Wm[:, 3 * port + 2, port] = kd / s
    E = np.zeros((2, 6))
    E[0, :3] = 1.0
    E[1, 3:] = 1.0
    return -Wm @ loop @ E
