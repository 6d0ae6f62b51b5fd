"""Robust (complementary) stability margin of a two-port between uncertain impedances.

Seed 000, §2.4 and app. 2.9.2. The margin is the largest scale κ of both parameter boxes
(about their nominal values) for which every operator and environment in the boxes gives a
stable coupled loop; κ ≥ 1 means complementary stable (eq. 2.11). ``docs/robust.md`` gives the
method and its guarantees.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from typing import Literal

import control
import numpy as np
from numpy.typing import ArrayLike, NDArray

from compliant._frequency import DEFAULT_OMEGA, det2, state_space_response
from compliant._validation import frequency_grid, positive_frequencies
from compliant.errors import (
    GridLimitedWarning,
    ParameterError,
    ShapeError,
    UnstableNominalLoopError,
    UnsupportedModelError,
)
from compliant.response import FrequencyResponse
from compliant.robust.certify import (
    CertifiedSearch,
    FactoredModalForm,
    ModalForm,
    certified_minimum,
)
from compliant.robust.exact import Rectangle, zero_witness
from compliant.robust.mu import (
    destabilizing_parameters,
    mu_lower_bound,
    mu_peak_search,
    mu_upper_bound,
)
from compliant.robust.nominal import Multilinear, nominal_loop
from compliant.robust.result import CappedBy, RobustStabilityMargin, Verdict, margin_verdict
from compliant.robust.search import (
    kappa_brackets,
    kappa_search,
    rectangle_sides,
    refine_critical,
    zero_exists,
)
from compliant.twoport.model import AxisTwoPort, ZeroExpansion
from compliant.uncertainty import (
    PARAMETER_NAMES,
    UncertainImpedance,
    lft_matrix,
    require_uncertain_impedance,
)

__all__ = ["DEFAULT_OMEGA", "complementary_stability", "extended_grid", "robust_stability_margin"]

#: Decades searched below and above the requested grid (see :func:`extended_grid`).
EXTENSION_BELOW = 2.0
EXTENSION_ABOVE = 3.0


def _grid(omega: ArrayLike | None) -> NDArray:
    """The analysis grid: positive frequencies, sorted, without repeats."""
    if omega is None:
        return DEFAULT_OMEGA
    return np.unique(positive_frequencies(omega, "the impedances have a pole at s = 0"))


def extended_grid(omega: ArrayLike) -> NDArray:
    """``omega`` with EXTENSION_BELOW decades below and EXTENSION_ABOVE above, at its density.

    Parameters
    ----------
    omega : array_like, shape (n_omega,)
        Positive, increasing frequencies (rad/s).
    """
    w = np.unique(frequency_grid(omega))
    decades = max(np.log10(w[-1] / w[0]), 1.0)
    density = max(w.size / decades, 20.0)
    below = np.logspace(
        np.log10(w[0]) - EXTENSION_BELOW, np.log10(w[0]), int(density * EXTENSION_BELOW) + 1
    )[:-1]
    above = np.logspace(
        np.log10(w[-1]), np.log10(w[-1]) + EXTENSION_ABOVE, int(density * EXTENSION_ABOVE) + 1
    )[1:]
    return np.concatenate([below, w, above])


# -- nominal stability -----------------------------------------------------------------------


#: Relative size of D (against the largest |Y(jω)| on the grid) treated as rounding of D = 0.
D_TOLERANCE = 1e-9


@dataclass(frozen=True)
class _Problem:
    grid_response: Callable[[], NDArray]  # () -> Y on omega, (..., n_omega, 2, 2)
    omega: NDArray
    response_at: object  # callable ω of shape (..., k) -> (..., k, 2, 2), or None
    realization: tuple[NDArray, NDArray, NDArray] | None
    stability_method: str
    rational: bool  # the response is the realization's (no delay): certifiable
    # callable: two-port indices -> their modal form (shared robot part), or None
    modal_form: object = None
    # callable: () -> the two-ports' ZeroExpansion (flat batch), or None
    expansion: object = None

    @cached_property
    def Y(self) -> NDArray:
        """The response on ``omega``, computed when first needed."""
        return self.grid_response()

    @property
    def batch(self) -> tuple[int, ...]:
        """Batch shape of the two-ports (from the realization, without computing Y)."""
        if self.realization is None:
            return self.Y.shape[:-3]
        return np.broadcast_shapes(*(x.shape[:-2] for x in self.realization))


def _lti_realization(sys: control.LTI) -> control.StateSpace:
    """A stable-where-the-model-is realization of a python-control 2x2 system.

    A transfer function is realized entry by entry (each entry's own poles), never through
    a common-denominator realization: for high-order mechanical models the latter can carry
    spurious unstable poles (the entries' polynomials hold coefficients over 100 decades).
    """
    if isinstance(sys, control.StateSpace):
        return sys
    blocks = [[control.ss(sys[i, j]) for j in range(2)] for i in range(2)]
    n = [[b.nstates for b in row] for row in blocks]
    N = sum(map(sum, n))
    A = np.zeros((N, N))
    B = np.zeros((N, 2))
    C = np.zeros((2, N))
    D = np.zeros((2, 2))
    k = 0
    for i in range(2):
        for j in range(2):
            blk, m = blocks[i][j], n[i][j]
            A[k : k + m, k : k + m] = blk.A
            B[k : k + m, j] = blk.B[:, 0]
            C[i, k : k + m] = blk.C[0]
            D[i, j] = blk.D[0, 0]
            k += m
    return control.ss(A, B, C, D)


def _factored_form(
    twoport: AxisTwoPort, axis: int | str, omega: NDArray, index: NDArray
) -> FactoredModalForm:
    """Modal form of the two-ports ``index`` of a TwoPort: one shared robot part, checked."""
    f = twoport.axis_factors(axis)
    H, go, ge = twoport.axis_factor_response(omega, axis)
    flat = lambda x: x.reshape(-1, *x.shape[-2:])[index]  # noqa: E731
    regulators = tuple(tuple(flat(x) for x in r) for r in (f.regulator_o, f.regulator_e))
    responses = tuple(g.reshape(-1, omega.size)[index] for g in (go, ge))
    return FactoredModalForm.from_factors(f.A, f.B, f.C, regulators, omega, H, responses)


def _factored_expansion(twoport: AxisTwoPort, axis: int | str) -> ZeroExpansion:
    """The TwoPort's two-ports about s = 0 from the shared robot part and the regulators."""
    f = twoport.axis_factors(axis)
    flat = lambda x: x.reshape(-1, *x.shape[-2:])  # noqa: E731
    regulators = tuple(tuple(flat(x) for x in r) for r in (f.regulator_o, f.regulator_e))
    return ZeroExpansion.from_factors(f.A, f.B, f.C, regulators)


def _expansion(prob: _Problem) -> ZeroExpansion | None:
    return prob.expansion() if prob.expansion is not None else None


def _modal_form(prob: _Problem, index: NDArray, omega: NDArray) -> ModalForm | FactoredModalForm:
    """Modal form of the two-ports ``index`` (flat batch indices) of the problem."""
    if prob.modal_form is not None:
        return prob.modal_form(index)
    batch = prob.Y.shape[:-3]
    n = int(np.prod(batch))
    A, B, C = (
        np.broadcast_to(x, (*batch, *x.shape[-2:])).reshape(n, *x.shape[-2:])[index]
        for x in prob.realization
    )
    return ModalForm.from_realization(A, B, C, omega, prob.Y.reshape(n, omega.size, 2, 2)[index])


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


def _seed_intervals(omega: NDArray) -> NDArray:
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


def _certified_search(
    prob: _Problem,
    index: NDArray,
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
    index : ndarray of int, shape (P,)
        Flat batch indices of the two-ports searched.
    low, start : ndarray, shape (P,)
        ω_L (rad/s) and the starting upper bounds.
    evaluate : callable
        ``evaluate(form, p, omega, best)``, the exact brackets of :func:`certified_minimum`
        for the two-ports' modal form ``form``.
    gap : float or ndarray, shape (P,)
        Relative certification gap (``tol`` of :func:`certified_minimum`).
    **options
        Passed to :func:`certified_minimum`.

    Returns
    -------
    CertifiedSearch
        Per two-port of ``index``.
    covered : ndarray of bool, shape (P,)
        The band below the search's start is decided (ω_L ≥ ω_s).
    """
    w0 = float(omega[0])
    limit = np.floor(START_STEPS * np.log10(omega[-2] / w0)) if omega.size > 2 else 0.0
    with np.errstate(divide="ignore"):
        steps = np.floor(START_STEPS * np.log10(np.where(low > 0, low, w0) / w0))
    steps = np.clip(steps, -START_STEPS * START_DECADES_BELOW, max(limit, 0.0))
    w_start = w0 * 10.0 ** (steps / START_STEPS)
    form = _modal_form(prob, index, omega)

    def bracket(p: NDArray, points: NDArray, best: NDArray) -> tuple[NDArray, NDArray]:
        return evaluate(form, p, points, best)

    cs = certified_minimum(
        form,
        _seed_intervals(omega),
        start,
        bracket,
        operator,
        environment,
        gap,
        origin=w_start,
        **options,
    )
    return cs, low >= w_start


def _problem(twoport: object, omega: NDArray, axis: int | str | None) -> _Problem:
    if isinstance(twoport, AxisTwoPort):
        if axis is None:
            raise ParameterError(
                "a TwoPort is reduced to one Cartesian axis: pass axis= ('x', 'y', 'z', "
                "'rx', 'ry' or 'rz')"
            )

        def response_at(w: NDArray) -> NDArray:
            return twoport.axis_response_at(w, axis)

        delayed = twoport.delay > 0
        return _Problem(
            lambda: twoport.axis_response(omega, axis),
            omega,
            response_at,
            twoport.axis_realization(axis),
            "pade" if delayed else "poles",
            not delayed,
            lambda index: _factored_form(twoport, axis, omega, index),
            lambda: _factored_expansion(twoport, axis),
        )
    if isinstance(twoport, control.TransferFunction | control.StateSpace):
        if twoport.ninputs != 2 or twoport.noutputs != 2:
            raise ShapeError(f"the two-port must be 2x2, got {twoport.noutputs}x{twoport.ninputs}")
        if not twoport.isctime():
            raise UnsupportedModelError("the two-port must be a continuous-time system")
        sys = _lti_realization(twoport)
        A, B, C, D = (np.asarray(x, dtype=float) for x in (sys.A, sys.B, sys.C, sys.D))
        Y = state_space_response(A, B, C, omega)
        size = float(np.abs(Y).max(initial=0.0))
        if np.abs(D).max(initial=0.0) > D_TOLERANCE * size:
            raise UnsupportedModelError(
                f"the two-port must be strictly proper: |D| = {np.abs(D).max():.3g} exceeds "
                f"{D_TOLERANCE:g} x max|Y(jω)| = {D_TOLERANCE * size:.3g} (a mechanical "
                "admittance with mass has D = 0)"
            )

        def response_at(w: NDArray) -> NDArray:
            return state_space_response(A, B, C, w.ravel()).reshape(*w.shape, 2, 2)

        return _Problem(lambda: Y, omega, response_at, (A, B, C), "poles", True)
    raise ParameterError(
        "twoport must be a TwoPort, a python-control 2x2 StateSpace or TransferFunction, a "
        f"FrequencyResponse or FrequencyResponseData; got {type(twoport).__name__}"
    )


def _frequency_response(twoport: object, omega: NDArray | None) -> FrequencyResponse | None:
    """The input as a validated FrequencyResponse, or None for a model."""
    if isinstance(twoport, FrequencyResponse):
        fr = twoport
    elif isinstance(twoport, control.FrequencyResponseData):
        fr = FrequencyResponse.from_frd(twoport)
    elif isinstance(twoport, np.ndarray | list | tuple):
        if omega is None:
            raise ParameterError("a response given as an array needs its omega")
        fr = FrequencyResponse(np.asarray(omega, dtype=float), np.asarray(twoport))
    else:
        return None
    if fr.shape != (2, 2):
        raise ShapeError(f"the two-port response must be 2x2 per frequency, got {fr.shape}")
    if omega is not None and not (
        np.shape(omega) == fr.omega.shape and np.allclose(omega, fr.omega, rtol=1e-12)
    ):
        raise ShapeError("omega does not match the frequencies of the response given")
    return fr


def _parameters(z: NDArray, omega: NDArray, imp: UncertainImpedance) -> dict[str, NDArray]:
    """Split Z(jω) into (m, c, k) with the same normalized deviation for m and k."""
    (mn, _, kn), (md, _, kd) = imp.nominal, imp.deviation
    with np.errstate(invalid="ignore", divide="ignore"):
        width = md * omega + kd / omega
        t = np.where(width > 0, (z.imag - (mn * omega - kn / omega)) / width, 0.0)
    return {"m": mn + t * md, "c": z.real, "k": kn - t * kd}


def _capped(x: NDArray) -> CappedBy | NDArray:
    """``capped_by``: a :class:`CappedBy` for one two-port, an array of its values for a batch."""
    return CappedBy(str(x)) if np.ndim(x) == 0 else np.asarray(x, dtype=str)


def _scalar(x: NDArray) -> float | NDArray:
    x = np.asarray(x)
    return x.item() if x.ndim == 0 else x


def _mu_method(
    prob: _Problem,
    w: NDArray,
    stable: NDArray,
    operator: UncertainImpedance,
    environment: UncertainImpedance,
    complexify: float,
) -> dict:
    """The μ path (:mod:`compliant.robust.mu`), independent of the exact zero test.

    Per two-port: μ_upper (ab13md) and a verified μ_lower on the grid, their peaks refined
    between grid points for a model (:func:`mu_peak_search`); for a frequency response, the
    grid only. Bounds per grid frequency, margin bounds 1/peak, the frequency of the upper
    peak and the physical parameters of the verified destabilizing Δ.
    """
    batch = prob.Y.shape[:-3]
    n_pt = int(np.prod(batch))
    Yflat = prob.Y.reshape(n_pt, w.size, 2, 2)
    out = {
        "lower": np.zeros(n_pt),
        "upper": np.full(n_pt, np.inf),
        "frequency": np.full(n_pt, np.nan),
        "mu_upper": np.zeros((n_pt, w.size)),
        "mu_lower": np.zeros((n_pt, w.size)),
        "destabilizing": {name: np.full(n_pt, np.nan) for name in PARAMETER_NAMES},
    }
    for i in np.flatnonzero(np.broadcast_to(stable, batch).ravel()):
        if prob.response_at is not None:

            def lft(x: NDArray, i: int = i) -> NDArray:
                grid = np.broadcast_to(x, (*batch, x.size)) if batch else x
                Yx = prob.response_at(np.ascontiguousarray(grid))
                Yx = Yx.reshape(n_pt, x.size, 2, 2)[i]
                return lft_matrix(Yx, operator, environment, x)

            res = mu_peak_search(lft, w, complexify=complexify)
            on = res.on_grid
            out["mu_upper"][i] = res.mu_upper[on]
            out["mu_lower"][i] = res.mu_lower[on]
            peak_up, peak_low = res.peak_upper, res.peak_lower
            w_peak, delta = res.peak_lower_frequency, res.peak_delta
        else:
            M = lft_matrix(Yflat[i], operator, environment, w)
            up = mu_upper_bound(M, complexify)
            low = mu_lower_bound(M)
            out["mu_upper"][i], out["mu_lower"][i] = up, low.mu_lower
            j = int(np.argmax(low.mu_lower))
            peak_up, peak_low = float(up.max()), float(low.mu_lower[j])
            w_peak, delta = float(w[j]), low.delta[j]
        out["lower"][i] = 1.0 / peak_up if peak_up > 0 else np.inf
        if peak_low > 0:
            out["upper"][i] = 1.0 / peak_low
            out["frequency"][i] = w_peak
            values = destabilizing_parameters(np.real(delta), operator, environment)
            for name in PARAMETER_NAMES:
                out["destabilizing"][name][i] = values[name]
    skip = ("mu_upper", "mu_lower", "destabilizing")
    shaped = {k: v.reshape(batch) for k, v in out.items() if k not in skip}
    shaped["destabilizing"] = {k: v.reshape(batch) for k, v in out["destabilizing"].items()}
    shaped["mu_upper"] = out["mu_upper"].reshape(*batch, w.size)
    shaped["mu_lower"] = out["mu_lower"].reshape(*batch, w.size)
    return shaped


def _infinite_frequency(
    realization: tuple, operator: UncertainImpedance, environment: UncertainImpedance, batch: tuple
) -> NDArray:
    """Smallest κ at which a root escapes through s = ∞ (∞ if none below the masses' cap).

    As s → ∞, Y ≈ C B/s and Z ≈ m s, so f → det(I + C B diag(m_o, m_e)), real and bilinear
    in the two masses; it vanishes inside the κ-box first on a vertex ray, along which it
    is quadratic in κ (as in :func:`_zero_frequency`). A sign change there changes the loop's
    degree: roots pass through infinity without crossing the finite jω axis.
    """
    _, B, C = realization
    CB = np.broadcast_to(C @ B, (*batch, 2, 2))
    linear_o = np.zeros((*batch, 3))
    linear_e = np.zeros((*batch, 3))
    bilinear = np.zeros((*batch, 3, 3))
    linear_o[..., 2] = CB[..., 0, 0]
    linear_e[..., 2] = CB[..., 1, 1]
    bilinear[..., 2, 2] = det2(CB)
    limit = Multilinear(np.ones(batch), linear_o, linear_e, bilinear)
    return limit.first_zero(operator, environment)


def _limit(
    upper: NDArray, w_star: NDArray, kappa0: NDArray, kappa_inf: NDArray, cap: float
) -> tuple[NDArray, NDArray]:
    """What bounds the margin (``capped_by``) and the critical frequency that goes with it.

    A destabilizing pair at ``upper`` found at ``w_star`` (""), a real pole through s = 0
    (ω = 0), roots through s = ∞ (ω = ∞) or the mass cap (ω NaN), whichever is smallest.
    """
    capped = np.where(
        np.minimum(kappa0, kappa_inf) < np.minimum(upper, cap),
        np.where(kappa0 <= kappa_inf, CappedBy.ZERO_FREQUENCY, CappedBy.INFINITE_FREQUENCY),
        np.where(upper >= cap, CappedBy.MASS, CappedBy.CROSSING),
    )
    w_crit = np.where(
        capped == CappedBy.CROSSING,
        w_star,
        np.where(
            capped == CappedBy.ZERO_FREQUENCY,
            0.0,
            np.where(capped == CappedBy.MASS, np.nan, np.inf),
        ),
    )
    return capped, w_crit


def _check_impedance(name: str, value: object, axis: int | str | None) -> UncertainImpedance:
    """The impedance box, refused if its kind does not match the axis's motion."""
    value = require_uncertain_impedance(name, value)
    rotational = axis in ("rx", "ry", "rz", 3, 4, 5)
    if axis is not None and rotational != (value.motion == "rotational"):
        wanted = "rotational" if rotational else "translational"
        raise ParameterError(
            f"{name} is a {value.motion} impedance box but axis {axis!r} is {wanted}: give "
            f"{wanted} ranges (UncertainImpedance(..., motion={wanted!r}))"
        )
    return value


SEARCHES = ("certified", "refined", "grid")
#: Relative certification gap of a margin equal to the mass cap (see robust_stability_margin).
CAP_GAP = 1e-3


def robust_stability_margin(
    twoport: AxisTwoPort
    | control.LTI
    | FrequencyResponse
    | control.FrequencyResponseData
    | ArrayLike,
    operator: UncertainImpedance,
    environment: UncertainImpedance,
    omega: ArrayLike | None = None,
    method: Literal["exact", "mu"] = "exact",
    *,
    axis: int | str | None = None,
    nominal_stable: bool | ArrayLike | None = None,
    complexify: float = 0.0,
    tol: float = 1e-6,
    search: Literal["certified", "refined", "grid"] = "certified",
    extend: bool = True,
) -> RobustStabilityMargin:
    """Robust stability margin of a per-axis two-port against two uncertain impedances.

    Parameters
    ----------
    twoport : TwoPort (or any AxisTwoPort), python-control 2x2 LTI, FrequencyResponse or
        FrequencyResponseData
        The per-axis two-port (eq. 2.3). A :class:`TwoPort` (with ``axis``) may hold a whole
        regulator grid. A transfer function is realized entry by entry. A frequency
        response (also an array of shape (..., n_omega, 2, 2) with its ``omega``) needs
        ``nominal_stable`` and gives a verdict on its grid only.
    operator, environment : UncertainImpedance
        The uncertain impedances (eqs. 2.7–2.8).
    omega : array_like, optional
        Frequency grid (rad/s), positive: where per-frequency curves are reported and the
        search starts; the seed's 200 points in [1e-2, 1e2] by default.
    method : {"exact", "mu"}
        "exact": zero exclusion on the rectangles' Möbius images (docs/robust.md). "mu": the
        mixed-μ upper bound of slycot ``ab13md`` (a lower bound on the margin) with a μ lower
        bound from a verified destabilizing Δ per frequency.
    axis : int or str
        Cartesian axis of a :class:`TwoPort` ("x", "y", "z", "rx", "ry", "rz"); required for
        a TwoPort. Rotational axes need rotational impedance boxes.
    nominal_stable : bool or array_like, optional
        Required with a frequency-response input: the caller's statement that the nominal
        loop is stable.
    complexify : float
        μ method: relative complex uncertainty added to each real parameter (the seed uses
        0.05), making the bound continuous in ω at the price of conservatism.
    tol : float
        Relative width of the margin's bracket, (upper − lower)/upper.
    search : {"certified", "refined", "grid"}
        "certified" (default, models without delay): the margin is decided over all
        frequencies in [ε, ∞) by the certified interval search (:mod:`compliant.robust.certify`),
        independent of the grid. "refined": the grid plus a zoom on its minimum. "grid": the
        grid only, as the seed does. The last two, and any frequency-response input or
        delayed model, give ``grid_limited=True`` and a :class:`GridLimitedWarning`.
    extend : bool
        Extend the grid EXTENSION_BELOW decades below and EXTENSION_ABOVE above
        (:func:`extended_grid`) for a model; ``False`` analyses the given grid only.

    Returns
    -------
    RobustStabilityMargin

    Raises
    ------
    UnstableNominalLoopError
        If the nominal loop is unstable (for a grid, if every point is).
    ParameterError
        On an unknown method or search, a bad tolerance, an impedance of the wrong kind.
    ShapeError
        On malformed arrays, or if the fixed modes at s = 0 cannot be identified
        (:func:`nominal_stability`).
    UnsupportedModelError
        For a model that is not continuous-time and strictly proper, or with a non-zero pole
        too close to s = 0 to separate from the integrators (:class:`ZeroExpansion`).

    Warns
    -----
    GridLimitedWarning
        For a grid-limited search, and for points the certified search did not close.
    """
    if method not in ("exact", "mu"):
        raise ParameterError(f"method must be 'exact' or 'mu', got {method!r}")
    if search not in SEARCHES:
        raise ParameterError(f"search must be one of {SEARCHES}, got {search!r}")
    if not (isinstance(tol, float | int) and np.isfinite(tol) and 0 < tol < 0.1):
        raise ParameterError(f"tol must lie in (0, 0.1), got {tol!r}")
    axis_used = axis if isinstance(twoport, AxisTwoPort) else None
    operator = _check_impedance("operator", operator, axis_used)
    environment = _check_impedance("environment", environment, axis_used)
    fr = _frequency_response(twoport, omega)
    notes: list[str] = []
    if fr is not None:
        w = fr.omega
        if nominal_stable is None:
            raise ParameterError(
                "a frequency-response input needs nominal_stable: the margin is "
                "meaningless without a stable nominal loop"
            )
        prob = _Problem(lambda: fr.data, w, None, None, "stated", False)
        stable = np.broadcast_to(np.asarray(nominal_stable, dtype=bool), fr.batch_shape)
        notes.append(
            "a frequency response cannot be searched between or beyond its grid, nor at s = 0"
        )
    else:
        w = _grid(omega)
        if extend:
            w = extended_grid(w)
        if nominal_stable is not None:
            raise ParameterError("nominal_stable is decided from the model; do not state it")
        prob = _problem(twoport, w, axis)
        stable, _, zero_end = nominal_loop(
            prob.realization, operator, environment, _expansion(prob)
        )
    if method == "mu":
        search = "grid"
    elif search == "certified" and not prob.rational:
        search = "refined" if prob.response_at is not None else "grid"
        if prob.realization is not None:
            notes.append(
                "the loop's delay makes the model non-rational: the certified search is not "
                "applied (a Padé model would be certified instead of the loop); searched "
                "on the grid with refinement"
            )
    batch = prob.Y.shape[:-3]
    stable = np.broadcast_to(stable, batch)
    if not np.any(stable):
        raise UnstableNominalLoopError(
            "the nominal loop is unstable: no zero crossing can bound a margin "
            f"(nominal stability from {prob.stability_method})"
        )
    cap = min(operator.mass_limit, environment.mass_limit)
    cap = cap if np.isfinite(cap) else 1e6
    n_pt = int(np.prod(batch))
    tol_b = tol / 4.0  # bisection at points, inside the certification gap
    prune = method == "exact" and batch != ()
    lo, hi = kappa_search(prob.Y, w, operator, environment, cap, tol_b, prune)
    hi_f = np.where(np.isnan(hi), np.inf, hi)
    k_idx = np.argmin(hi_f, axis=-1)
    upper = np.take_along_axis(hi_f, k_idx[..., None], axis=-1)[..., 0]
    lower = np.min(lo, axis=-1)
    w_star = w[k_idx]
    kappa0 = np.full(batch, np.inf)
    kappa_inf = np.full(batch, np.inf)
    if prob.realization is not None:
        kappa0 = zero_end.kappa(operator, environment)
        kappa_inf = _infinite_frequency(prob.realization, operator, environment, batch)
    ends = np.minimum(np.minimum(kappa0, kappa_inf), cap)
    certified = np.zeros(batch, dtype=bool)
    certified_lower = np.zeros(batch)
    band_closed = np.zeros(batch, dtype=bool)
    covered_low = False
    if search == "certified":
        # Nominally stable two-ports only: an unstable one has no margin to certify.
        idx = np.flatnonzero(stable.ravel())
        start = np.minimum(upper, ends).ravel()[idx]
        # A margin pinned at the mass cap is certified to CAP_GAP below it: κ(ω) can stay
        # within rounding of the cap over whole bands, where a tighter gap costs without end.
        gap = np.where(start >= cap, max(tol, CAP_GAP), tol)
        threshold = np.zeros(n_pt)
        threshold[idx] = start * (1.0 - gap)
        low = zero_end.band(threshold.reshape(batch), operator, environment).ravel()[idx]

        def evaluate(
            form: ModalForm | FactoredModalForm, owner: NDArray, points: NDArray, best: NDArray
        ) -> tuple[NDArray, NDArray]:
            # The modal form, within its checked accuracy of the model, costs O(N) per point.
            Yq = form.at(owner, points)
            return kappa_brackets(
                Yq, points, owner, best.size, operator, environment, cap, tol_b, True, start=best
            )

        # κ ≥ start·(1 − tol_b) at every grid frequency: the search need not evaluate them.
        cs, covered = _certified_search(
            prob, idx, w, low, start, evaluate, operator, environment, gap=gap, known=w
        )
        covered_low = bool(np.all(covered))
        flat_closed = np.zeros(n_pt, dtype=bool)
        flat_closed[idx] = cs.certified & covered
        band_closed = flat_closed.reshape(batch)
        improved = np.zeros(n_pt, dtype=bool)
        improved[idx] = cs.upper < start
        new_upper = np.full(n_pt, np.inf)
        new_upper[idx] = cs.upper
        new_w = np.full(n_pt, np.nan)
        new_w[idx] = cs.frequency
        improved = improved.reshape(batch)
        upper = np.where(improved, new_upper.reshape(batch), upper)
        w_star = np.where(improved, new_w.reshape(batch), w_star)
        flat_cert = np.zeros(n_pt, dtype=bool)
        flat_cert[idx] = cs.certified
        certified = flat_cert.reshape(batch)
        flat_lower = np.zeros(n_pt)
        flat_lower[idx] = cs.lower
        certified_lower = flat_lower.reshape(batch)
    elif search == "refined" and prob.response_at is not None:
        k_ref, k_ref_low, w_ref, _ = refine_critical(
            prob.response_at, w, hi, operator, environment, cap, tol_b
        )
        found = k_ref < upper
        upper = np.where(found, k_ref, upper)
        lower = np.where(found, np.minimum(lower, k_ref_low), lower)
        w_star = np.where(found, w_ref, w_star)
    capped, w_crit = _limit(upper, w_star, kappa0, kappa_inf, cap)
    upper = np.minimum(upper, ends)
    lower = np.where(certified, certified_lower, np.minimum(lower, ends))
    # Destabilizing parameters at (ω*, κ = upper), from the model's own response there.
    wc = np.where(np.isfinite(w_crit) & (w_crit > 0), w_crit, float(w[0]))
    if prob.response_at is not None:
        Yc = prob.response_at(np.reshape(wc, (*batch, 1))).reshape(*batch, 2, 2)
    else:
        Yc = np.take_along_axis(prob.Y, k_idx[..., None, None, None], axis=-3)[..., 0, :, :]
    det = det2(Yc)
    (co, ao, bo), (ce, ae, be) = operator.rectangle(wc.ravel()), environment.rectangle(wc.ravel())
    shape = np.shape(wc)
    rect = [x.reshape(shape) for x in (co, ao, bo, ce, ae, be)]
    witness, zo, ze = zero_witness(
        Yc[..., 0, 0],
        Yc[..., 1, 1],
        det,
        Rectangle(*rectangle_sides(rect[0], rect[1], rect[2], upper)),
        Rectangle(*rectangle_sides(rect[3], rect[4], rect[5], upper)),
    )
    params = {}
    for port, z, imp in (("o", zo, operator), ("e", ze, environment)):
        for name, value in _parameters(z, wc, imp).items():
            params[f"{name}_{port}"] = np.where(capped == "", value, np.nan)
    per_frequency = hi
    mu_up = mu_low = None
    margin = upper
    if method == "mu":
        mu = _mu_method(prob, w, stable, operator, environment, complexify)
        lower = np.minimum(mu["lower"], ends)
        upper = np.minimum(mu["upper"], ends)
        margin = lower
        capped, w_crit = _limit(mu["upper"], mu["frequency"], kappa0, kappa_inf, cap)
        for name in PARAMETER_NAMES:
            params[name] = np.where(capped == "", mu["destabilizing"][name], np.nan)
        witness = np.ones(batch, dtype=bool)
        mu_up, mu_low = mu["mu_upper"], mu["mu_lower"]
        per_frequency = 1.0 / np.where(mu_up > 0, mu_up, np.nan)
        notes.append(
            "μ bounds on the grid with their peaks refined between grid points; the lower "
            "bound assumes each refined peak unimodal between its grid neighbours"
        )
    grid_limited = search != "certified"
    band = (float(w[0]), float(w[-1]) if grid_limited else np.inf)
    if not grid_limited and covered_low:
        band = (0.0, np.inf)
    elif not grid_limited:
        notes.append(
            f"below {w[0]:.3g} rad/s the s = 0 expansion did not reach the grid at some points: "
            "between them only the real crossing through s = 0 is decided"
        )
    if grid_limited:
        warnings.warn(
            f"the margin was searched on {w.size} frequencies in [{w[0]:.3g}, {w[-1]:.3g}] "
            "rad/s only: a critical frequency between or beyond them can be missed, so the "
            "margin may be optimistic",
            GridLimitedWarning,
            stacklevel=2,
        )
    elif not np.all(certified | ~stable):
        open_points = ~certified & stable
        integrating = np.count_nonzero(open_points & (zero_end.n_zero > 0))
        text = (
            f"the certified search did not close at {np.count_nonzero(open_points)} points "
            "(floating-point resolution reached): their lower bound is the grid's"
            + (
                f"; {integrating} of them have a pole at s = 0 (integral action), where the "
                "interval bounds of compliant.robust.certify (det Y bounded entry by entry; "
                "the modal form of a repeated regulator pole) may not close"
                if integrating
                else ""
            )
        )
        notes.append(text)
        warnings.warn(text, GridLimitedWarning, stacklevel=2)
    unstable = ~stable
    margin = np.where(unstable, 0.0, margin)
    lower = np.where(unstable, 0.0, lower)
    upper = np.where(unstable, 0.0, upper)
    ordered = {name: _scalar(params[name]) for name in PARAMETER_NAMES}
    return RobustStabilityMargin(
        method=method,
        margin=_scalar(margin),
        lower=_scalar(lower),
        upper=_scalar(upper),
        critical_frequency=_scalar(np.where(unstable, np.nan, w_crit)),
        destabilizing=ordered,
        omega=w,
        per_frequency=per_frequency,
        mu_upper=mu_up,
        mu_lower=mu_low,
        nominal_stable=_scalar(stable),
        nominal_stability_method=prob.stability_method,
        capped_by=_capped(np.where(unstable, CappedBy.UNSTABLE_NOMINAL, capped)),
        grid_limited=grid_limited,
        certified=_scalar(certified),
        band=band,
        band_closed=_scalar(band_closed),
        notes=tuple(notes)
        + (
            ()
            if np.all(witness | (capped != "") | ~stable)
            else ("no destabilizing witness found at some points",)
        ),
    )


def complementary_stability(
    twoport: AxisTwoPort | control.LTI,
    operator: UncertainImpedance,
    environment: UncertainImpedance,
    omega: ArrayLike | None = None,
    *,
    axis: int | str | None = None,
    extend: bool = True,
) -> bool | NDArray:
    """Whether the margin is ≥ 1 (eq. 2.11), decided over all frequencies.

    Stable nominal loop, no zero of det(I + Y Z) on the unscaled boxes at any frequency
    ω > 0 — the band (0, ω_L] decided by the expansion at s = 0 (docs/robust.md, "Integrating
    regulators"), every interval above it excluded by the certified interval search at κ = 1
    (the grid only seeds the intervals) — no real pole through s = 0, none through ∞, and no
    mass reaching zero inside the boxes. Points the search cannot close (a margin of exactly 1
    to floating-point resolution, or a low band the expansion does not decide) count as not
    complementary stable.

    Parameters
    ----------
    twoport : TwoPort or python-control 2x2 LTI (without delay)
    operator, environment : UncertainImpedance
    omega : array_like, optional
        Frequencies where the search starts (rad/s); the seed's grid by default.
    axis : int or str
        Cartesian axis of a :class:`TwoPort`; required for a TwoPort.
    extend : bool
        Start from the extended grid, as :func:`robust_stability_margin` does.
    """
    axis_used = axis if isinstance(twoport, AxisTwoPort) else None
    operator = _check_impedance("operator", operator, axis_used)
    environment = _check_impedance("environment", environment, axis_used)
    w = _grid(omega)
    w = extended_grid(w) if extend else w
    prob = _problem(twoport, w, axis)
    if not prob.rational:
        raise UnsupportedModelError(
            "complementary_stability needs a rational model (no delay); use "
            "robust_stability_margin, which states what it could check"
        )
    stable, _, zero_end = nominal_loop(prob.realization, operator, environment, _expansion(prob))
    batch = prob.batch
    kappa0 = zero_end.kappa(operator, environment)
    kappa_inf = _infinite_frequency(prob.realization, operator, environment, batch)
    cap = min(operator.mass_limit, environment.mass_limit)
    stable = np.broadcast_to(stable, batch)
    # Upper bounds in closed form: a real pole through s = 0 or ∞, a mass reaching zero.
    upper = np.minimum(np.minimum(kappa0, kappa_inf), cap).ravel().copy()
    lower = np.zeros(upper.size)
    certified = np.zeros(upper.size, dtype=bool)
    closed = np.zeros(upper.size, dtype=bool)
    todo = np.flatnonzero(stable.ravel() & (upper >= 1.0))
    if todo.size:

        def evaluate(
            form: ModalForm | FactoredModalForm, owner: NDArray, points: NDArray, best: NDArray
        ) -> tuple[NDArray, NDArray]:
            Yq = form.at(owner, points)
            z = zero_exists(
                Yq, operator.rectangle(points), environment.rectangle(points), np.ones(points.size)
            )
            return np.zeros(points.size), np.where(z, 1.0 - 1e-3, np.inf)

        tol = 1e-9
        cs, covered = _certified_search(
            prob,
            todo,
            w,
            zero_end.band(1.0, operator, environment).ravel()[todo],
            np.full(todo.size, 1.0 / (1.0 - tol)),
            evaluate,
            operator,
            environment,
            gap=tol,
            stop_below=1.0,
            widen=False,
        )
        # Where the search at κ = 1 closed without a zero, the margin's certified lower bound
        # is ≥ 1. A two-port the search cannot close (a margin within rounding of 1), or whose
        # band below the search's start is not decided, is not complementary stable: the
        # verdict never errs on the optimistic side.
        lower[todo] = np.where(cs.certified & (cs.upper >= 1.0), 1.0, 0.0)
        upper[todo] = np.minimum(upper[todo], cs.upper)
        certified[todo] = cs.certified
        closed[todo] = covered
    verdict = margin_verdict(
        nominal_stable=stable.ravel(),
        lower=lower,
        upper=upper,
        certified=certified,
        band_closed=closed,
    )
    out = (verdict == Verdict.COMPLEMENTARY_STABLE).reshape(batch)
    return _scalar(out)
