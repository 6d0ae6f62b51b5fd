"""The classical two-port tests of bilateral control, beside complementary stability.

Seed 000, §2.1: coupled stability of a bilateral manipulator is commonly checked with
Llewellyn's absolute-stability criterion (stable with *every* passive operator and environment)
and with passivity of the two-port (Raisbeck), and its transparency with the Z-width of Colgate
and Brown (eqs. 2.19–2.21); the seed argues that these are too conservative for force
amplification and uses complementary stability instead (eq. 2.11). This module computes the
three tests per frequency, vectorized over a batch of two-ports like the margin, so that the
argument can be checked in numbers.

Conventions (docs/twoport.md): the two-port is the mobility Y of eq. 2.3, [V_o; V_e] =
Y [F_o; −F_e], so that F_o V_o and (−F_e) V_e are the powers flowing into the robot: Y is an
immittance matrix in the standard sense (flows = Y · efforts), and the operator and an
environment Z_e = m s + c + k/s with m, c, k ≥ 0 are passive terminations.

- **Llewellyn** (absolute stability, for an immittance matrix p): Re p₁₁ ≥ 0, Re p₂₂ ≥ 0 and
  η = (2 Re p₁₁ Re p₂₂ − Re(p₁₂ p₂₁)) / |p₁₂ p₂₁| ≥ 1 at every frequency, together with a
  two-port that is itself stable with both ports free (no pole of Y in the closed right
  half-plane). η is the same for the z, y, h and g forms of one two-port.
- **Passivity** (Raisbeck): Y(jω) + Y(jω)ᴴ ⪰ 0 at every frequency, with the same stability:
  Re p₁₁ ≥ 0, Re p₂₂ ≥ 0, 4 Re p₁₁ Re p₂₂ ≥ |p₁₂ + p̄₂₁|².
- **Z-width against the environment box**: the admittance the operator feels,
  Y_t(Z_e) = 1/Z_t = (Y_oo + det(Y) Z_e)/(1 + Y_ee Z_e) (eq. 2.14), over the box's value set
  {Z_e(jω)}, a rectangle. The operator feels a passive impedance for every environment of the
  box when min Re Y_t ≥ 0 over the rectangle at every frequency and 1 + Y_ee Z_e has no zero
  on it (the environment-terminated robot does not lose stability inside the box); then any
  passive operator is stable with any environment of the box (bounded-impedance absolute
  stability, Hashtrudi-Zaad and Salcudean 2001). The range of |Z_t| over the box is reported
  as the rendered impedance range, between the free (2.19) and clamped (2.20) limits.

Each test is decided on the frequencies given, so its verdict is grid-limited (a dip between
grid points can be missed); the margin's certified search has no such limit.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from compliant._frequency import det2
from compliant._validation import freeze_arrays
from compliant.errors import ParameterError
from compliant.robust.problem import (
    analysis_grid,
    extended_grid,
    frequency_response_of,
    problem_of,
)
from compliant.twoport.model import AxisTwoPort
from compliant.uncertainty import UncertainImpedance, require_uncertain_impedance

if TYPE_CHECKING:
    import control

__all__ = [
    "ClassicalTests",
    "classical_tests",
    "llewellyn_eta",
    "passivity_eigenvalue",
    "transmitted_admittance_range",
]

#: Points per side of the environment rectangle where Re Y_t is evaluated besides its exact
#: minimum along each side (used for the |Z_t| range only).
_SIDE_POINTS = 9


def llewellyn_eta(P: ArrayLike) -> tuple[NDArray, NDArray, NDArray]:
    """Llewellyn's conditions per frequency for an immittance matrix (z, y, h or g form).

    Parameters
    ----------
    P : array_like, shape (..., 2, 2), complex
        The two-port's immittance matrix at each frequency.

    Returns
    -------
    re_11, re_22 : ndarray, shape (...)
        Re p₁₁ and Re p₂₂ (conditions 1 and 2: ≥ 0).
    eta : ndarray, shape (...)
        η = (2 Re p₁₁ Re p₂₂ − Re(p₁₂ p₂₁)) / |p₁₂ p₂₁| (condition 3: ≥ 1); +∞ for a
        unilateral two-port (p₁₂ p₂₁ = 0) with Re p₁₁, Re p₂₂ ≥ 0, −∞ for one with a
        negative real part.
    """
    P = np.asarray(P, dtype=complex)
    r11, r22 = P[..., 0, 0].real, P[..., 1, 1].real
    loop = P[..., 0, 1] * P[..., 1, 0]
    num = 2.0 * r11 * r22 - loop.real
    den = np.abs(loop)
    with np.errstate(divide="ignore", invalid="ignore"):
        eta = np.where(den > 0, num / np.where(den > 0, den, 1.0), np.inf)
    eta = np.where((den == 0) & ((r11 < 0) | (r22 < 0)), -np.inf, eta)
    return r11, r22, eta


def passivity_eigenvalue(P: ArrayLike) -> NDArray:
    """Smallest eigenvalue of the Hermitian part (P + Pᴴ)/2 per frequency (≥ 0: passive).

    Parameters
    ----------
    P : array_like, shape (..., 2, 2), complex
        Immittance matrix at each frequency.

    Returns
    -------
    ndarray, shape (...)
        In the immittance's unit (m/(N·s) for the mobility Y).
    """
    P = np.asarray(P, dtype=complex)
    a, d = P[..., 0, 0].real, P[..., 1, 1].real
    off = 0.5 * (P[..., 0, 1] + np.conj(P[..., 1, 0]))
    return 0.5 * (a + d) - np.sqrt(0.25 * (a - d) ** 2 + np.abs(off) ** 2)


def _min_real_on_segment(
    alpha: NDArray, beta: NDArray, gamma: NDArray, delta: NDArray
) -> tuple[NDArray, NDArray]:
    """Min over t ∈ [0, 1] of Re((α + β t)/(γ + δ t)), and whether γ + δ t vanishes there.

    Re(...) = N(t)/D(t) with N = Re((α + βt)(γ̄ + δ̄t)), D = |γ + δt|², both quadratic in t;
    the extrema inside (0, 1) are the roots of N′D − N D′, a quadratic (its cubic terms cancel).
    """
    n0 = (alpha * np.conj(gamma)).real
    n1 = (alpha * np.conj(delta) + beta * np.conj(gamma)).real
    n2 = (beta * np.conj(delta)).real
    d0 = np.abs(gamma) ** 2
    d1 = 2.0 * (gamma * np.conj(delta)).real
    d2 = np.abs(delta) ** 2
    # Zero of γ + δ t on [0, 1]: D(t) = 0 at its minimum t* = −d1/(2 d2).
    with np.errstate(divide="ignore", invalid="ignore"):
        t_star = np.clip(np.where(d2 > 0, -d1 / (2.0 * d2), 0.0), 0.0, 1.0)
    d_min = d0 + d1 * t_star + d2 * t_star**2
    pole = d_min <= 1e-24 * np.maximum(d0, d2)
    a = n2 * d1 - n1 * d2
    b = 2.0 * (n2 * d0 - n0 * d2)
    c = n1 * d0 - n0 * d1
    candidates = [np.zeros_like(n0), np.ones_like(n0)]
    with np.errstate(divide="ignore", invalid="ignore"):
        disc = np.sqrt(np.maximum(b * b - 4.0 * a * c, 0.0))
        for sign in (-1.0, 1.0):
            root = np.where(a != 0, (-b + sign * disc) / (2.0 * a), np.where(b != 0, -c / b, 0.0))
            candidates.append(np.clip(np.nan_to_num(root, nan=0.0), 0.0, 1.0))
    values = []
    for t in candidates:
        with np.errstate(divide="ignore", invalid="ignore"):
            values.append((n0 + n1 * t + n2 * t * t) / (d0 + d1 * t + d2 * t * t))
    return np.min(values, axis=0), pole


def transmitted_admittance_range(
    Y: ArrayLike, environment: UncertainImpedance, omega: ArrayLike
) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """The operator's admittance Y_t = 1/Z_t over the environment box, per frequency.

    Y_t(Z_e) = (Y_oo + det(Y) Z_e)/(1 + Y_ee Z_e) (eq. 2.14) is a Möbius map of Z_e; the box's
    value set at jω is a rectangle (:meth:`UncertainImpedance.rectangle`), on whose boundary
    Re Y_t takes its minimum (it is harmonic where 1 + Y_ee Z_e ≠ 0). The minimum along each
    side is exact (:func:`_min_real_on_segment`).

    Parameters
    ----------
    Y : array_like, shape (..., n_omega, 2, 2)
        The mobility two-port (m/(N·s)).
    environment : UncertainImpedance
        The environment box (translational: N·s/m).
    omega : array_like, shape (n_omega,)
        Frequencies (rad/s).

    Returns
    -------
    min_real : ndarray, shape (..., n_omega)
        min Re Y_t over the rectangle (m/(N·s)); −∞ where the environment-terminated robot has
        a pole on jω inside the box.
    pole : ndarray of bool, shape (..., n_omega)
        1 + Y_ee Z_e vanishes on the rectangle's boundary or inside it.
    z_min, z_max : ndarray, shape (..., n_omega)
        Least and largest |Z_t| (N·s/m) on the rectangle's boundary (sampled at
        :data:`_SIDE_POINTS` points per side and the corners).
    """
    environment = require_uncertain_impedance("environment", environment)
    Y = np.asarray(Y, dtype=complex)
    w = np.asarray(omega, dtype=float)
    centre, a, b = environment.rectangle(w)
    corners = np.stack(
        [centre - a - 1j * b, centre + a - 1j * b, centre + a + 1j * b, centre - a + 1j * b]
    )  # (4, n_omega), counter-clockwise
    y11, y22, dY = Y[..., 0, 0], Y[..., 1, 1], det2(Y)
    lowest = np.full(y11.shape, np.inf)
    pole = np.zeros(y11.shape, dtype=bool)
    for i in range(4):
        z0, z1 = corners[i], corners[(i + 1) % 4]
        m, p = _min_real_on_segment(y11 + dY * z0, dY * (z1 - z0), 1.0 + y22 * z0, y22 * (z1 - z0))
        lowest = np.minimum(lowest, m)
        pole |= p
    # A zero of 1 + Y_ee Z_e strictly inside the rectangle: −1/Y_ee lies in it.
    with np.errstate(divide="ignore", invalid="ignore"):
        z_pole = np.where(y22 != 0, -1.0 / y22, np.inf)
    inside = (np.abs(z_pole.real - centre.real) <= a) & (np.abs(z_pole.imag - centre.imag) <= b)
    pole |= inside
    lowest = np.where(pole, -np.inf, lowest)
    t = np.linspace(0.0, 1.0, _SIDE_POINTS)
    edge = np.concatenate(
        [corners[i] + t[:, None] * (corners[(i + 1) % 4] - corners[i]) for i in range(4)]
    )  # (4 · points, n_omega)
    with np.errstate(divide="ignore", invalid="ignore"):
        Zt = np.abs(
            (1.0 + y22[..., None, :] * edge) / (y11[..., None, :] + dY[..., None, :] * edge)
        )
    return lowest, pole, Zt.min(axis=-2), Zt.max(axis=-2)


@dataclass(frozen=True, kw_only=True)
class ClassicalTests:
    """The classical two-port tests of :func:`classical_tests`; arrays have the batch shape
    (…) or (…, n_omega).

    Attributes
    ----------
    omega : ndarray, shape (n_omega,)
        Frequencies tested (rad/s).
    re_oo, re_ee : ndarray, shape (..., n_omega)
        Re Y_oo, Re Y_ee (m/(N·s)): Llewellyn's conditions 1 and 2.
    eta : ndarray, shape (..., n_omega)
        Llewellyn's η (condition 3: ≥ 1).
    passivity : ndarray, shape (..., n_omega)
        Smallest eigenvalue of (Y + Yᴴ)/2 (m/(N·s)); ≥ 0 where passive.
    transmitted_min_real : ndarray, shape (..., n_omega)
        min Re Y_t over the environment box (m/(N·s)); ≥ 0 where the operator feels a passive
        impedance for every environment of the box.
    environment_pole : ndarray of bool, shape (..., n_omega)
        1 + Y_ee Z_e vanishes inside the box at that frequency.
    z_width : ndarray, shape (..., n_omega, 2)
        Least and largest |Z_t| (N·s/m) over the environment box: the impedances rendered.
    twoport_stable : bool or ndarray
        The two-port with both ports free has no pole in the closed right half-plane (from its
        realization, or as stated for a frequency response).
    absolutely_stable : bool or ndarray
        Llewellyn: the three conditions at every frequency and ``twoport_stable``.
    passive : bool or ndarray
        ``passivity`` ≥ 0 at every frequency and ``twoport_stable``.
    box_passive : bool or ndarray
        The Z-width test: ``transmitted_min_real`` ≥ 0 and no ``environment_pole`` at every
        frequency, with ``twoport_stable``: stable with any passive operator for every
        environment of the box.
    grid_limited : bool
        Always True: each test is decided on ``omega`` only.
    """

    omega: NDArray
    re_oo: NDArray
    re_ee: NDArray
    eta: NDArray
    passivity: NDArray
    transmitted_min_real: NDArray
    environment_pole: NDArray
    z_width: NDArray
    twoport_stable: bool | NDArray
    absolutely_stable: bool | NDArray
    passive: bool | NDArray
    box_passive: bool | NDArray
    grid_limited: bool = True

    def __post_init__(self) -> None:
        freeze_arrays(self)


def _scalar(x: NDArray) -> bool | NDArray:
    x = np.asarray(x)
    return bool(x) if x.ndim == 0 else x


def classical_tests(
    twoport: AxisTwoPort | control.LTI | ArrayLike,
    environment: UncertainImpedance,
    omega: ArrayLike | None = None,
    *,
    axis: int | str | None = None,
    extend: bool = True,
    twoport_stable: bool | ArrayLike | None = None,
    rtol: float = 1e-9,
) -> ClassicalTests:
    """Llewellyn's absolute stability, passivity and the Z-width test of a two-port.

    Parameters
    ----------
    twoport : TwoPort (or any AxisTwoPort), python-control 2x2 LTI, FrequencyResponse, or an
        array of shape (..., n_omega, 2, 2) with its ``omega``
        The mobility two-port of eq. 2.3; a TwoPort may hold a regulator grid (a batch).
    environment : UncertainImpedance
        The environment box of the Z-width test (eq. 2.8).
    omega : array_like, optional
        Frequencies (rad/s); the seed's grid by default, extended as the margin's
        (:func:`~compliant.robust.problem.extended_grid`) unless ``extend`` is False.
    axis : int or str
        Cartesian axis of a TwoPort.
    extend : bool
        Extend the grid for a model, as the margin does.
    twoport_stable : bool or array_like, optional
        Required with a frequency response: the caller's statement that the two-port with
        both ports free is stable. Decided from the realization for a model.
    rtol : float
        Relative tolerance of the inequalities, against the size of the terms (rounding of a
        lossless two-port's zero real parts).

    Returns
    -------
    ClassicalTests

    Raises
    ------
    ParameterError
        If a frequency response comes without ``twoport_stable``, or a model with it.
    """
    environment = require_uncertain_impedance("environment", environment)
    fr = frequency_response_of(twoport, omega)
    if fr is not None:
        if twoport_stable is None:
            raise ParameterError(
                "a frequency-response input needs twoport_stable: the classical tests hold "
                "only for a two-port that is stable with its ports free"
            )
        w, Y = fr.omega, fr.data
        stable = np.broadcast_to(np.asarray(twoport_stable, dtype=bool), fr.batch_shape)
    else:
        if twoport_stable is not None:
            raise ParameterError("twoport_stable is decided from the model; do not state it")
        w = analysis_grid(omega)
        w = extended_grid(w) if extend else w
        prob = problem_of(twoport, w, axis)
        Y = prob.Y
        A = prob.realization[0]
        stable = np.max(np.linalg.eigvals(A).real, axis=-1) < 0
        stable = np.broadcast_to(stable, Y.shape[:-3])
    r11, r22, eta = llewellyn_eta(Y)
    scale = np.maximum(np.abs(Y).max(axis=(-2, -1)), np.finfo(float).tiny)
    slack = rtol * scale
    llewellyn = (r11 >= -slack) & (r22 >= -slack) & (eta >= 1.0 - rtol)
    passivity = passivity_eigenvalue(Y)
    lowest, pole, z_lo, z_hi = transmitted_admittance_range(Y, environment, w)
    yt_scale = np.maximum(np.abs(Y[..., 0, 0]), np.finfo(float).tiny)
    box = (lowest >= -rtol * yt_scale) & ~pole
    return ClassicalTests(
        omega=w,
        re_oo=r11,
        re_ee=r22,
        eta=eta,
        passivity=passivity,
        transmitted_min_real=lowest,
        environment_pole=pole,
        z_width=np.stack([z_lo, z_hi], axis=-1),
        twoport_stable=_scalar(stable),
        absolutely_stable=_scalar(stable & np.all(llewellyn, axis=-1)),
        passive=_scalar(stable & np.all(passivity >= -slack, axis=-1)),
        box_passive=_scalar(stable & np.all(box, axis=-1)),
    )
