"""Uncertain port impedances and their LFT (seed 000, §2.4.1, eqs. 2.4–2.10).

An operator or environment is a mass-damper-spring with interval parameters,
m = m_n + m_d δ_m, c = c_n + c_d δ_c, k = k_n + k_d δ_k with |δ| ≤ 1 (eqs. 2.7–2.8).
With the two-port (2.3), which maps forces to velocities, the impedance is force over
velocity, Z(s) = m s + c + k/s (the position form m s² + c s + k of (2.6) does not fit (2.3)).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from compliant._validation import positive_frequencies
from compliant.errors import InputTypeError, ParameterError, ShapeError

__all__ = [
    "MOTIONS",
    "PARAMETER_NAMES",
    "UncertainImpedance",
    "lft_matrix",
    "require_uncertain_impedance",
]

#: Order of the six real perturbations of Δ_x (eq. 2.9).
PARAMETER_NAMES = ("m_o", "c_o", "k_o", "m_e", "c_e", "k_e")

#: The kinds of motion a box describes, with the units of (m, c, k).
MOTIONS = {
    "translational": ("kg", "N·s/m", "N/m"),
    "rotational": ("kg·m²", "N·m·s/rad", "N·m/rad"),
}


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

    A box given by the user is passive: m > 0, c ≥ 0, k ≥ 0 over the whole range (a human
    or an environment dissipates and stores energy, it does not supply it). Boxes from
    :meth:`scaled` with κ > 1 may leave the passive region (the margin's scaled box,
    eq. 2.10); they keep m > 0.

    Parameters
    ----------
    m : tuple of float
        (low, high) mass, low > 0: kg for ``motion="translational"``, kg·m² for
        ``"rotational"``. The mass is the leading coefficient, so the closed loop's degree is
        fixed only while it stays positive.
    c : tuple of float
        (low, high) damping, low ≥ 0: N·s/m (translational) or N·m·s/rad (rotational).
    k : tuple of float
        (low, high) stiffness, low ≥ 0: N/m (translational) or N·m/rad (rotational).
    motion : {"translational", "rotational"}
        Which port axes the box applies to: translational boxes to the axes x, y, z
        (force over velocity), rotational ones to rx, ry, rz (torque over angular velocity).

    Raises
    ------
    ParameterError
        If a range is not a finite (low, high) pair with low ≤ high, the mass is not
        positive, the damping or stiffness is negative, or ``motion`` is not one of the two.

    Examples
    --------
    >>> z = UncertainImpedance.human()
    >>> [round(v, 6) for v in z.nominal], [round(v, 6) for v in z.deviation]
    ([2.1, 20.505, 201.0], [2.0, 20.495, 200.0])
    >>> z.motion
    'translational'
    """

    m: tuple[float, float]
    c: tuple[float, float]
    k: tuple[float, float]
    motion: Literal["translational", "rotational"] = "translational"

    def __post_init__(self) -> None:
        self._validate()
        for name in ("c", "k"):
            lo = getattr(self, name)[0]
            if lo < 0:
                unit = self.units[("m", "c", "k").index(name)]
                raise ParameterError(
                    f"{name} range must be non-negative ({unit}) for a passive impedance, got "
                    f"{getattr(self, name)}"
                )

    def _validate(self) -> None:
        """Checks shared with :meth:`scaled`: well-formed ranges, positive mass, motion."""
        if not isinstance(self.motion, str) or self.motion not in MOTIONS:
            raise ParameterError(f"motion must be one of {tuple(MOTIONS)}, got {self.motion!r}")
        for name in ("m", "c", "k"):
            object.__setattr__(self, name, _interval(name, getattr(self, name)))
        if self.m[0] <= 0:
            raise ParameterError(f"mass range must be positive ({self.units[0]}), got {self.m}")

    @classmethod
    def human(cls) -> UncertainImpedance:
        """The human operator of §2.5.2 (Buerger and Hogan 2007), translational.

        m ∈ [0.1, 4.1] kg, c ∈ [0.01, 41] N·s/m, k ∈ [1, 401] N/m.
        """
        return cls(m=(0.1, 4.1), c=(0.01, 41.0), k=(1.0, 401.0), motion="translational")

    @classmethod
    def stiff_environment(cls) -> UncertainImpedance:
        """The stiff environment of §2.5.2, translational.

        m ∈ [0.1, 1] kg, c ∈ [50, 300] N·s/m, k ∈ [4e4, 2.6e5] N/m.
        """
        return cls(m=(0.1, 1.0), c=(50.0, 300.0), k=(4e4, 2.6e5), motion="translational")

    @property
    def units(self) -> tuple[str, str, str]:
        """Units of (m, c, k) for :attr:`motion`."""
        return MOTIONS[self.motion]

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

    @property
    def passivity_limit(self) -> float:
        """Largest κ for which the scaled box keeps c ≥ 0 and k ≥ 0, min(c_n/c_d, k_n/k_d)."""
        (_, cn, kn), (_, cd, kd) = self.nominal, self.deviation
        return min(np.inf if cd == 0 else cn / cd, np.inf if kd == 0 else kn / kd)

    def scaled(self, kappa: float) -> UncertainImpedance:
        """The box scaled by ``kappa`` about its nominal values (eq. 2.10), same motion.

        For κ above :attr:`passivity_limit` the damping or stiffness range reaches below 0:
        such a box is the margin's scaled box, not a physical impedance, and is returned
        without the passivity check.

        Parameters
        ----------
        kappa : float
            Non-negative scale (dimensionless); below :attr:`mass_limit`.

        Raises
        ------
        ParameterError
            If ``kappa`` is not in [0, :attr:`mass_limit`).
        """
        if not (np.isfinite(kappa) and 0 <= kappa < self.mass_limit):
            raise ParameterError(f"kappa must lie in [0, {self.mass_limit:g}), got {kappa}")
        (mn, cn, kn), (md, cd, kd) = self.nominal, self.deviation
        box = object.__new__(UncertainImpedance)
        for name, value in (
            ("m", (mn - kappa * md, mn + kappa * md)),
            ("c", (cn - kappa * cd, cn + kappa * cd)),
            ("k", (kn - kappa * kd, kn + kappa * kd)),
            ("motion", self.motion),
        ):
            object.__setattr__(box, name, value)
        box._validate()
        return box

    def response(self, omega: ArrayLike, m: ArrayLike, c: ArrayLike, k: ArrayLike) -> NDArray:
        """Z(jω) = m jω + c + k/(jω) for given parameter values (broadcast with ω last).

        Parameters
        ----------
        omega : array_like, shape (n_omega,)
            Positive frequencies (rad/s).
        m, c, k : array_like
            Mass, damping and stiffness in the units of :attr:`motion`.

        Raises
        ------
        ParameterError
            If ``omega`` has a zero or negative entry (Z has a pole at s = 0).
        """
        w = positive_frequencies(omega, "Z has a pole at s = 0")
        s = 1j * w
        return (
            np.asarray(m)[..., None] * s + np.asarray(c)[..., None] + np.asarray(k)[..., None] / s
        )

    def nominal_response(self, omega: ArrayLike) -> NDArray:
        """Z_n(jω) of the nominal parameters, shape (n_omega,); ω > 0 (rad/s)."""
        return self.response(omega, *self.nominal)

    def rectangle(self, omega: ArrayLike) -> tuple[NDArray, NDArray, NDArray]:
        """The value set {Z(jω)} over the box: a rectangle in ℂ (seed 000, app. 2.9.2).

        Re Z = c and Im Z = m ω − k/ω vary independently, so the set is
        Z_n(jω) + [−a, a] + j[−b, b] with a = c_d, b = m_d ω + k_d/ω.

        Parameters
        ----------
        omega : array_like, shape (n_omega,)
            Positive frequencies (rad/s).

        Returns
        -------
        center : ndarray, shape (n_omega,), complex
        a, b : ndarray, shape (n_omega,)
            Half-widths of the real and imaginary sides.
        """
        w = positive_frequencies(omega, "Z has a pole at s = 0")
        md, cd, kd = self.deviation
        return self.nominal_response(w), np.full(w.shape, cd), md * w + kd / w


def require_uncertain_impedance(name: str, value: object) -> UncertainImpedance:
    """Return ``value`` if it is an :class:`UncertainImpedance`, else raise a typed error.

    Parameters
    ----------
    name : str
        Name of the argument (e.g. ``"operator"``), used in the message.
    value : object
        The argument.

    Raises
    ------
    InputTypeError
        If ``value`` is not an :class:`UncertainImpedance` (e.g. a tuple of ranges).
    """
    if isinstance(value, UncertainImpedance):
        return value
    raise InputTypeError(
        f"{name} must be an UncertainImpedance, got {type(value).__name__} {value!r}; build "
        "one with UncertainImpedance(m=(lo, hi), c=(lo, hi), k=(lo, hi)) or use "
        "UncertainImpedance.human() / UncertainImpedance.stiff_environment()"
    )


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

    Raises
    ------
    InputTypeError
        If ``operator`` or ``environment`` is not an :class:`UncertainImpedance`.
    ShapeError
        If ``Y`` does not have shape (..., n_omega, 2, 2).
    ParameterError
        If ``omega`` has a zero or negative entry.
    """
    operator = require_uncertain_impedance("operator", operator)
    environment = require_uncertain_impedance("environment", environment)
    w = positive_frequencies(omega, "Z has a pole at s = 0")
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
