"""Nominal stability by the argument principle on certified enclosures of f = det(I + Y Z).

Seed 000, eq. 2.11 with the nominal impedances (``docs/robust.md``, "Nominal stability of a
grid"). The closed-loop poles that are not fixed modes are the zeros of f(s) = det(I + Y Z)
(:func:`~compliant.robust.nominal.nominal_stability`), and f's poles are the two-port's and
the impedances' (s = 0, ∞). When every non-zero pole of the two-port lies in the open left
half-plane, the number of zeros of f in the open right half-plane is, by the argument
principle on the imaginary axis indented at s = 0,

    Z = P/2 − Δ/π,    Δ = arg f(j∞) − arg f(j0⁺),

P the order of f's pole at s = 0 (f ~ F₀ s^{−P}, :class:`~compliant.robust.nominal.ZeroEnd`).
Δ is certified, not sampled:

- on (0, ω_L] the real part of s^P f keeps the sign of F₀ (:meth:`ZeroEnd.band` at κ = 0), so
  s^P f stays in one half-plane there;
- on each interval [ω_a, ω_b] of [ω_L, Ω] the interval bounds of the factored modal form
  (:class:`~compliant.robust.certify.FactoredModalForm`, those of the certified margin search)
  and the closed form of Z put f(jω) in a disc that excludes 0 (intervals are bisected until it
  does); such a disc subtends less than π, so consecutive discs, which share f at their common
  end, fix the change of arg between their centres as the principal value of their ratio;
- on [Ω, ∞) the same holds for the tail form s·Y(s), Z(s)/s, whose value at ∞ is f(j∞).

A set whose discs do not all exclude 0 within :data:`MAX_BISECTIONS` (a closed-loop pole on or
within the enclosures' width of the imaginary axis), whose band is empty, whose two-port has a
pole off the open left half-plane other than s = 0 or whose F₀ is within rounding of 0 is left
undecided; :func:`nominal_stable` decides those by the closed-loop eigenvalues. Every decided
set's count Z is the number of closed-loop poles in the open right half-plane, exactly (the
enclosures hold the modal form's checked accuracy and a rounding allowance).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from compliant.robust.certify import FactoredModalForm, tail_rectangle
from compliant.robust.nominal import ZeroEnd, _vector, nominal_loop
from compliant.robust.problem import AnalysisProblem, expansion_of
from compliant.robust.winding_kernel import interval_discs
from compliant.twoport.model import ZeroExpansion
from compliant.uncertainty import UncertainImpedance

__all__ = [
    "KNOTS_PER_DECADE",
    "MAX_BISECTIONS",
    "TAIL_DECADES",
    "Winding",
    "nominal_stable",
    "right_half_plane_zeros",
]

#: Interval ends per decade of [ω_L, Ω] before any bisection (shared by all sets).
KNOTS_PER_DECADE = 4
#: Bisections of an interval whose disc holds 0 before its set is left undecided.
MAX_BISECTIONS = 30
#: Decades above the grid's top tried for the start Ω of the tail [Ω, ∞).
TAIL_DECADES = 3
#: Relative rounding allowance on the terms of f added to every disc's radius.
ROUNDING = 1e-13
#: |F₀| below this fraction of its terms' size is treated as possibly 0 (left undecided).
LEADING_RTOL = 1e-8


@dataclass(frozen=True)
class Winding:
    """The argument principle's count per set (flat batch).

    Attributes
    ----------
    decided : ndarray of bool, shape (P,)
        The count is certified.
    zeros : ndarray of int, shape (P,)
        Zeros of f in the open right half-plane (closed-loop poles there); −1 where undecided.
    intervals : int
        Intervals whose discs were evaluated (all sets, all bisections).
    """

    decided: NDArray
    zeros: NDArray
    intervals: int


def _discs(
    form: FactoredModalForm,
    operator: UncertainImpedance,
    environment: UncertainImpedance,
    lo: NDArray,
    hi: NDArray,
    p: NDArray,
) -> tuple[NDArray, NDArray]:
    """Centre and radius of a disc holding f(jω) for ω ∈ [lo, hi] of two-port p (per row):
    H's terms once per distinct interval, the rest compiled (:func:`interval_discs`)."""
    inverse, (f0, f1, f2, E) = form.shared_terms(lo, hi)
    reg = [
        (form.regulator_poles[j], form.regulator_residues[j], form.regulator_feedthrough[j],
         form.regulator_accuracy[j])
        for j in (0, 1)
    ]  # fmt: skip
    return interval_discs(
        f0, f1, f2, E, float(form.accuracy), float(form.minor_accuracy), inverse, lo, hi, p,
        *(np.ascontiguousarray(x) for x in reg[0]), *(np.ascontiguousarray(x) for x in reg[1]),
        np.array(operator.nominal, dtype=float), np.array(environment.nominal, dtype=float),
        ROUNDING,
    )  # fmt: skip


def _tail(
    form: FactoredModalForm,
    operator: UncertainImpedance,
    environment: UncertainImpedance,
    lo: NDArray,
    p: NDArray,
) -> tuple[NDArray, NDArray, NDArray]:
    """Disc holding f(jω) for ω ∈ [lo, ∞] (centre, radius) and f(j∞), per row."""
    b = form.tail(lo, p)
    zs = []
    for imp in (operator, environment):
        centre, a, c = tail_rectangle(imp, np.zeros(lo.size), lo)
        zs.append((centre, np.hypot(a, c)))
    (zo, rzo), (ze, rze) = zs

    def product(x: tuple[NDArray, NDArray], y: tuple[NDArray, NDArray]) -> tuple[NDArray, ...]:
        return x[0] * y[0], np.abs(x[0]) * y[1] + np.abs(y[0]) * x[1] + x[1] * y[1]

    terms = (
        product((b.centre[:, 0, 0], b.radius[:, 0, 0]), (zo, rzo)),
        product((b.centre[:, 1, 1], b.radius[:, 1, 1]), (ze, rze)),
        product((b.det, b.det_radius), product((zo, rzo), (ze, rze))),
    )
    centre = 1.0 + sum(t[0] for t in terms)
    size = 1.0 + sum(np.abs(t[0]) for t in terms)
    radius = sum(t[1] for t in terms) + ROUNDING * size
    mo, me = operator.nominal[0], environment.nominal[0]
    at_infinity = 1.0 + b.centre[:, 0, 0] * mo + b.centre[:, 1, 1] * me + b.det * mo * me
    return centre, radius, at_infinity


def _poles_left(form: FactoredModalForm) -> NDArray:
    """Every pole of each two-port at s = 0 or in the open left half-plane (shape (P,))."""
    ok = np.full(form.size, bool(np.all(form.poles.real < 0) or form.poles.size == 0))
    for poles in form.regulator_poles:
        if poles.size:
            scale = np.maximum(1.0, np.abs(poles).max(axis=-1, keepdims=True))
            at_zero = np.abs(poles) <= 1e-12 * scale
            ok &= np.all(at_zero | (poles.real < 0), axis=-1)
    return ok


def right_half_plane_zeros(
    form: FactoredModalForm,
    end: ZeroEnd,
    operator: UncertainImpedance,
    environment: UncertainImpedance,
    top: float,
) -> Winding:
    """Certified number of zeros of f = det(I + Y Z) in the open right half-plane.

    Parameters
    ----------
    form : FactoredModalForm
        The two-ports' modal form (P two-ports, one robot).
    end : ZeroEnd
        The same two-ports about s = 0 (flat batch of P).
    operator, environment : UncertainImpedance
        Their nominal impedances couple the loop.
    top : float
        Frequency (rad/s) from which the tail [Ω, ∞) is tried first (then 10×, 100×, …,
        :data:`TAIL_DECADES`).

    Returns
    -------
    Winding
    """
    n = form.size
    zo, ze = _vector(operator)[0], _vector(environment)[0]
    leading = end.leading
    F0 = leading(zo, ze)
    w_low = end.band(0.0, operator, environment)
    decided = _poles_left(form) & (w_low > 0) & (np.abs(F0) > LEADING_RTOL * leading.size(zo, ze))
    # The tail: the lowest Ω of top·10^k whose disc excludes 0.
    omega_top = np.full(n, np.nan)
    tail_centre = np.zeros(n, dtype=complex)
    f_inf = np.zeros(n, dtype=complex)
    for k in range(TAIL_DECADES + 1):
        open_rows = np.flatnonzero(decided & np.isnan(omega_top))
        if not open_rows.size:
            break
        Om = np.full(open_rows.size, top * 10.0**k)
        c, r, inf = _tail(form, operator, environment, Om, open_rows)
        ok = np.abs(c) > r
        omega_top[open_rows[ok]] = Om[ok]
        tail_centre[open_rows[ok]], f_inf[open_rows[ok]] = c[ok], inf[ok]
    decided &= np.isfinite(omega_top) & (w_low < omega_top)
    sets = np.flatnonzero(decided)
    if not sets.size:
        return Winding(decided, np.full(n, -1), 0)
    # Shared knots between the lowest band and the highest tail; each set's chain starts at
    # its own ω_L and ends at its own Ω.
    low, high = float(w_low[sets].min()), float(omega_top[sets].max())
    count = max(int(np.ceil(np.log10(high / low) * KNOTS_PER_DECADE)), 1)
    knots = np.geomspace(low, high, count + 1)
    # Per set: [ω_L, the knots strictly between, Ω], the unused entries NaN.
    inner = np.where((knots > w_low[sets, None]) & (knots < omega_top[sets, None]), knots, np.nan)
    ends = np.concatenate([w_low[sets, None], inner, omega_top[sets, None]], axis=1)
    row, col = np.nonzero(~np.isnan(ends))
    values = ends[row, col]
    link = row[1:] == row[:-1]
    p_, lo, hi = sets[row[:-1][link]], values[:-1][link], values[1:][link]
    kept: list[tuple[NDArray, NDArray, NDArray]] = []
    evaluated = 0
    for _ in range(MAX_BISECTIONS + 1):
        centre, radius = _discs(form, operator, environment, lo, hi, p_)
        evaluated += lo.size
        ok = np.abs(centre) > radius
        kept.append((p_[ok], lo[ok], centre[ok]))
        if np.all(ok):
            break
        p_, lo, hi = p_[~ok], lo[~ok], hi[~ok]
        mid = np.sqrt(lo * hi)
        p_, lo, hi = np.tile(p_, 2), np.concatenate([lo, mid]), np.concatenate([mid, hi])
    else:
        decided[np.unique(p_)] = False
    kp, klo, kc = (np.concatenate(x) for x in zip(*kept, strict=True))
    order = np.lexsort((klo, kp))
    kp, kc = kp[order], kc[order]
    # Δ: from f(j0⁺) ~ F₀ (j0⁺)^{−P} to the first disc, disc to disc, the last disc to the
    # tail's, and the tail's to f(j∞), each a principal value (|Δarg| < π by the discs).
    same = kp[1:] == kp[:-1]
    first, last = np.r_[True, ~same], np.r_[~same, True]
    delta = np.zeros(n)
    np.add.at(delta, kp[1:][same], np.angle(kc[1:][same] / kc[:-1][same]))
    P = end.order.reshape(n)
    start = kp[first]
    delta[start] += np.angle(kc[first] * (1j) ** P[start] * np.sign(F0[start]))
    delta[kp[last]] += np.angle(tail_centre[kp[last]] / kc[last])
    delta[sets] += np.angle(f_inf[sets] / tail_centre[sets])
    count_z = 0.5 * P - delta / np.pi
    integral = np.abs(count_z - np.round(count_z)) < 0.25
    decided &= integral & (np.round(count_z) >= 0)
    zeros = np.where(decided, np.round(count_z), -1).astype(int)
    return Winding(decided, zeros, evaluated)


def nominal_stable(
    prob: AnalysisProblem,
    operator: UncertainImpedance,
    environment: UncertainImpedance,
    top: float,
) -> NDArray:
    """Nominal stability of every two-port of a problem, by the certified count where it
    decides and by the closed-loop eigenvalues elsewhere (:func:`nominal_loop`).

    A two-port is stable when f has no zero in the open right half-plane and F₀ ≠ 0 (no
    closed-loop pole at s = 0), the rule of :func:`nominal_loop`; a marginal F₀ (within
    rounding of 0) is left to that function, which decides it as there.

    Parameters
    ----------
    prob : AnalysisProblem
        A TwoPort's problem (its factored modal form and expansion).
    operator, environment : UncertainImpedance
    top : float
        As for :func:`right_half_plane_zeros` (the analysis grid's top).

    Returns
    -------
    ndarray of bool, shape prob.batch
    """
    batch = prob.batch
    n = int(np.prod(batch))
    expansion = expansion_of(prob)
    end = ZeroEnd.from_expansion(expansion, operator, environment, (n,))
    counted = right_half_plane_zeros(prob.modal_form(np.arange(n)), end, operator, environment, top)
    stable = counted.zeros == 0
    rest = np.flatnonzero(~counted.decided)
    if rest.size:
        A, B, C = (
            np.broadcast_to(x, (*batch, *x.shape[-2:])).reshape(n, *x.shape[-2:])[rest]
            for x in prob.realization
        )
        sub = ZeroExpansion(
            expansion.n_zero[rest], expansion.radius[rest], expansion.s[rest], expansion.Y[rest]
        )
        stable[rest] = nominal_loop((A, B, C), operator, environment, sub)[0]
    return stable.reshape(batch)
