"""Robust (complementary) stability margin of a two-port between uncertain impedances.

Seed 000, §2.4 and app. 2.9.2. The margin is the largest scale κ of both parameter boxes
(about their nominal values) for which every operator and environment in the boxes gives a
stable coupled loop; κ ≥ 1 means complementary stable (eq. 2.11). ``docs/robust.md`` gives the
method and its guarantees.

:func:`robust_stability_margin` is a sequence of named steps: the input as a problem on its
grid with its nominal stability (:mod:`compliant.robust.problem`, :mod:`compliant.robust.nominal`);
the search the input allows; κ(ω) bracketed on the grid and the ends s = 0, s = ∞ in closed form
(:mod:`compliant.robust.search`); the certified search over all frequencies
(:mod:`compliant.robust.certify`) or a zoom on the grid's minimum; what bounds the margin and the
destabilizing pair; the μ bounds for ``method="mu"`` (:mod:`compliant.robust.mu`); the band the
verdict covers. :func:`complementary_stability` runs the certified search at κ = 1 only.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from functools import partial
from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from compliant._frequency import DEFAULT_OMEGA, det2
from compliant.errors import (
    GridLimitedWarning,
    ParameterError,
    UnstableNominalLoopError,
    UnsupportedModelError,
)
from compliant.response import FrequencyResponse
from compliant.robust.certify import certified_margin_search, search_above_low_band
from compliant.robust.exact import Rectangle, zero_witness
from compliant.robust.mu import (
    destabilizing_parameters,
    mu_lower_bound,
    mu_peak_search,
    mu_upper_bound,
)
from compliant.robust.nominal import Multilinear, ZeroEnd, nominal_loop
from compliant.robust.problem import (
    AnalysisProblem,
    analysis_grid,
    expansion_of,
    extended_grid,
    frequency_response_of,
    modal_form_of,
    problem_of,
)
from compliant.robust.result import CappedBy, RobustStabilityMargin, Verdict, margin_verdict
from compliant.robust.search import (
    factored_grid_witness,
    grid_witness,
    kappa_search,
    rectangle_sides,
    refine_critical,
    threshold_brackets,
)
from compliant.robust.winding import nominal_stable as nominal_stable_counted
from compliant.twoport.model import AxisTwoPort
from compliant.uncertainty import (
    PARAMETER_NAMES,
    UncertainImpedance,
    lft_matrix,
    require_uncertain_impedance,
)

if TYPE_CHECKING:
    import control

__all__ = [
    "DEFAULT_OMEGA",
    "complementary_stability",
    "destabilizing_grid_frequency",
    "extended_grid",
    "robust_stability_margin",
]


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
    prob: AnalysisProblem,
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


# -- the steps of robust_stability_margin ---------------------------------------------------


@dataclass
class _Analysis:
    """Step 1's output: the problem, its grid, nominal stability and the loop about s = 0."""

    prob: AnalysisProblem
    omega: NDArray
    stable: NDArray
    zero_end: ZeroEnd | None
    notes: list[str]

    @property
    def batch(self) -> tuple[int, ...]:
        return self.prob.batch


@dataclass
class _Bounds:
    """The margin's bounds as the steps refine them, per two-port (batch shape)."""

    lower: NDArray
    upper: NDArray
    critical: NDArray  # frequency of ``upper`` (rad/s)
    grid_index: NDArray  # grid frequency of the grid's upper bound
    per_frequency: NDArray  # κ(ω) brackets' upper ends on the grid
    kappa0: NDArray  # real pole through s = 0
    kappa_inf: NDArray  # roots through s = ∞
    certified: NDArray
    certified_lower: NDArray
    band_closed: NDArray
    covered_low: bool = False


def _check_options(method: str, search: str, tol: float) -> None:
    if method not in ("exact", "mu"):
        raise ParameterError(f"method must be 'exact' or 'mu', got {method!r}")
    if search not in SEARCHES:
        raise ParameterError(f"search must be one of {SEARCHES}, got {search!r}")
    if not (isinstance(tol, float | int) and np.isfinite(tol) and 0 < tol < 0.1):
        raise ParameterError(f"tol must lie in (0, 0.1), got {tol!r}")


def _analysis(
    twoport: object,
    omega: ArrayLike | None,
    extend: bool,
    axis: int | str | None,
    nominal_stable: bool | ArrayLike | None,
    operator: UncertainImpedance,
    environment: UncertainImpedance,
    counted: bool = False,
) -> _Analysis:
    """Step 1: the two-port on its grid, and whether its nominal loop is stable.

    A frequency response is analysed on its own grid with the caller's statement of nominal
    stability; a model on the (extended) grid, its nominal loop decided from its poles, or
    with ``counted`` (a TwoPort without delay) by the certified count of its closed-loop poles
    in the right half-plane (:func:`~compliant.robust.winding.nominal_stable`; no loop about
    s = 0 is then returned).
    """
    fr = frequency_response_of(twoport, omega)
    if fr is not None:
        if nominal_stable is None:
            raise ParameterError(
                "a frequency-response input needs nominal_stable: the margin is "
                "meaningless without a stable nominal loop"
            )
        prob = AnalysisProblem(lambda: fr.data, fr.omega, None, None, "stated", False)
        stable = np.broadcast_to(np.asarray(nominal_stable, dtype=bool), fr.batch_shape)
        note = "a frequency response cannot be searched between or beyond its grid, nor at s = 0"
        return _Analysis(prob, fr.omega, stable, None, [note])
    w = analysis_grid(omega)
    if extend:
        w = extended_grid(w)
    if nominal_stable is not None:
        raise ParameterError("nominal_stable is decided from the model; do not state it")
    prob = problem_of(twoport, w, axis)
    if counted and prob.modal_form is not None and prob.rational:
        return _Analysis(
            prob, w, nominal_stable_counted(prob, operator, environment, w[-1]), None, []
        )
    stable, _, zero_end = nominal_loop(prob.realization, operator, environment, expansion_of(prob))
    return _Analysis(prob, w, stable, zero_end, [])


def _search_used(method: str, search: str, an: _Analysis) -> str:
    """Step 2: the search the input allows (μ and non-rational models are grid-limited)."""
    if method == "mu":
        return "grid"
    if search == "certified" and not an.prob.rational:
        if an.prob.realization is not None:
            an.notes.append(
                "the loop's delay makes the model non-rational: the certified search is not "
                "applied (a Padé model would be certified instead of the loop); searched "
                "on the grid with refinement"
            )
        return "refined" if an.prob.response_at is not None else "grid"
    return search


def _grid_bounds(
    an: _Analysis,
    operator: UncertainImpedance,
    environment: UncertainImpedance,
    cap: float,
    tol_b: float,
    prune: bool,
) -> _Bounds:
    """Step 3: κ(ω) bracketed on the grid, and the closed-form ends s = 0 and s = ∞."""
    lo, hi = kappa_search(an.prob.Y, an.omega, operator, environment, cap, tol_b, prune)
    hi_f = np.where(np.isnan(hi), np.inf, hi)
    k_idx = np.argmin(hi_f, axis=-1)
    batch = an.batch
    kappa0 = np.full(batch, np.inf)
    kappa_inf = np.full(batch, np.inf)
    if an.prob.realization is not None:
        kappa0 = an.zero_end.kappa(operator, environment)
        kappa_inf = _infinite_frequency(an.prob.realization, operator, environment, batch)
    return _Bounds(
        lower=np.min(lo, axis=-1),
        upper=np.take_along_axis(hi_f, k_idx[..., None], axis=-1)[..., 0],
        critical=an.omega[k_idx],
        grid_index=k_idx,
        per_frequency=hi,
        kappa0=kappa0,
        kappa_inf=kappa_inf,
        certified=np.zeros(batch, dtype=bool),
        certified_lower=np.zeros(batch),
        band_closed=np.zeros(batch, dtype=bool),
    )


def _certify(
    an: _Analysis,
    bounds: _Bounds,
    operator: UncertainImpedance,
    environment: UncertainImpedance,
    cap: float,
    tol: float,
    tol_b: float,
) -> None:
    """Step 4 (certified search): every frequency of [ω_s, ∞) searched by interval bounds from
    the grid's upper bound down, the band (0, ω_s) decided at s = 0; updates ``bounds``."""
    batch, n_pt = an.batch, int(np.prod(an.batch))
    ends = np.minimum(np.minimum(bounds.kappa0, bounds.kappa_inf), cap)
    # Nominally stable two-ports only: an unstable one has no margin to certify.
    idx = np.flatnonzero(np.broadcast_to(an.stable, batch).ravel())
    start = np.minimum(bounds.upper, ends).ravel()[idx]
    # A margin pinned at the mass cap is certified to CAP_GAP below it: κ(ω) can stay within
    # rounding of the cap over whole bands, where a tighter gap costs without end.
    gap = np.where(start >= cap, max(tol, CAP_GAP), tol)
    threshold = np.zeros(n_pt)
    threshold[idx] = start * (1.0 - gap)
    low = an.zero_end.band(threshold.reshape(batch), operator, environment).ravel()[idx]
    # κ ≥ start·(1 − tol_b) at every grid frequency: the search need not evaluate them.
    cs, covered = certified_margin_search(
        modal_form_of(an.prob, idx, an.omega),
        an.omega,
        low,
        start,
        operator,
        environment,
        gap=gap,
        cap=cap,
        tol=tol_b,
        known=an.omega,
    )
    bounds.covered_low = bool(np.all(covered))

    def scatter(values: NDArray, fill: float | bool) -> NDArray:
        out = np.full(n_pt, fill, dtype=np.asarray(values).dtype)
        out[idx] = values
        return out.reshape(batch)

    improved = scatter(cs.upper < start, False)
    bounds.upper = np.where(improved, scatter(cs.upper, np.inf), bounds.upper)
    bounds.critical = np.where(improved, scatter(cs.frequency, np.nan), bounds.critical)
    bounds.certified = scatter(cs.certified, False)
    bounds.certified_lower = scatter(cs.lower, 0.0)
    bounds.band_closed = scatter(cs.certified & covered, False)


def _refine(
    an: _Analysis,
    bounds: _Bounds,
    operator: UncertainImpedance,
    environment: UncertainImpedance,
    cap: float,
    tol_b: float,
) -> None:
    """Step 4 (refined search): a zoom on the grid's minimum; updates ``bounds``."""
    k_ref, k_ref_low, w_ref, _ = refine_critical(
        an.prob.response_at, an.omega, bounds.per_frequency, operator, environment, cap, tol_b
    )
    found = k_ref < bounds.upper
    bounds.upper = np.where(found, k_ref, bounds.upper)
    bounds.lower = np.where(found, np.minimum(bounds.lower, k_ref_low), bounds.lower)
    bounds.critical = np.where(found, w_ref, bounds.critical)


def _destabilizing(
    an: _Analysis,
    bounds: _Bounds,
    upper: NDArray,
    capped: NDArray,
    w_crit: NDArray,
    operator: UncertainImpedance,
    environment: UncertainImpedance,
) -> tuple[dict[str, NDArray], NDArray]:
    """Step 5: the operator and environment at (ω*, κ = upper), from the model's own response
    there; NaN where the margin is capped. Also whether a witness was found at each point."""
    batch = an.batch
    wc = np.where(np.isfinite(w_crit) & (w_crit > 0), w_crit, float(an.omega[0]))
    if an.prob.response_at is not None:
        Yc = an.prob.response_at(np.reshape(wc, (*batch, 1))).reshape(*batch, 2, 2)
    else:
        k_idx = bounds.grid_index
        Yc = np.take_along_axis(an.prob.Y, k_idx[..., None, None, None], axis=-3)[..., 0, :, :]
    (co, ao, bo), (ce, ae, be) = operator.rectangle(wc.ravel()), environment.rectangle(wc.ravel())
    rect = [x.reshape(np.shape(wc)) for x in (co, ao, bo, ce, ae, be)]
    witness, zo, ze = zero_witness(
        Yc[..., 0, 0],
        Yc[..., 1, 1],
        det2(Yc),
        Rectangle(*rectangle_sides(rect[0], rect[1], rect[2], upper)),
        Rectangle(*rectangle_sides(rect[3], rect[4], rect[5], upper)),
    )
    params = {}
    for port, z, imp in (("o", zo, operator), ("e", ze, environment)):
        for name, value in _parameters(z, wc, imp).items():
            params[f"{name}_{port}"] = np.where(capped == "", value, np.nan)
    return params, witness


def _coverage(an: _Analysis, bounds: _Bounds, grid_limited: bool) -> tuple[float, float]:
    """Step 7: the band the verdict covers, with its notes and warnings."""
    w = an.omega
    if grid_limited:
        warnings.warn(
            f"the margin was searched on {w.size} frequencies in [{w[0]:.3g}, {w[-1]:.3g}] "
            "rad/s only: a critical frequency between or beyond them can be missed, so the "
            "margin may be optimistic",
            GridLimitedWarning,
            stacklevel=3,
        )
        return float(w[0]), float(w[-1])
    if not bounds.covered_low:
        an.notes.append(
            f"below {w[0]:.3g} rad/s the s = 0 expansion did not reach the grid at some points: "
            "between them only the real crossing through s = 0 is decided"
        )
    stable = np.broadcast_to(an.stable, an.batch)
    if not np.all(bounds.certified | ~stable):
        open_points = ~bounds.certified & stable
        integrating = np.count_nonzero(open_points & (an.zero_end.n_zero > 0))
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
        an.notes.append(text)
        warnings.warn(text, GridLimitedWarning, stacklevel=3)
    return (0.0 if bounds.covered_low else float(w[0])), np.inf


def destabilizing_grid_frequency(
    twoport: AxisTwoPort,
    operator: UncertainImpedance,
    environment: UncertainImpedance,
    omega: ArrayLike | None = None,
    *,
    axis: int | str,
    extend: bool = True,
    level: float = 1.0,
) -> tuple[NDArray, NDArray]:
    """Nominal stability, and a frequency that proves the margin below ``level``.

    The cheap half of :func:`robust_stability_margin` for a two-port that is not
    complementary stable: the nominal loop is decided by the certified count of its closed-loop
    poles in the right half-plane (:func:`~compliant.robust.winding.nominal_stable`, which
    leaves to the closed-loop poles, as there, the two-ports it cannot decide), and
    for a nominally stable one the frequencies of the same analysis grid (``omega``,
    extended as there) are tested for a destabilizing pair of the boxes scaled by ``level``
    (:func:`~compliant.robust.search.grid_witness`, the exact zero test). A frequency found
    proves margin ≤ ``level``: with ``level`` < 1 the verdict is not complementary stable,
    the verdict :func:`robust_stability_margin` gives too (its search covers that grid). No
    frequency found decides nothing.

    Parameters
    ----------
    twoport : TwoPort (or any AxisTwoPort)
        A model (with ``axis``), any regulator batch.
    operator, environment : UncertainImpedance
    omega : array_like, optional
        As for :func:`robust_stability_margin`.
    axis : int or str
        Cartesian axis.
    extend : bool
        As for :func:`robust_stability_margin`.
    level : float
        The scale of the boxes tested, in (0, 1].

    Returns
    -------
    nominal_stable : ndarray of bool, shape (*batch,)
    frequency : ndarray, shape (*batch,)
        rad/s where the scaled boxes hold a destabilizing pair; NaN where none was found or
        the nominal loop is unstable.
    """
    if not (isinstance(level, float | int) and 0 < level <= 1):
        raise ParameterError(f"level must lie in (0, 1], got {level!r}")
    operator = _check_impedance("operator", operator, axis)
    environment = _check_impedance("environment", environment, axis)
    an = _analysis(twoport, omega, extend, axis, None, operator, environment, counted=True)
    stable = np.broadcast_to(an.stable, an.batch).ravel()
    frequency = np.full(stable.size, np.nan)
    idx = np.flatnonzero(stable)
    if idx.size and an.prob.rows_factors is not None:  # Y formed where tested only
        H, go, ge = an.prob.rows_factors(idx)
        frequency[idx] = factored_grid_witness(
            H, go, ge, an.omega, operator, environment, float(level)
        )
    elif idx.size:
        Y = an.prob.Y.reshape(-1, an.omega.size, 2, 2)[idx]
        frequency[idx] = grid_witness(Y, an.omega, operator, environment, float(level))
    return stable.reshape(an.batch), frequency.reshape(an.batch)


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
    _check_options(method, search, tol)
    axis_used = axis if isinstance(twoport, AxisTwoPort) else None
    operator = _check_impedance("operator", operator, axis_used)
    environment = _check_impedance("environment", environment, axis_used)
    an = _analysis(twoport, omega, extend, axis, nominal_stable, operator, environment)
    search = _search_used(method, search, an)
    batch = an.batch
    stable = np.broadcast_to(an.stable, batch)
    if not np.any(stable):
        raise UnstableNominalLoopError(
            "the nominal loop is unstable: no zero crossing can bound a margin "
            f"(nominal stability from {an.prob.stability_method})"
        )
    cap = min(operator.mass_limit, environment.mass_limit)
    cap = cap if np.isfinite(cap) else 1e6
    tol_b = tol / 4.0  # bisection at points, inside the certification gap
    prune = method == "exact" and batch != ()
    bounds = _grid_bounds(an, operator, environment, cap, tol_b, prune)
    if search == "certified":
        _certify(an, bounds, operator, environment, cap, tol, tol_b)
    elif search == "refined" and an.prob.response_at is not None:
        _refine(an, bounds, operator, environment, cap, tol_b)
    # Step 5: what bounds the margin, and the destabilizing pair at it.
    capped, w_crit = _limit(bounds.upper, bounds.critical, bounds.kappa0, bounds.kappa_inf, cap)
    ends = np.minimum(np.minimum(bounds.kappa0, bounds.kappa_inf), cap)
    upper = np.minimum(bounds.upper, ends)
    lower = np.where(bounds.certified, bounds.certified_lower, np.minimum(bounds.lower, ends))
    params, witness = _destabilizing(an, bounds, upper, capped, w_crit, operator, environment)
    margin, per_frequency, mu_up, mu_low = upper, bounds.per_frequency, None, None
    if method == "mu":  # step 6: the μ bounds replace the exact ones
        mu = _mu_method(an.prob, an.omega, stable, operator, environment, complexify)
        lower = np.minimum(mu["lower"], ends)
        upper = np.minimum(mu["upper"], ends)
        margin = lower
        capped, w_crit = _limit(mu["upper"], mu["frequency"], bounds.kappa0, bounds.kappa_inf, cap)
        for name in PARAMETER_NAMES:
            params[name] = np.where(capped == "", mu["destabilizing"][name], np.nan)
        witness = np.ones(batch, dtype=bool)
        mu_up, mu_low = mu["mu_upper"], mu["mu_lower"]
        per_frequency = 1.0 / np.where(mu_up > 0, mu_up, np.nan)
        an.notes.append(
            "μ bounds on the grid with their peaks refined between grid points; the lower "
            "bound assumes each refined peak unimodal between its grid neighbours"
        )
    grid_limited = search != "certified"
    band = _coverage(an, bounds, grid_limited)
    if not np.all(witness | (capped != "") | ~stable):
        an.notes.append("no destabilizing witness found at some points")
    unstable = ~stable
    return RobustStabilityMargin(
        method=method,
        margin=_scalar(np.where(unstable, 0.0, margin)),
        lower=_scalar(np.where(unstable, 0.0, lower)),
        upper=_scalar(np.where(unstable, 0.0, upper)),
        critical_frequency=_scalar(np.where(unstable, np.nan, w_crit)),
        destabilizing={name: _scalar(params[name]) for name in PARAMETER_NAMES},
        omega=an.omega,
        per_frequency=per_frequency,
        mu_upper=mu_up,
        mu_lower=mu_low,
        nominal_stable=_scalar(stable),
        nominal_stability_method=an.prob.stability_method,
        capped_by=_capped(np.where(unstable, CappedBy.UNSTABLE_NOMINAL, capped)),
        grid_limited=grid_limited,
        certified=_scalar(bounds.certified),
        band=band,
        band_closed=_scalar(bounds.band_closed),
        notes=tuple(an.notes),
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
    w = analysis_grid(omega)
    w = extended_grid(w) if extend else w
    prob = problem_of(twoport, w, axis)
    if not prob.rational:
        raise UnsupportedModelError(
            "complementary_stability needs a rational model (no delay); use "
            "robust_stability_margin, which states what it could check"
        )
    stable, _, zero_end = nominal_loop(prob.realization, operator, environment, expansion_of(prob))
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
        tol = 1e-9
        cs, covered = search_above_low_band(
            modal_form_of(prob, todo, w),
            w,
            zero_end.band(1.0, operator, environment).ravel()[todo],
            np.full(todo.size, 1.0 / (1.0 - tol)),
            partial(threshold_brackets, operator=operator, environment=environment),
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
