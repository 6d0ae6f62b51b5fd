"""Certified frequency search: the exact margin over the whole frequency axis, not a grid.

The exact zero test (:mod:`compliant.robust.exact`) decides one frequency at a time. Between
two samples the critical frequency can be missed, and a margin found on a grid is then
optimistic. This module closes the gap by interval arithmetic on a modal form of the
two-port (``docs/robust.md``, "Certified search"):

- over a frequency interval I = [ω₁, ω₂] with centre ω_c, every entry of Y(jω) stays within a
  certified radius of Y(jω_c): with Y(s) = Σᵢ Rᵢ/(s − λᵢ),
  |Y(jω) − Y(jω_c)| ≤ Σᵢ |Rᵢ| |ω − ω_c| / (dist(λᵢ, jI) |jω_c − λᵢ|);
- the impedances' value sets over I and the κ-box lie in one hull rectangle (the real part is
  c, the imaginary part m ω − k/ω, bounded in closed form);
- a zero of f = 1 + Y_oo Z_o + Y_ee Z_e + det(Y) Z_o Z_e anywhere on I then implies a zero of
  the centre's f perturbed in its constant term by at most ρ, which moves Z_e = N(Z_o) by at
  most ρ / min |Y_ee + det(Y) Z_o|: the exact rectangle test on the enlarged rectangles
  excludes the whole interval.

Intervals that cannot be excluded at the current threshold are bisected and their midpoints
evaluated exactly, which may lower the threshold; the search ends when every interval of
[ω_min, ∞) is excluded. The frequency ∞ is covered by the form s·Y(s), Z(s)/s, which stays
bounded there.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from compliant._frequency import det2
from compliant._validation import freeze_arrays
from compliant.robust.certify_kernel import certified_search, regulator_mismatch
from compliant.robust.exact import Rectangle, rectangle_corners, zero_possible
from compliant.robust.search import WIDTH_FLOOR as SEARCH_WIDTH_FLOOR
from compliant.robust.search import box_parameters, certified_brackets
from compliant.uncertainty import UncertainImpedance

__all__ = [
    "CertifiedSearch",
    "FactoredModalForm",
    "IntervalBound",
    "ModalForm",
    "certified_margin_search",
    "certified_minimum",
    "entrywise_det_radius",
    "excluded",
    "hull_rectangle",
    "minor_residues",
    "search_above_low_band",
    "seed_intervals",
    "tail_rectangle",
]

#: Rounding safety factor applied to the measured accuracy of the modal form.
ACCURACY_SAFETY = 10.0
#: Relative width below which an interval is not split further (floating-point resolution).
MIN_RELATIVE_WIDTH = 1e-12
#: Maximum number of bisection levels of the certified search.
MAX_LEVELS = 80
#: Open intervals per two-port beyond which its certification gap is widened tenfold.
INTERVAL_BUDGET = 200
#: Widest certification gap: past it a two-port is left uncertified.
MAX_GAP = 0.1
#: Relative floor of rectangle half-widths (as in the per-frequency search).
WIDTH_FLOOR = 1e-10
#: Intervals processed per block (bounds the memory of the modal sums).
BLOCK = 60_000


class IntervalBound(NamedTuple):
    """Y(jω) and det Y(jω) over frequency intervals: centre values and certified radii.

    Attributes
    ----------
    centre : ndarray, shape (n, 2, 2), complex
        Y at the interval's centre (the modal form's value).
    radius : ndarray, shape (n, 2, 2)
        Bound on |Y(jω) − centre| entrywise over the interval.
    det : ndarray, shape (n,), complex
        det Y at the centre: det(centre), or det Y's own modal form (:func:`minor_residues`)
        where its enclosure is the tighter one.
    det_radius : ndarray, shape (n,)
        Bound on |det Y(jω) − det| over the interval. det Y's own modal form keeps the
        cancellations of det Y that the entries' moduli lose (and the rounding of det(centre)
        when det Y is far below the products of the entries).
    step : ndarray, shape (n, 3), complex
        First-order change of (Y_oo, Y_ee, det Y) at the interval's ends: over the interval
        q(ω) = q_c + t·step + e with t = (ω − ω_c)/h ∈ [−1, 1] real (h the half-width).
    rest : ndarray, shape (n, 3)
        Bound on |e|, the remainder beyond first order (and the forms' checked accuracy);
        |step| + rest is the radius of Y_oo, Y_ee and det Y.
    """

    centre: NDArray
    radius: NDArray
    det: NDArray
    det_radius: NDArray
    step: NDArray
    rest: NDArray


def minor_residues(
    lam: NDArray, CV: NDArray, WB: NDArray, pairs: tuple[tuple[int, int], ...]
) -> NDArray:
    """Residues of the 2×2 minors det[H_a, H_b] of H(s) = Σᵢ cᵢ bᵢᵀ/(s − λᵢ) at its poles.

    By Cauchy–Binet, det[H_a, H_b] = Σ_{i<j} Dᵢⱼ/((s − λᵢ)(s − λⱼ)) with
    Dᵢⱼ = (cᵢ × cⱼ)(b_{ia} b_{jb} − b_{ja} b_{ib}) (the i = j terms vanish), and in partial
    fractions det[H_a, H_b] = Σᵢ Eᵢ/(s − λᵢ), Eᵢ = Σ_{j≠i} Dᵢⱼ/(λᵢ − λⱼ): the minors have the
    simple poles of H and no others. Coincident poles give non-finite residues; the caller's
    accuracy check then rejects the form.

    Parameters
    ----------
    lam : ndarray, shape (..., N), complex
    CV : ndarray, shape (..., 2, N)
        Columns cᵢ (C V).
    WB : ndarray, shape (..., N, m)
        Rows bᵢᵀ (V⁻¹ B).
    pairs : tuple of (a, b)
        Column pairs of H.

    Returns
    -------
    ndarray, shape (..., N, len(pairs)), complex
    """
    c0, c1 = CV[..., 0, :], CV[..., 1, :]
    cross = c0[..., :, None] * c1[..., None, :] - c1[..., :, None] * c0[..., None, :]
    diff = lam[..., :, None] - lam[..., None, :]
    off = ~np.eye(lam.shape[-1], dtype=bool)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = np.where(off, 1.0 / np.where(off, diff, 1.0), 0.0)
        out = []
        for a, b in pairs:
            ba, bb = WB[..., :, a], WB[..., :, b]
            wedge = ba[..., :, None] * bb[..., None, :] - ba[..., None, :] * bb[..., :, None]
            out.append((cross * wedge * inv).sum(axis=-1))
    return np.stack(out, axis=-1)


def _checked_accuracy(miss: NDArray, scale: NDArray) -> NDArray:
    """:data:`ACCURACY_SAFETY` times the measured disagreement, plus rounding of the scale;
    infinite where the form is not finite."""
    acc = ACCURACY_SAFETY * miss + 1e-13 * scale
    return np.where(np.isfinite(acc), acc, np.inf)


def entrywise_det_radius(centre: NDArray, radius: NDArray) -> NDArray:
    """Bound on |det Y − det2(centre)| from the entries alone (Y entrywise within ``radius``).

    |ΔY_oo Y_ee + Y_oo ΔY_ee + ΔY_oo ΔY_ee − (ΔY_oe Y_eo + Y_oe ΔY_eo + ΔY_oe ΔY_eo)| in moduli,
    plus the rounding of det2 itself, 4ε (|Y_oo Y_ee| + |Y_oe Y_eo|): det Y can be far smaller
    than the products it is computed from. Shapes (n, 2, 2) → (n,).
    """
    zero = np.zeros(centre.shape, dtype=complex)
    return _entrywise_det(centre, zero, radius)[2]


def _entrywise_det(c: NDArray, s: NDArray, q: NDArray) -> tuple[NDArray, NDArray, NDArray]:
    """det Y for Y = c + t·s + e entrywise (|t| ≤ 1 real, |e| ≤ q): (det c, step, rest).

    y_a y_b = c_a c_b + t (s_a c_b + c_a s_b) + t² s_a s_b + e_a (c_b + t s_b) + e_b y_a, so the
    remainder of det = y₁₁ y₂₂ − y₁₂ y₂₁ beyond t·step is at most |s₁₁ s₂₂ − s₁₂ s₂₁| plus the
    e-terms in moduli, plus the rounding of det c.
    """
    a, m = np.abs(c), np.abs(s)
    step = (s[:, 0, 0] * c[:, 1, 1] + c[:, 0, 0] * s[:, 1, 1]) - (
        s[:, 0, 1] * c[:, 1, 0] + c[:, 0, 1] * s[:, 1, 0]
    )

    def pair(i: tuple[int, int], j: tuple[int, int]) -> NDArray:
        qa, qb = q[:, i[0], i[1]], q[:, j[0], j[1]]
        return qa * (a[:, j[0], j[1]] + m[:, j[0], j[1]]) + qb * (
            a[:, i[0], i[1]] + m[:, i[0], i[1]] + qa
        )

    products = a[:, 0, 0] * a[:, 1, 1] + a[:, 0, 1] * a[:, 1, 0]
    rest = (
        np.abs(s[:, 0, 0] * s[:, 1, 1] - s[:, 0, 1] * s[:, 1, 0])
        + pair((0, 0), (1, 1))
        + pair((0, 1), (1, 0))
        + 4.0 * np.finfo(float).eps * products
    )
    return det2(c), step, rest


def _det_bound(
    centre: NDArray,
    step: NDArray,
    rest: NDArray,
    own: tuple[NDArray, NDArray, NDArray] | None = None,
) -> IntervalBound:
    """:class:`IntervalBound` from Y = centre + t·step + e (|e| ≤ rest) entrywise and,
    optionally, det Y's own modal form ``own`` = (centre value, step, rest): per row, the
    enclosure of det Y with the smaller radius."""
    det, d_step, d_rest = _entrywise_det(centre, step, rest)
    if own is not None:
        o_det, o_step, o_rest = own
        better = np.isfinite(o_rest) & (np.abs(o_step) + o_rest < np.abs(d_step) + d_rest)
        det = np.where(better, o_det, det)
        d_step = np.where(better, o_step, d_step)
        d_rest = np.where(better, o_rest, d_rest)
    return IntervalBound(
        centre,
        np.abs(step) + rest,
        det,
        np.abs(d_step) + d_rest,
        np.stack([step[:, 0, 0], step[:, 1, 1], d_step], axis=-1),
        np.stack([rest[:, 0, 0], rest[:, 1, 1], d_rest], axis=-1),
    )


@dataclass(frozen=True)
class ModalForm:
    """Y(s) = Σᵢ Rᵢ/(s − λᵢ) for a batch of strictly proper 2×2 realizations.

    Attributes
    ----------
    poles : ndarray, shape (P, N), complex
        λᵢ, the eigenvalues of A.
    residues : ndarray, shape (P, N, 2, 2), complex
        Rᵢ = (C vᵢ)(wᵢᵀ B) from the eigendecomposition A = V Λ V⁻¹.
    feedthrough : ndarray, shape (P, 2, 2)
        C B, the limit of s Y(s) as s → ∞.
    accuracy : ndarray, shape (P,)
        Bound on |Y(jω) − Σᵢ Rᵢ/(jω − λᵢ)| entrywise: the modal form's disagreement with the
        model's own response on the check grid, times :data:`ACCURACY_SAFETY`.
    det_residues : ndarray, shape (P, N), complex
        det Y(s) = Σᵢ Eᵢ/(s − λᵢ) (:func:`minor_residues`).
    det_accuracy : ndarray, shape (P,)
        As ``accuracy``, for det Y against det of the model's response (∞ where the poles
        coincide: det Y is then bounded from the entries only).
    """

    poles: NDArray
    residues: NDArray
    feedthrough: NDArray
    accuracy: NDArray
    det_residues: NDArray
    det_accuracy: NDArray

    @classmethod
    def from_realization(
        cls, A: NDArray, B: NDArray, C: NDArray, omega: NDArray, Y: NDArray
    ) -> ModalForm:
        """Modal form of (A, B, C), checked against the model's response Y on ``omega``.

        Parameters
        ----------
        A, B, C : ndarray, shapes (P, N, N), (P, N, 2), (P, 2, N)
        omega : ndarray, shape (n_omega,)
            Check frequencies (rad/s).
        Y : ndarray, shape (P, n_omega, 2, 2)
            The model's response at ``omega``.
        """
        lam, V = np.linalg.eig(A)
        WB = np.linalg.solve(V, B.astype(complex))
        CV = C @ V
        R = CV.transpose(0, 2, 1)[..., :, None] * WB[..., :, None, :]
        E = minor_residues(lam, CV, WB, ((0, 1),))[..., 0]
        inv = 1.0 / (1j * omega[None, :, None] - lam[:, None, :])
        with np.errstate(invalid="ignore"):
            miss = np.abs(np.einsum("pkn,pnij->pkij", inv, R) - Y).max(axis=(1, 2, 3))
            det_miss = np.abs(np.einsum("pkn,pn->pk", inv, E) - det2(Y)).max(axis=1)
        acc = _checked_accuracy(miss, np.abs(Y).max(axis=(1, 2, 3)))
        det_acc = _checked_accuracy(det_miss, np.abs(det2(Y)).max(axis=1))
        E = np.where(np.isfinite(det_acc)[:, None], E, 0.0)
        return cls(lam, R, C @ B, acc, E, det_acc)

    @property
    def size(self) -> int:
        """Number of two-ports P."""
        return self.poles.shape[0]

    def subset(self, index: NDArray) -> ModalForm:
        """The forms of the two-ports ``index``."""
        return ModalForm(
            self.poles[index],
            self.residues[index],
            self.feedthrough[index],
            self.accuracy[index],
            self.det_residues[index],
            self.det_accuracy[index],
        )

    def response(self, omega: NDArray) -> NDArray:
        """Σᵢ Rᵢ/(jω − λᵢ) at ω of shape (P, k); returns (P, k, 2, 2)."""
        weight = 1.0 / (1j * omega[..., None] - self.poles[:, None, :])
        return np.einsum("pkn,pnij->pkij", weight, self.residues)

    def at(self, p: NDArray, omega: NDArray) -> NDArray:
        """Y(jω) of two-ports ``p`` at frequencies ``omega`` (both shape (n,)); (n, 2, 2)."""
        weight = 1.0 / (1j * omega[:, None] - self.poles[p])
        return np.einsum("kn,knij->kij", weight, self.residues[p])

    def interval(self, lo: NDArray, hi: NDArray, p: NDArray) -> IntervalBound:
        """Centre value and entrywise radius of Y(jω) and det Y(jω) over ω ∈ [lo, hi].

        With a = jω_c − λ and δ = ω − ω_c, 1/(jω − λ) = 1/a − jδ/a² − δ²/a³ + (jδ)³/(a³(jω − λ)),
        so Y(jω) − Y(jω_c) = −jδ Y₁ − δ² Y₂ + r with Y₁ = Σ Rᵢ/aᵢ², Y₂ = Σ Rᵢ/aᵢ³ (summed
        before taking moduli: the modes' cancellations are kept) and
        |r| ≤ h³ Σ |Rᵢ| / (|aᵢ|³ dist(λᵢ, jI)), h the half-width.

        Parameters
        ----------
        lo, hi : ndarray, shape (n,)
            Interval ends (rad/s), 0 < lo < hi < ∞.
        p : ndarray of int, shape (n,)
            Two-port of each interval.

        Returns
        -------
        IntervalBound
            Centred at ω_c = (lo + hi)/2, one row per interval.
        """
        lam = self.poles[p][:, None, :]
        R = np.concatenate(
            [self.residues[p].reshape(p.size, -1, 4), self.det_residues[p][..., None]], axis=-1
        )
        sums = _interval_sums(lam, R, lo[:, None, None], hi[:, None, None])
        return self._bound(*(x[:, 0] for x in sums), self.accuracy[p], self.det_accuracy[p])

    def grid_interval(self, lo: NDArray, hi: NDArray) -> IntervalBound:
        """As :meth:`interval` for the same intervals on every two-port (rows two-port-major)."""
        P, n = self.poles.shape[0], lo.size
        lam = self.poles[:, None, :]
        R = np.concatenate([self.residues.reshape(P, -1, 4), self.det_residues[..., None]], axis=-1)
        sums = _interval_sums(lam, R, lo[None, :, None], hi[None, :, None])
        return self._bound(
            *(x.reshape(P * n, 5) for x in sums),
            np.repeat(self.accuracy, n),
            np.repeat(self.det_accuracy, n),
        )

    @staticmethod
    def _bound(
        centre: NDArray, step: NDArray, rest: NDArray, acc: NDArray, det_acc: NDArray
    ) -> IntervalBound:
        """Rows (Y entries, det Y) of the interval sums, with twice the checked accuracies."""
        entries = lambda x: x[:, :4].reshape(-1, 2, 2)  # noqa: E731
        return _det_bound(
            entries(centre),
            entries(step),
            entries(rest) + 2.0 * acc[:, None, None],
            (centre[:, 4], step[:, 4], rest[:, 4] + 2.0 * det_acc),
        )

    def tail(self, lo: NDArray, p: NDArray) -> IntervalBound:
        """Value at s = ∞ and radius of s·Y(s) over s = jω, ω ∈ [Ω, ∞).

        s Y(s) = C B + Σᵢ λᵢ Rᵢ/(s − λᵢ) = C B + (C A B)/s + Σᵢ λᵢ² Rᵢ/(s (s − λᵢ)), so
        |s Y(s) − C B| ≤ |C A B|/Ω + Σᵢ |λᵢ|² |Rᵢ| / (Ω dᵢ), dᵢ = min_{ω ≥ Ω} |jω − λᵢ|.
        det(s Y) is bounded from the entries.
        """
        R = self.residues[p].reshape(p.size, -1, 4)
        feed = self.feedthrough[p]
        radius = _tail_radius(self.poles[p], R, feed.reshape(-1, 4), self.accuracy[p], lo)
        centre = feed.astype(complex)
        return _det_bound(centre, np.zeros_like(centre), radius.reshape(-1, 2, 2))


def _tail_radius(
    lam: NDArray, R: NDArray, feedthrough: NDArray, accuracy: NDArray | float, lo: NDArray
) -> NDArray:
    """Bound on |s H(s) − C B| over s = jω, ω ≥ Ω, for H(s) = Σᵢ Rᵢ/(s − λᵢ).

    s H(s) = C B + (C A B)/s + Σᵢ λᵢ² Rᵢ/(s (s − λᵢ)), so the bound is
    (|C A B| + Σᵢ |λᵢ|² |Rᵢ|/dᵢ)/Ω with dᵢ = min_{ω ≥ Ω} |jω − λᵢ|, plus the disagreement of
    Σᵢ Rᵢ with C B and twice the checked accuracy times Ω.

    Parameters
    ----------
    lam : ndarray, shape (k, N) or (N,)
        Poles (per tail, or shared).
    R : ndarray, shape (k, N, m) or (N, m)
        Residues.
    feedthrough : ndarray, shape (k, m) or (m,)
        C B.
    accuracy : ndarray, shape (k,), or float
        Checked accuracy of the modal form.
    lo : ndarray, shape (k,)
        Ω of each tail (rad/s).

    Returns
    -------
    ndarray, shape (k, m)
    """
    k = lo.size
    lam = np.broadcast_to(lam, (k, lam.shape[-1]))
    R = np.broadcast_to(R, (k, *R.shape[-2:]))
    cab = np.abs(np.einsum("kn,knm->km", lam + 0j, R))
    above = np.maximum(lam.imag, lo[:, None])  # the closest ω ≥ Ω to Im λ
    d = np.hypot(lam.real, above - lam.imag)
    rest = np.einsum("kn,knm->km", np.abs(lam) ** 2 / d, np.abs(R))
    mismatch = np.abs(feedthrough - R.sum(axis=1))
    return (cab + rest) / lo[:, None] + mismatch + 2.0 * (np.asarray(accuracy) * lo)[:, None]


def _interval_sums(
    lam: NDArray, R: NDArray, lo: NDArray, hi: NDArray
) -> tuple[NDArray, NDArray, NDArray]:
    """Centre, first-order step and remainder of :meth:`ModalForm.interval` as batched matrix
    products.

    ``lam`` (B, 1, N), ``R`` (B, N, m), ``lo``/``hi`` broadcasting to (B, n, 1); the step is
    h·(−j Σ Rᵢ/aᵢ²), the remainder h² |Σ Rᵢ/aᵢ³| + h³ Σ |Rᵢ|/(|aᵢ|³ dist(λᵢ, jI)).
    """
    wc = 0.5 * (lo + hi)
    h = 0.5 * (hi - lo)
    inv = 1.0 / (1j * wc - lam)
    inv2 = inv * inv
    centre = inv @ R
    step = -1j * h * (inv2 @ R)
    second = np.abs((inv2 * inv) @ R)
    gap = np.maximum(np.maximum(lo - lam.imag, lam.imag - hi), 0.0)
    mod = np.abs(inv)
    rest = ((mod * mod * mod) / np.hypot(lam.real, gap)) @ np.abs(R)
    return centre, step, h * h * (second + h * rest)


def _modal_terms(
    lam: NDArray, R: NDArray, lo: NDArray, hi: NDArray
) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """Taylor terms of f(ω) = Σᵢ Rᵢ/(jω − λᵢ) over the intervals [lo, hi].

    f(ω) = f₀ + δ f₁ + δ² f₂ + r with δ = ω − ω_c and |r| ≤ h³ E (h the half-width), from
    1/(jω − λ) = 1/a − jδ/a² − δ²/a³ + (jδ)³/(a³ (jω − λ)) with a = jω_c − λ; the terms are
    summed over the modes before any modulus is taken.

    Parameters
    ----------
    lam, R : ndarray
        Either shared poles (N,) with residues (N, m), or per-interval poles (n, N) with
        scalar residues (n, N).
    lo, hi : ndarray, shape (n,)
        Interval ends (rad/s), 0 < lo < hi.

    Returns
    -------
    f0, f1, f2 : ndarray, complex, shape (m, n) for shared poles (the intervals along the
        last axis), else (n,)
    E : ndarray, same shape, real
    """
    shared = lam.ndim == 1
    # Shared poles: the modes along the first axis, the intervals along the last.
    lam, lo, hi = (lam[:, None], lo, hi) if shared else (lam, lo[:, None], hi[:, None])
    inv = 1.0 / (0.5j * (lo + hi) - lam)
    inv2 = inv * inv
    gap = np.maximum(np.maximum(lo - lam.imag, lam.imag - hi), 0.0)
    with np.errstate(divide="ignore"):
        bound = np.abs(inv) ** 3 / np.hypot(lam.real, gap)
    if shared:
        Rt = R.T
        return Rt @ inv, -1j * (Rt @ inv2), -(Rt @ (inv2 * inv)), np.abs(Rt) @ bound
    return (
        (inv * R).sum(axis=-1),
        -1j * (inv2 * R).sum(axis=-1),
        -(inv2 * inv * R).sum(axis=-1),
        (bound * np.abs(R)).sum(axis=-1),
    )


def _unique_intervals(lo: NDArray, hi: NDArray) -> tuple[NDArray, NDArray, NDArray]:
    """Distinct (lo, hi) pairs and the index of each interval among them."""
    pairs, inverse = np.unique(lo + 1j * hi, return_inverse=True)
    return pairs.real, pairs.imag, inverse.reshape(-1)


#: Column pairs of H = [Y₀ | n] whose minors give det Y (Cauchy–Binet).
MINORS = ((0, 1), (0, 2), (1, 2))


def _product_terms(
    a: tuple[NDArray, ...], g: tuple[NDArray, ...], eps_a: float, eps_g: NDArray, h: NDArray
) -> tuple[NDArray, ...]:
    """Taylor terms of the product a·g of two functions given by their terms (broadcasting).

    With a = a₀ + a₁δ + a₂δ² + r_a, |r_a| ≤ h³E_a (likewise g) and |δ| ≤ h,
    a g = p₀ + p₁δ + p₂δ² + p₃δ³ + p₄δ⁴ + r_a g + a_p r_g (a_p the polynomial part of a), so
    |a g − p₀ − p₁δ − p₂δ²| ≤ h³ (|a₁||g₂| + |a₂||g₁| + h|a₂||g₂| + E_a max|g| + max|a_p| E_g)
    (|p₃| ≤ |a₁||g₂| + |a₂||g₁|, |p₄| = |a₂||g₂|). The forms agree
    with the model within eps_a and eps_g, so the product within
    eps_a (max|g| + eps_g) + max|a| eps_g.

    Returns
    -------
    p0, p1, p2 : ndarray, complex
    third : ndarray
        Coefficient of h³ in the remainder bound.
    accuracy : ndarray
    """
    a0, a1, a2, Ea = a
    g0, g1, g2, Eg = g
    A0, A1, A2 = np.abs(a0), np.abs(a1), np.abs(a2)
    G0, G1, G2 = np.abs(g0), np.abs(g1), np.abs(g2)
    g_max = G0 + h * (G1 + h * (G2 + h * Eg))
    a_poly = A0 + h * (A1 + h * A2)
    third = A1 * G2 + A2 * (G1 + h * G2) + Ea * g_max + a_poly * Eg
    accuracy = eps_a * (g_max + eps_g) + (a_poly + h**3 * Ea) * eps_g
    return a0 * g0, a1 * g0 + a0 * g1, a2 * g0 + a1 * g1 + a0 * g2, third, accuracy


def _sum_terms(
    base: tuple[NDArray, ...], prod: tuple[NDArray, ...], eps_base: float, h: NDArray
) -> tuple[NDArray, NDArray, NDArray]:
    """Centre, first-order step and remainder of base + product over |δ| ≤ h: the Taylor
    coefficients are added before the modulus; twice the accuracies join the remainder."""
    b0, b1, b2, Eb = base
    p0, p1, p2, third, accuracy = prod
    rest = h * h * (np.abs(b2 + p2) + h * (Eb + third))
    return b0 + p0, h * (b1 + p1), rest + 2.0 * (eps_base + accuracy)


@dataclass(frozen=True)
class FactoredModalForm:
    """Y(s) = Y₀(s) + n(s) g(s)ᵀ for a grid of regulators on one robot.

    The regulator-independent part H = [Y₀ | n] (2×3: the two force ports and the desired
    velocity of the regulator path) has one modal form shared by all two-ports; only the
    regulators g = (g_o, g_e) (SISO, proper) differ. An interval bound then costs the shared
    modal sums once per distinct interval and a few operations per two-port: the Taylor terms
    of Y follow from those of H and g by the product rule (summed before the modulus, as in
    :meth:`ModalForm.interval`), and only the third-order remainder is bounded term by term.

    Attributes
    ----------
    poles : ndarray, shape (N,), complex
        Poles of H.
    residues : ndarray, shape (N, 2, 3), complex
    feedthrough : ndarray, shape (2, 3)
        C B of H (the limit of s H(s)).
    accuracy : float
        Entrywise bound on the disagreement of H's modal form with the model's H on the
        check grid, times :data:`ACCURACY_SAFETY`.
    regulator_poles, regulator_residues : tuple of two ndarrays, shape (P, r_j)
        Modal forms g_j(s) = d_j + Σ Rᵢ/(s − λᵢ) of the operator (j = 0) and environment
        (j = 1) regulators of the P two-ports.
    regulator_feedthrough, regulator_accuracy : tuple of two ndarrays, shape (P,)
        d_j and the checked accuracy of g_j's modal form.
    minor_residues : ndarray, shape (N, 3), complex
        Modal forms of the minors m₁₂, m₁₃, m₂₃ of H (:func:`minor_residues`): by
        Cauchy–Binet det Y = m₁₂ − g_o m₂₃ + g_e m₁₃, linear in the regulators.
    minor_accuracy : float
        As ``accuracy``, for the minors (∞ where H's poles coincide).
    """

    poles: NDArray
    residues: NDArray
    feedthrough: NDArray
    accuracy: float
    regulator_poles: tuple[NDArray, NDArray]
    regulator_residues: tuple[NDArray, NDArray]
    regulator_feedthrough: tuple[NDArray, NDArray]
    regulator_accuracy: tuple[NDArray, NDArray]
    minor_residues: NDArray
    minor_accuracy: float

    @classmethod
    def from_factors(
        cls,
        A: NDArray,
        B: NDArray,
        C: NDArray,
        regulators: tuple[tuple[NDArray, ...], tuple[NDArray, ...]],
        omega: NDArray,
        H: NDArray,
        g: tuple[NDArray, NDArray],
    ) -> FactoredModalForm:
        """Modal forms of H = C (sI − A)⁻¹ B and of the regulators, checked on ``omega``.

        Parameters
        ----------
        A, B, C : ndarray, shapes (N, N), (N, 3), (2, N)
            Realization of H = [Y₀ | n] (strictly proper).
        regulators : pair of (A_g, B_g, C_g, D_g)
            Batched realizations of g_o and g_e, shapes (P, r, r), (P, r, 1), (P, 1, r),
            (P, 1, 1).
        omega : ndarray, shape (n_omega,)
            Check frequencies (rad/s).
        H : ndarray, shape (n_omega, 2, 3)
            The model's H on ``omega``.
        g : pair of ndarray, shape (P, n_omega)
            The regulators' responses on ``omega``.
        """
        lam, R, acc, M, m_acc = _shared_form(A, B, C, omega, H)
        poles, residues, feed, accuracy = [], [], [], []
        for (Ag, Bg, Cg, Dg), resp in zip(regulators, g, strict=True):
            mu, U = np.linalg.eig(Ag)
            res = (Cg @ U)[:, 0, :] * np.linalg.solve(U, Bg.astype(complex))[:, :, 0]
            d = Dg[:, 0, 0].astype(float)
            miss, scale = regulator_mismatch(
                np.ascontiguousarray(d),
                np.ascontiguousarray(mu, dtype=complex),
                np.ascontiguousarray(res, dtype=complex),
                np.ascontiguousarray(omega, dtype=float),
                np.ascontiguousarray(resp, dtype=complex),
            )
            poles.append(mu)
            residues.append(res)
            feed.append(d)
            accuracy.append(ACCURACY_SAFETY * miss + 1e-13 * scale)
        return cls(
            lam,
            R,
            C @ B,
            acc,
            tuple(poles),
            tuple(residues),
            tuple(feed),
            tuple(accuracy),
            M,
            m_acc,
        )

    @property
    def size(self) -> int:
        """Number of two-ports P."""
        return self.regulator_feedthrough[0].shape[0]

    def subset(self, index: NDArray) -> FactoredModalForm:
        """The forms of the two-ports ``index`` (H is shared)."""
        pick = lambda xs: tuple(x[index] for x in xs)  # noqa: E731
        return FactoredModalForm(
            self.poles,
            self.residues,
            self.feedthrough,
            self.accuracy,
            pick(self.regulator_poles),
            pick(self.regulator_residues),
            pick(self.regulator_feedthrough),
            pick(self.regulator_accuracy),
            self.minor_residues,
            self.minor_accuracy,
        )

    def _regulator(self, j: int, p: NDArray, omega: NDArray) -> NDArray:
        lam, R = self.regulator_poles[j][p], self.regulator_residues[j][p]
        return self.regulator_feedthrough[j][p] + (R / (1j * omega[:, None] - lam)).sum(-1)

    def at(self, p: NDArray, omega: NDArray) -> NDArray:
        """Y(jω) of two-ports ``p`` at frequencies ``omega`` (both shape (n,)); (n, 2, 2)."""
        unique, inverse = np.unique(omega, return_inverse=True)
        H = (1.0 / (1j * unique[:, None] - self.poles)) @ self.residues.reshape(-1, 6)
        H = H.reshape(-1, 2, 3)[inverse.reshape(-1)]
        g = np.stack([self._regulator(j, p, omega) for j in (0, 1)], axis=-1)
        return H[:, :, :2] + H[:, :, 2, None] * g[:, None, :]

    def _combine(
        self, Ht: tuple[NDArray, ...], gt: tuple[NDArray, ...], eps_g: NDArray, h: NDArray
    ) -> IntervalBound:
        """Bounds of Y = Y₀ + n gᵀ and det Y = m₁₂ − g_o m₂₃ + g_e m₁₃ from Taylor terms.

        ``Ht`` holds the terms of H and its minors, shape (9, k) (H row-major, then m₁₂,
        m₁₃, m₂₃), ``gt`` those of g and ``eps_g`` their accuracies, shape (2, k); the products
        by :func:`_product_terms`. The intervals run along the last axis, so that the outer
        products n gᵀ broadcast over long contiguous rows.
        """
        H = tuple(t[:6].reshape(2, 3, -1) for t in Ht)
        m = tuple(t[6:] for t in Ht)
        Y0 = tuple(t[:, :2] for t in H)
        n = tuple(t[:, 2:] for t in H)
        g = tuple(t[None] for t in gt)
        prod = _product_terms(n, g, self.accuracy, eps_g[None], h)
        centre, step, rest = _sum_terms(Y0, prod, self.accuracy, h)
        # det Y: m₁₂ plus v·g with v = (−m₂₃, m₁₃); the remainder bounds are moduli.
        v = (*(np.stack([-t[2], t[1]]) for t in m[:3]), m[3][[2, 1]])
        m12 = tuple(t[0] for t in m)
        dprod = tuple(x.sum(axis=0) for x in _product_terms(v, gt, self.minor_accuracy, eps_g, h))
        own = _sum_terms(m12, dprod, self.minor_accuracy, h)
        rows = lambda x: np.moveaxis(x, -1, 0)  # noqa: E731
        return _det_bound(rows(centre), rows(step), rows(rest), own)

    def _regulator_terms(self, p: NDArray, lo: NDArray, hi: NDArray) -> tuple[NDArray, ...]:
        """Taylor terms of (g_o, g_e) over the intervals, shape (2, k) each."""
        terms = []
        for j in (0, 1):
            lam, R = self.regulator_poles[j][p], self.regulator_residues[j][p]
            f0, f1, f2, E = _modal_terms(lam, R, lo, hi)
            terms.append((f0 + self.regulator_feedthrough[j][p], f1, f2, E))
        return tuple(np.stack([t[i] for t in terms]) for i in range(4))

    def _accuracy(self, p: NDArray) -> NDArray:
        return np.stack([self.regulator_accuracy[j][p] for j in (0, 1)])

    def _shared_residues(self) -> NDArray:
        """H's residues and its minors', shape (N, 9)."""
        return np.concatenate([self.residues.reshape(-1, 6), self.minor_residues], axis=1)

    def shared_terms(
        self, lo: NDArray, hi: NDArray
    ) -> tuple[NDArray, tuple[NDArray, NDArray, NDArray, NDArray]]:
        """Taylor terms of H and of its minors m₁₂, m₁₃, m₂₃ over intervals, once per distinct
        interval.

        Returns
        -------
        inverse : ndarray of int, shape (n,)
            Distinct interval of each interval.
        terms : (f0, f1, f2, E), each of shape (9, k)
            :func:`_modal_terms` of H (row-major) and its minors at the k distinct intervals.
        """
        ulo, uhi, inverse = _unique_intervals(lo, hi)
        return inverse, _modal_terms(self.poles, self._shared_residues(), ulo, uhi)

    def interval(self, lo: NDArray, hi: NDArray, p: NDArray) -> IntervalBound:
        """Centre value and entrywise radius of Y(jω) and det Y(jω) over ω ∈ [lo, hi].

        As :meth:`ModalForm.interval`; H's terms are computed once per distinct interval.
        """
        inverse, terms = self.shared_terms(lo, hi)
        Ht = tuple(t[:, inverse] for t in terms)
        gt = self._regulator_terms(p, lo, hi)
        return self._combine(Ht, gt, self._accuracy(p), 0.5 * (hi - lo))

    def grid_interval(self, lo: NDArray, hi: NDArray) -> IntervalBound:
        """As :meth:`interval` for the same intervals on every two-port (rows two-port-major)."""
        P, n = self.size, lo.size
        terms = _modal_terms(self.poles, self._shared_residues(), lo, hi)
        Ht = tuple(np.tile(t, (1, P)) for t in terms)
        p = np.repeat(np.arange(P), n)
        lo_k, hi_k = np.tile(lo, P), np.tile(hi, P)
        gt = self._regulator_terms(p, lo_k, hi_k)
        return self._combine(Ht, gt, self._accuracy(p), 0.5 * (hi_k - lo_k))

    def tail(self, lo: NDArray, p: NDArray) -> IntervalBound:
        """Value at s = ∞ and radius of s·Y(s) over s = jω, ω ∈ [Ω, ∞).

        s Y = s Y₀ + (s n) gᵀ with s H bounded as in :meth:`ModalForm.tail` and
        |g_j(jω) − d_j| ≤ Σᵢ |Rᵢ| / dᵢ, dᵢ = min_{ω ≥ Ω} |jω − λᵢ|; det(s Y) from the entries.
        """
        R = self.residues.reshape(-1, 6)
        rH = _tail_radius(self.poles, R, self.feedthrough.reshape(6), self.accuracy, lo).reshape(
            -1, 2, 3
        )
        CB = self.feedthrough
        rg, dg = [], []
        for j in (0, 1):
            mu, res = self.regulator_poles[j][p], self.regulator_residues[j][p]
            above = np.maximum(mu.imag, lo[:, None])
            dist = np.hypot(mu.real, above - mu.imag)
            rg.append((np.abs(res) / dist).sum(-1) + self.regulator_accuracy[j][p])
            dg.append(self.regulator_feedthrough[j][p])
        rg, dg = np.stack(rg, axis=-1), np.stack(dg, axis=-1)
        n_c, n_r = CB[None, :, 2], rH[:, :, 2]
        centre = CB[None, :, :2] + n_c[:, :, None] * dg[:, None, :]
        radius = (
            rH[:, :, :2]
            + np.abs(n_c)[:, :, None] * rg[:, None, :]
            + n_r[:, :, None] * np.abs(dg)[:, None, :]
            + n_r[:, :, None] * rg[:, None, :]
        )
        centre = centre.astype(complex)
        return _det_bound(centre, np.zeros_like(centre), radius)


#: Modal forms of H kept per process (:func:`_shared_form`).
SHARED_FORM_CACHE = 64
_SHARED_FORMS: OrderedDict[tuple, tuple] = OrderedDict()


def _shared_form(
    A: NDArray, B: NDArray, C: NDArray, omega: NDArray, H: NDArray
) -> tuple[NDArray, NDArray, float, NDArray, float]:
    """H's modal form and its minors', checked against the model's H on ``omega``.

    The same robot part serves every regulator chunk of a configuration and axis, so it is
    computed once per process and kept (the last :data:`SHARED_FORM_CACHE`, read-only): the
    same values as computed afresh.

    Returns
    -------
    poles, residues, accuracy, minor_residues, minor_accuracy
        As the attributes of :class:`FactoredModalForm`.
    """
    A, B, C, omega, H = (np.asarray(x) for x in (A, B, C, omega, H))
    key = (A.tobytes(), B.tobytes(), C.tobytes(), omega.tobytes(), H.tobytes(), A.shape, H.shape)
    found = _SHARED_FORMS.get(key)
    if found is not None:
        _SHARED_FORMS.move_to_end(key)
        return found
    lam, V = np.linalg.eig(A)
    WB = np.linalg.solve(V, B.astype(complex))
    CV = C @ V
    R = CV.T[:, :, None] * WB[:, None, :]
    inv = 1.0 / (1j * omega[:, None] - lam)
    miss = np.abs(np.einsum("kn,nij->kij", inv, R) - H).max(initial=0.0)
    acc = float(ACCURACY_SAFETY * miss + 1e-13 * np.abs(H).max(initial=0.0))
    M = minor_residues(lam, CV, WB, MINORS)
    model_minors = np.stack([det2(H[:, :, [a, b]]) for a, b in MINORS], axis=-1)
    with np.errstate(invalid="ignore"):
        m_miss = np.abs(inv @ M - model_minors).max(initial=0.0)
    m_acc = float(_checked_accuracy(m_miss, np.abs(model_minors).max(initial=0.0)))
    M = M if np.isfinite(m_acc) else np.zeros_like(M)
    for x in (lam, R, M):
        x.setflags(write=False)
    found = (lam, R, acc, M, m_acc)
    _SHARED_FORMS[key] = found
    if len(_SHARED_FORMS) > SHARED_FORM_CACHE:
        _SHARED_FORMS.popitem(last=False)
    return found


def hull_rectangle(
    imp: UncertainImpedance, kappa: NDArray, lo: NDArray, hi: NDArray
) -> tuple[NDArray, NDArray, NDArray]:
    """A rectangle holding Z(jω) for every ω ∈ [lo, hi] and every parameter of the κ-box.

    Re Z = c and Im Z = m ω − k/ω (m > 0 inside the box). For fixed (m, k) the imaginary
    part is increasing in ω when k ≥ 0 and convex when k < 0, so its extremes over the
    interval are at the ends or at ω = √(−k/m).

    Parameters
    ----------
    imp : UncertainImpedance
    kappa : ndarray, shape (n,)
        Box scales, below the mass limit.
    lo, hi : ndarray, shape (n,)
        Interval ends (rad/s), 0 < lo ≤ hi.

    Returns
    -------
    centre : ndarray, complex; a, b : ndarray
        Centre and real/imaginary half-widths.
    """
    (mn, cn, kn), (md, cd, kd) = imp.nominal, imp.deviation
    m_lo, m_hi = mn - kappa * md, mn + kappa * md
    k_lo, k_hi = kn - kappa * kd, kn + kappa * kd
    with np.errstate(invalid="ignore", divide="ignore"):
        turn = np.clip(np.sqrt(np.maximum(-k_hi, 0.0) / m_lo), lo, hi)
    low_at = np.where(k_hi >= 0, lo, turn)
    im_lo = m_lo * low_at - k_hi / low_at
    im_hi = np.maximum(m_hi * hi - k_lo / hi, m_hi * lo - k_lo / lo)
    centre = cn + 0.5j * (im_lo + im_hi)
    return _floored(centre, np.broadcast_to(kappa * cd, np.shape(lo)), 0.5 * (im_hi - im_lo))


def tail_rectangle(
    imp: UncertainImpedance, kappa: NDArray, lo: NDArray
) -> tuple[NDArray, NDArray, NDArray]:
    """A rectangle holding Z(jω)/(jω) = (m − k/ω²) − j c/ω for ω ≥ lo over the κ-box."""
    (mn, cn, kn), (md, cd, kd) = imp.nominal, imp.deviation
    m_lo, m_hi = mn - kappa * md, mn + kappa * md
    k_lo, k_hi = kn - kappa * kd, kn + kappa * kd
    c_lo, c_hi = cn - kappa * cd, cn + kappa * cd
    re_lo = m_lo - np.maximum(k_hi, 0.0) / lo**2
    re_hi = m_hi - np.minimum(k_lo, 0.0) / lo**2
    im_lo = -np.maximum(c_hi, 0.0) / lo
    im_hi = -np.minimum(c_lo, 0.0) / lo
    centre = 0.5 * (re_lo + re_hi) + 0.5j * (im_lo + im_hi)
    return _floored(centre, 0.5 * (re_hi - re_lo), 0.5 * (im_hi - im_lo))


def _floored(centre: NDArray, a: NDArray, b: NDArray) -> tuple[NDArray, NDArray, NDArray]:
    floor = WIDTH_FLOOR * np.abs(centre)
    return centre, np.maximum(a, floor), np.maximum(b, floor)


def _distance(point: NDArray, rect: tuple[NDArray, NDArray, NDArray]) -> NDArray:
    centre, a, b = rect
    d = point - centre
    with np.errstate(invalid="ignore"):
        return np.hypot(np.maximum(np.abs(d.real) - a, 0.0), np.maximum(np.abs(d.imag) - b, 0.0))


def _min_modulus(y: NDArray, d: NDArray, rect: tuple[NDArray, NDArray, NDArray]) -> NDArray:
    """min |y + d z| over z in the rectangle: |d| times the distance of −y/d to it."""
    with np.errstate(invalid="ignore", divide="ignore"):
        exact = np.abs(d) * _distance(-y / d, rect)
    return np.where(d != 0, np.nan_to_num(exact, nan=0.0), np.abs(y)) * (1.0 - 1e-12)


def excluded(bound: IntervalBound, ro: tuple[NDArray, ...], re: tuple[NDArray, ...]) -> NDArray:
    """Whether f = 1 + Y_oo Z_o + Y_ee Z_e + det(Y) Z_o Z_e ≠ 0 for every Y and Z allowed.

    Over the interval (Y_oo, Y_ee, det Y) = centre + t·step + e with t ∈ [−1, 1] and |e| ≤ rest
    (``bound``); Z_o, Z_e lie in the rectangles ``ro`` and ``re``. A zero implies
    |f(centre, Z)| ≤ ρ with ρ = V + q_oo |Z_o| + q_ee |Z_e| + q_det |Z_o||Z_e|, where
    V = max |s_oo Z_o + s_ee Z_e + s_det Z_o Z_e| is the first-order change, taken at the 16
    vertex pairs (affine in each impedance, so its modulus is largest at vertices: the terms
    cancel as they do in f), and the q are the remainders; hence
    N(Z_o) = −(1 + Y_oo Z_o)/(Y_ee + det Y Z_o) within ρ/|β| of R_e, β = Y_ee + det Y Z_o
    (and symmetrically). Where |β| < β₀, |f| ≥ |1 + Y_oo z*| − |Y_oo| β₀/|det Y| − β₀ max|Z_e|
    with z* the pole of N; β₀ is chosen so that this exceeds ρ, and elsewhere R_e is enlarged
    by ρ/max(β₀, min |β|). If either enlarged exact test finds no zero, there is none.

    Parameters
    ----------
    bound : IntervalBound
        n rows.
    ro, re : tuple of ndarray
        (centre, a, b) of the operator's and the environment's rectangles, shape (n,).

    Returns
    -------
    ndarray of bool, shape (n,)
    """
    y1, y2, y3 = bound.centre[:, 0, 0], bound.centre[:, 1, 1], bound.det
    reach_o = np.abs(ro[0]) + np.hypot(ro[1], ro[2])
    reach_e = np.abs(re[0]) + np.hypot(re[1], re[2])
    s, q = bound.step, bound.rest
    # The 16 vertex pairs along the leading axes, the intervals along the last.
    zo = rectangle_corners(Rectangle(*ro))[0][:, None, :]
    ze = rectangle_corners(Rectangle(*re))[0][None, :, :]
    s_oo, s_ee, s_det = np.ascontiguousarray(s.T)
    first = np.abs(s_oo * zo + ze * (s_ee + s_det * zo))
    rest = q[:, 0] * reach_o + q[:, 1] * reach_e + q[:, 2] * reach_o * reach_e
    rho = first.max(axis=(0, 1)) + rest
    out = np.zeros(y1.shape, dtype=bool)
    rows = np.arange(y1.size)
    # The operator's rectangle enlarged first: on the KUKA map it excludes 17 % more
    # intervals than the environment's, and the second test runs only on the intervals the
    # first leaves open.
    for swap in (True, False):
        sel = None if rows.size == y1.size else rows
        first, second = (
            tuple(_subset(x, sel) for x in r) for r in ((re, ro) if swap else (ro, re))
        )
        ya, yb = (_subset(y, sel) for y in ((y2, y1) if swap else (y1, y2)))
        det, rho_r, rest_r, s_r = (_subset(x, sel) for x in (y3, rho, rest, s))
        # Enlarge the second rectangle by ρ / min over the first of |y_second + det z|.
        g = _min_modulus(yb, det, first)
        # Near the pole z* = −y_b/det of the Möbius map, |f| ≥ |1 + y_a z| − |β||Z| stays
        # large: where |β| < β₀ that alone exceeds ρ, so only |β| ≥ β₀ needs the enlargement.
        reach = np.abs(second[0]) + np.hypot(second[1], second[2])
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            pole_value = np.abs(1.0 + ya * (-yb / det))
            beta0 = 0.5 * (pole_value - rho_r) / (np.abs(ya) / np.abs(det) + reach)
            beta0 = np.where((det != 0) & np.isfinite(beta0) & (beta0 > 0), beta0, 0.0)
            g = np.maximum(g, beta0)
            grow = np.where(g > 0, rho_r / g, np.inf)
        sa, sb = (s_r[:, 1], s_r[:, 0]) if swap else (s_r[:, 0], s_r[:, 1])
        grow_a, grow_b = _directed_growth(sa, sb, s_r[:, 2], yb, det, first, second, g, rest_r)
        todo = np.flatnonzero(np.isfinite(grow))
        wide = (
            second[0][todo],
            second[1][todo] + np.fmin(grow, grow_a)[todo],
            second[2][todo] + np.fmin(grow, grow_b)[todo],
        )
        own = Rectangle(*(x[todo] for x in first))
        zero = zero_possible(ya[todo], yb[todo], det[todo], own, Rectangle(*wide))
        out[rows[todo[~zero]]] = True
        rows = rows[~out[rows]]
        if not rows.size:
            break
    return out


def _subset(x: NDArray, rows: NDArray | None) -> NDArray:
    """``x`` at ``rows`` (all of it for None)."""
    return x if rows is None else x[rows]


def _vertex_components(a: NDArray, b: NDArray, x: NDArray) -> tuple[NDArray, NDArray]:
    """Largest |Re| and |Im| of (u a + j v b) x over u, v ∈ [−1, 1] (at a vertex)."""
    re, im = np.abs(x.real), np.abs(x.imag)
    return a * re + b * im, a * im + b * re


def _directed_growth(
    s_a: NDArray,
    s_b: NDArray,
    s_det: NDArray,
    y_b: NDArray,
    y_det: NDArray,
    first: tuple[NDArray, ...],
    second: tuple[NDArray, ...],
    g: NDArray,
    rest: NDArray,
) -> tuple[NDArray, NDArray]:
    """Real and imaginary enlargements of the second rectangle that follow the zero's motion.

    At a zero, α + β Z = −Φ with α = 1 + y_a z, β = y_b + det z (z in the first rectangle, Z in
    the second) and Φ = t (s_a z + (s_b + s_det z) Z) + E, |E| ≤ ``rest``, t ∈ [−1, 1]; so the
    Möbius image N(z) = −α/β = Z + Φ/β with Φ/β = t (μ(z) + Z λ(z)) + E/β, μ = s_a z/β,
    λ = (s_b + s_det z)/β. With w = z − z_c, w₂ = Z − c₂ (z_c, c₂ the rectangles' centres),
    β = β_c + det w and K = s_det β_c − (s_b + s_det z_c) det:

        λ(z) − λ_c = w K/(β β_c),   μ(z) − μ_c = s_a y_b w/(β β_c),
        μ(z) + Z λ(z) = M + w₂ λ_c + w L − w² det L/β + w₂ w K/(β β_c),

    M = μ_c + c₂ λ_c and L = (c₂ K + s_a y_b)/β_c² (1/β = 1/β_c − det w/(β β_c) puts the part
    linear in w over β_c²). The terms linear in w₂ and in w are bounded by components at the
    rectangles' vertices (w = u a₁ + j v b₁, |Re(w L)| ≤ a₁|Re L| + b₁|Im L|, likewise Im and
    w₂ λ_c), the others in modulus with |β| ≥ ``g`` wherever a zero can lie. A motion along a
    rectangle's long side (tall thin rectangles) then enlarges the short side little, where
    the isotropic bound ρ/g enlarges both sides alike; the caller takes the smaller of the two.

    Returns
    -------
    grow_a, grow_b : ndarray
        Enlargements of the real and imaginary half-widths (∞ where β_c = 0 or g = 0).
    """
    centre, a1, b1 = first
    c2, a2, b2 = second
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        beta_c = y_b + y_det * centre
        lam = (s_b + s_det * centre) / beta_c
        K = s_det * beta_c - (s_b + s_det * centre) * y_det
        L = (c2 * K + s_a * y_b) / beta_c**2
        # At the centres: M = μ_c + c₂ λ_c; Z λ_c and w L over the vertices.
        M = s_a * centre / beta_c + c2 * lam
        w1, w2 = np.hypot(a1, b1), np.hypot(a2, b2)
        rest_terms = (
            rest / g + w2 * w1 * np.abs(K) / (g * np.abs(beta_c)) + w1 * w1 * np.abs(y_det * L) / g
        )
        # w₂ λ_c and w L at the vertices of the second and the first rectangle.
        vert_a, vert_b = _vertex_components(a2, b2, lam)
        lin_a, lin_b = _vertex_components(a1, b1, L)
        grow_a = np.abs(M.real) + vert_a + lin_a + rest_terms
        grow_b = np.abs(M.imag) + vert_b + lin_b + rest_terms
    bad = ~np.isfinite(grow_a) | ~np.isfinite(grow_b) | (g <= 0)
    return np.where(bad, np.inf, grow_a), np.where(bad, np.inf, grow_b)


@dataclass(frozen=True)
class CertifiedSearch:
    """Outcome of :func:`certified_minimum` per two-port (arrays of shape (P,)).

    Attributes
    ----------
    upper : ndarray
        Smallest κ with a verified zero found (or the starting bound).
    frequency : ndarray
        Where ``upper`` was found (rad/s; NaN when the starting bound was not improved).
    lower : ndarray
        (1 − gap)·upper: no zero exists below it at any frequency of [grid[0], ∞) (where
        ``certified``).
    certified : ndarray of bool
        Every interval of [grid[0], ∞) was excluded at ``lower``.
    intervals : ndarray of int
        Number of intervals examined per two-port (a measure of the work).
    """

    upper: NDArray
    lower: NDArray
    frequency: NDArray
    certified: NDArray
    intervals: NDArray

    def __post_init__(self) -> None:
        freeze_arrays(self)


def certified_minimum(
    form: ModalForm,
    grid: NDArray,
    start: NDArray,
    evaluate: object,
    operator: UncertainImpedance,
    environment: UncertainImpedance,
    tol: float | NDArray,
    stop_below: float | None = None,
    widen: bool = True,
    origin: NDArray | None = None,
    known: NDArray | None = None,
) -> CertifiedSearch:
    """Branch and bound on frequency intervals until no zero can lie below (1 − tol)·upper.

    Parameters
    ----------
    form : ModalForm
        Modal forms of the P two-ports.
    grid : ndarray, shape (n_omega,)
        Sorted positive frequencies already evaluated exactly (rad/s); their intervals and the
        tail [grid[-1], ∞) are the first intervals: the search covers [grid[0], ∞).
    start : ndarray, shape (P,)
        Upper bound of the margin so far (from the grid, s = 0, ∞ and the mass cap).
    evaluate : callable
        ``evaluate(p, omega, best) -> (lo, hi)``: exact brackets of κ(ω) at frequencies
        ``omega`` of two-ports ``p``, pruned against the running minima ``best``.
    operator, environment : UncertainImpedance
    tol : float or ndarray, shape (P,)
        Relative gap between the certified threshold and ``upper``. Where κ(ω) stays within
        the gap of the threshold over a whole band (a margin pinned at the mass cap), the
        intervals multiply; past :data:`INTERVAL_BUDGET` open intervals a two-port's gap is
        widened tenfold (up to :data:`MAX_GAP`), which keeps the bound rigorous, only wider.
    widen : bool
        Widen the gap of two-ports whose intervals multiply (see ``tol``); a classification
        at a fixed threshold does not.
    stop_below : float, optional
        Stop searching a two-port once ``upper`` falls below this value (a classification
        needs no more); its ``certified`` is then False.
    origin : ndarray, shape (P,), optional
        Where each two-port's search starts (rad/s, below ``grid[-1]``): its first intervals
        are [origin, the next grid point] and the grid's intervals above it; the search then
        covers [origin, ∞). By default every two-port starts at ``grid[0]``.
    known : ndarray, optional
        Sorted frequencies where κ(ω) is already known not to lie below ``start`` by more than
        the bisection tolerance of ``evaluate`` (the points of a grid search that produced
        ``start``): a midpoint that falls on one (to 10⁻¹²) is not evaluated again. Skipping
        an evaluation never affects what is certified, only how fast ``upper`` falls.
    """
    P = start.size
    upper = np.asarray(start, dtype=float).copy()
    where = np.full(P, np.nan)
    unresolved = np.zeros(P, dtype=bool)
    count = np.zeros(P, dtype=int)
    gap = np.broadcast_to(np.asarray(tol, dtype=float), (P,)).copy()
    origin = np.full(P, grid[0]) if origin is None else np.asarray(origin, dtype=float)
    # Level 0: the grid's intervals above each origin (one shared computation), and the
    # partial intervals [origin, first grid point above it].
    on_grid = grid[:-1][None, :] >= origin[:, None] * (1.0 - 1e-12)
    lo, hi = np.tile(grid[:-1], P)[on_grid.ravel()], np.tile(grid[1:], P)[on_grid.ravel()]
    p = np.repeat(np.arange(P), grid.size - 1)[on_grid.ravel()]
    nxt = np.searchsorted(grid, origin * (1.0 + 1e-12), side="right")
    partial = np.flatnonzero(~np.isin(origin, grid) & (nxt < grid.size))
    first_lo, first_hi, first_p = origin[partial], grid[nxt[partial]], partial
    tail_p = np.arange(P)
    tail_lo = np.full(P, grid[-1])
    for level in range(MAX_LEVELS):
        if not (lo.size or tail_p.size):
            break
        if stop_below is not None:
            done = upper < stop_below
            unresolved |= done
            lo, hi, p = lo[~done[p]], hi[~done[p]], p[~done[p]]
            tail_lo, tail_p = tail_lo[~done[tail_p]], tail_p[~done[tail_p]]
        np.add.at(count, p, 1)
        np.add.at(count, tail_p, 1)
        open_count = np.bincount(p, minlength=P) + np.bincount(tail_p, minlength=P)
        if widen:
            gap = np.where(open_count > max(INTERVAL_BUDGET, grid.size), gap * 10.0, gap)
        over = gap > MAX_GAP
        unresolved |= over
        lo, hi, p = lo[~over[p]], hi[~over[p]], p[~over[p]]
        tail_lo, tail_p = tail_lo[~over[tail_p]], tail_p[~over[tail_p]]
        threshold = upper * (1.0 - gap)
        if level == 0:
            excluded_grid = _excluded_grid(form, grid, threshold, operator, environment)
            keep = ~excluded_grid[p, np.searchsorted(grid, lo)]
            lo, hi, p = lo[keep], hi[keep], p[keep]
            alive = ~over[first_p]
            if stop_below is not None:
                alive &= upper[first_p] >= stop_below
            f_lo, f_hi, f_p = first_lo[alive], first_hi[alive], first_p[alive]
            k = ~_excluded_intervals(form, f_lo, f_hi, f_p, threshold, operator, environment)
            lo, hi, p = (np.concatenate([a[k], b]) for a, b in ((f_lo, lo), (f_hi, hi), (f_p, p)))
        else:
            keep = ~_excluded_intervals(form, lo, hi, p, threshold, operator, environment)
            lo, hi, p = lo[keep], hi[keep], p[keep]
        keep_t = ~_excluded_tail(form, tail_lo, tail_p, threshold, operator, environment)
        tail_lo, tail_p = tail_lo[keep_t], tail_p[keep_t]
        narrow = hi <= lo * (1.0 + MIN_RELATIVE_WIDTH)
        unresolved[p[narrow]] = True
        lo, hi, p = lo[~narrow], hi[~narrow], p[~narrow]
        # Split: regular intervals at the geometric mean, the tail at 4Ω.
        mid = np.sqrt(lo * hi)
        new_tail = 4.0 * tail_lo
        points = np.concatenate([mid, new_tail])
        owner = np.concatenate([p, tail_p])
        if known is not None:
            fresh = ~_on_grid(points, known)
            points, owner = points[fresh], owner[fresh]
        if points.size:
            _, k_hi = evaluate(owner, points, upper)
            k_hi = np.where(np.isfinite(k_hi), k_hi, np.inf)
            best = np.full(P, np.inf)
            np.minimum.at(best, owner, k_hi)
            hit = (k_hi == best[owner]) & (k_hi < upper[owner])
            where[owner[hit]] = points[hit]
            upper = np.minimum(upper, best)
        lo, hi, p = (
            np.concatenate([lo, mid, tail_lo]),
            np.concatenate([mid, hi, new_tail]),
            np.concatenate([p, p, tail_p]),
        )
        tail_lo = new_tail
    else:
        unresolved[p] = True
        unresolved[tail_p] = True
    return CertifiedSearch(
        upper=upper,
        lower=upper * (1.0 - np.minimum(gap, MAX_GAP)),
        frequency=where,
        certified=~unresolved,
        intervals=count,
    )


def _on_grid(points: NDArray, grid: NDArray) -> NDArray:
    """Whether each point equals a frequency of the sorted ``grid`` to 10⁻¹² relative."""
    if not grid.size:
        return np.zeros(points.shape, dtype=bool)
    i = np.clip(np.searchsorted(grid, points), 1, max(grid.size - 1, 1))
    near = np.minimum(np.abs(points - grid[i - 1]), np.abs(points - grid[i % grid.size]))
    return near <= 1e-12 * points


def _excluded_grid(
    form: ModalForm,
    grid: NDArray,
    threshold: NDArray,
    operator: UncertainImpedance,
    environment: UncertainImpedance,
) -> NDArray:
    """Exclusion of every grid interval of every two-port, shape (P, n_omega − 1)."""
    P, n = form.size, grid.size - 1
    out = np.zeros((P, n), dtype=bool)
    rows = max(1, BLOCK // n)
    for start in range(0, P, rows):
        sl = slice(start, start + rows)
        sub = form.subset(np.arange(P)[sl])
        bound = sub.grid_interval(grid[:-1], grid[1:])
        k = sub.size
        kappa = np.repeat(threshold[sl], n)
        lo, hi = np.tile(grid[:-1], k), np.tile(grid[1:], k)
        ro = hull_rectangle(operator, kappa, lo, hi)
        re = hull_rectangle(environment, kappa, lo, hi)
        out[sl] = excluded(bound, ro, re).reshape(k, n)
    return out


def _excluded_intervals(
    form: ModalForm,
    lo: NDArray,
    hi: NDArray,
    p: NDArray,
    threshold: NDArray,
    operator: UncertainImpedance,
    environment: UncertainImpedance,
) -> NDArray:
    """Exclusion of intervals [lo, hi] of two-ports p at their thresholds, shape (n,)."""
    out = np.zeros(lo.size, dtype=bool)
    for start in range(0, lo.size, BLOCK):
        sl = slice(start, start + BLOCK)
        kappa = threshold[p[sl]]
        bound = form.interval(lo[sl], hi[sl], p[sl])
        ro = hull_rectangle(operator, kappa, lo[sl], hi[sl])
        re = hull_rectangle(environment, kappa, lo[sl], hi[sl])
        out[sl] = excluded(bound, ro, re)
    return out


def _excluded_tail(
    form: ModalForm,
    lo: NDArray,
    p: NDArray,
    threshold: NDArray,
    operator: UncertainImpedance,
    environment: UncertainImpedance,
) -> NDArray:
    """Exclusion of the tails [lo, ∞) of two-ports p in the variables s·Y and Z/s."""
    if not lo.size:
        return np.zeros(0, dtype=bool)
    kappa = threshold[p]
    ro = tail_rectangle(operator, kappa, lo)
    re = tail_rectangle(environment, kappa, lo)
    return excluded(form.tail(lo, p), ro, re)


# -- the search from the band below the grid ---------------------------------------------


#: Starts of the certified search per decade from the grid's first frequency.
START_STEPS = 4
#: Decades below the grid's first frequency where the search may start when the expansion at
#: s = 0 decides only a band below the grid (not further: far below the grid the per-frequency
#: test of a two-port with a pole at 0 loses the digits of det Y; docs/robust.md).
START_DECADES_BELOW = 1


#: Density of the first intervals of the certified search (per decade, within a factor √2):
#: bisection refines them where needed, and wide intervals far from the critical frequency
#: cost less.
SEED_DENSITY = 6.25


def seed_intervals(omega: NDArray) -> NDArray:
    """Ends of the first intervals: every stride-th frequency of the grid and its last, the
    stride the power of two nearest (in ratio) to the grid's mean density over
    :data:`SEED_DENSITY` (8 on the extended grid of 50 per decade). On a logarithmic grid the
    midpoints of the first levels of bisection are then grid frequencies, where the grid
    search has already bounded κ."""
    decades = np.log10(omega[-1] / omega[0]) if omega.size > 1 else 0.0
    ratio = (omega.size - 1) / decades / SEED_DENSITY if decades > 0 else 1.0
    stride = 2 ** int(np.round(np.log2(ratio))) if ratio >= 1 else 1
    keep = np.arange(0, omega.size, stride)
    if keep[-1] != omega.size - 1:
        keep = np.append(keep, omega.size - 1)
    return omega[keep]


def search_above_low_band(
    form: ModalForm | FactoredModalForm,
    omega: NDArray,
    low: NDArray,
    start: NDArray,
    evaluate: Callable[..., tuple[NDArray, NDArray]],
    operator: UncertainImpedance,
    environment: UncertainImpedance,
    *,
    gap: float | NDArray,
    **options: object,
) -> tuple[CertifiedSearch, NDArray]:
    """:func:`certified_minimum` over [ω_s, ∞), the band (0, ω_L] decided at s = 0.

    f has no zero on jω, 0 < ω ≤ ω_L (``low``, from :meth:`ZeroEnd.band` at the search's
    first threshold, valid for every lower one), so the interval search starts at ω_s: the
    grid's first frequency times the largest power of 10^{1/START_STEPS} (positive or, down
    to :data:`START_DECADES_BELOW` decades, negative) that keeps ω_s ≤ ω_L, each two-port
    searched from its own start. Where ω_L = 0 the search starts at the grid's first
    frequency and the band below it is not covered.

    Parameters
    ----------
    form : ModalForm or FactoredModalForm
        The modal form of the P two-ports searched.
    omega : ndarray
        The grid the search starts from (rad/s).
    low, start : ndarray, shape (P,)
        ω_L (rad/s) and the starting upper bounds.
    evaluate : callable
        ``evaluate(form, p, omega, best)``, the exact brackets of :func:`certified_minimum`
        for the two-ports' modal form ``form``.
    operator, environment : UncertainImpedance
        The boxes.
    gap : float or ndarray, shape (P,)
        Relative certification gap (``tol`` of :func:`certified_minimum`).
    **options
        Passed to :func:`certified_minimum`.

    Returns
    -------
    CertifiedSearch
        Per two-port.
    covered : ndarray of bool, shape (P,)
        The band below the search's start is decided (ω_L ≥ ω_s).
    """
    w_start = _search_starts(omega, low)

    def bracket(p: NDArray, points: NDArray, best: NDArray) -> tuple[NDArray, NDArray]:
        return evaluate(form, p, points, best)

    cs = certified_minimum(
        form,
        seed_intervals(omega),
        start,
        bracket,
        operator,
        environment,
        gap,
        origin=w_start,
        **options,
    )
    return cs, low >= w_start


def _search_starts(omega: NDArray, low: NDArray) -> NDArray:
    """ω_s of :func:`search_above_low_band`: the grid's first frequency times the largest power
    of 10^{1/START_STEPS} that keeps ω_s ≤ ω_L (down to START_DECADES_BELOW decades below)."""
    w0 = float(omega[0])
    limit = np.floor(START_STEPS * np.log10(omega[-2] / w0)) if omega.size > 2 else 0.0
    with np.errstate(divide="ignore"):
        steps = np.floor(START_STEPS * np.log10(np.where(low > 0, low, w0) / w0))
    steps = np.clip(steps, -START_STEPS * START_DECADES_BELOW, max(limit, 0.0))
    return w0 * 10.0 ** (steps / START_STEPS)


def certified_margin_search(
    form: ModalForm | FactoredModalForm,
    omega: NDArray,
    low: NDArray,
    start: NDArray,
    operator: UncertainImpedance,
    environment: UncertainImpedance,
    *,
    gap: float | NDArray,
    cap: float,
    tol: float,
    known: NDArray | None = None,
) -> tuple[CertifiedSearch, NDArray]:
    """:func:`search_above_low_band` with the exact κ brackets of
    :func:`~compliant.robust.search.certified_brackets` (mass cap ``cap``, bisection tolerance
    ``tol``) at its midpoints: the certified margin's search.

    A factored modal form (a regulator grid on one robot) is searched by the compiled kernel
    (:func:`compliant.robust.certify_kernel.certified_search`), two-port by two-port; any
    other form by :func:`certified_minimum`. The parameters and returns are those of
    :func:`search_above_low_band`, with ``cap`` and ``tol`` in place of ``evaluate``.
    """
    if not isinstance(form, FactoredModalForm):
        evaluate = partial(
            certified_brackets, operator=operator, environment=environment, cap=cap, tol=tol
        )
        return search_above_low_band(
            form, omega, low, start, evaluate, operator, environment, gap=gap, known=known
        )
    w_start = _search_starts(omega, low)
    grid = seed_intervals(omega)
    P = start.size
    order = max(form.regulator_poles[0].shape[-1], form.regulator_poles[1].shape[-1], 1)
    reg_poles = np.full((2, P, order), -1.0 + 0j)
    reg_res = np.zeros((2, P, order), dtype=complex)
    for j in (0, 1):  # padded with zero residues (terms that add exact zeros)
        r = form.regulator_poles[j].shape[-1]
        reg_poles[j, :, :r] = form.regulator_poles[j]
        reg_res[j, :, :r] = form.regulator_residues[j]
    reg_feed = np.stack([np.asarray(x, dtype=float) for x in form.regulator_feedthrough])
    reg_acc = np.stack([np.asarray(x, dtype=float) for x in form.regulator_accuracy])
    imp = [box_parameters(x) for x in (operator, environment)]
    upper, lower, frequency, certified, count = certified_search(
        np.ascontiguousarray(form.poles, dtype=complex),
        np.ascontiguousarray(form._shared_residues(), dtype=complex),
        np.ascontiguousarray(form.feedthrough, dtype=float).reshape(6),
        float(form.accuracy),
        float(form.minor_accuracy),
        reg_poles,
        reg_res,
        np.ascontiguousarray(reg_feed),
        np.ascontiguousarray(reg_acc),
        *imp,
        np.ascontiguousarray(grid, dtype=float),
        np.asarray(start, dtype=float).copy(),
        np.broadcast_to(np.asarray(gap, dtype=float), (P,)).copy(),
        np.asarray(w_start, dtype=float),
        np.zeros(0) if known is None else np.ascontiguousarray(known, dtype=float),
        float(cap),
        float(tol),
        True,
        INTERVAL_BUDGET,
        MAX_LEVELS,
        MAX_GAP,
        MIN_RELATIVE_WIDTH,
        WIDTH_FLOOR,
        SEARCH_WIDTH_FLOOR,
    )
    cs = CertifiedSearch(
        upper=upper, lower=lower, frequency=frequency, certified=certified, intervals=count
    )
    return cs, low >= w_start
