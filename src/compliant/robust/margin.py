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
from typing import Literal

import control
import numpy as np
from numpy.typing import ArrayLike, NDArray

from compliant._frequency import state_space_response
from compliant._validation import frequency_grid, positive_frequencies
from compliant.errors import (
    GridLimitedWarning,
    ParameterError,
    ShapeError,
    SingularMatrixError,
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
from compliant.robust.exact import zero_possible, zero_witness
from compliant.robust.mu import (
    destabilizing_parameters,
    mu_lower_bound,
    mu_peak_search,
    mu_upper_bound,
)
from compliant.twoport.model import LAURENT_RTOL, TwoPort, ZeroExpansion
from compliant.uncertainty import (
    PARAMETER_NAMES,
    UncertainImpedance,
    lft_matrix,
    require_uncertain_impedance,
)

__all__ = ["DEFAULT_OMEGA", "RobustStabilityMargin", "nominal_stability", "robust_stability_margin"]

#: The seed's grid: 200 log-spaced frequencies in [1e-2, 1e2] rad/s.
DEFAULT_OMEGA = np.logspace(-2, 2, 200)
#: Decades searched below and above the requested grid (see :func:`extended_grid`).
EXTENSION_BELOW = 2.0
EXTENSION_ABOVE = 3.0
#: Maximum zoom rounds around the critical frequency (each shrinks the bracket 4x).
REFINE_ROUNDS = 16


@dataclass(frozen=True, kw_only=True)
class RobustStabilityMargin:
    """Result of :func:`robust_stability_margin`; arrays have the two-ports' batch shape.

    Attributes
    ----------
    method : {"exact", "mu"}
    margin : float or ndarray
        The stability margin κ: exact method, the bracket's upper end (a destabilizing
        parameter set exists at κ ≤ upper, none below lower on the analysed frequencies);
        μ method, 1/sup μ_upper over the grid, a lower bound of the margin on that grid.
        ≥ 1 means complementary stable.
    lower, upper : float or ndarray
        Bounds on the margin.
    critical_frequency : float or ndarray
        ω (rad/s) where the margin is attained (0 for a real pole through s = 0, NaN when the
        margin is capped).
    destabilizing : dict of str to float or ndarray
        m_o, c_o, k_o, m_e, c_e, k_e of a destabilizing pair at the margin (NaN if capped).
    omega : ndarray
        Frequency grid analysed (rad/s): the requested one, extended unless ``extend`` is
        False; refinement points are not listed.
    per_frequency : ndarray, shape (..., n_omega)
        Exact: κ(ω), the smallest box scale with det(I + Y Z) = 0 at jω (∞ where ≥ the cap;
        NaN where pruned because it cannot lower the minimum). μ: 1/μ_upper(ω).
    mu_upper, mu_lower : ndarray or None
        μ bounds per frequency (μ method).
    nominal_stable : bool or ndarray
        Whether the nominal loop is stable, from its closed-loop poles.
    nominal_stability_method : str
        "poles" (exact closed-loop eigenvalues), "pade" (of the Padé realization of a
        delayed loop) or "stated" (given by the caller with a frequency response).
    capped_by : str or ndarray
        "" when a destabilizing set bounds the margin, "mass" when a mass of the scaled box
        reaches zero first (the loop's degree would change), "zero frequency" when a real
        pole crosses s = 0, "infinite frequency" when roots escape through s = ∞.
    grid_limited : bool
        True when the verdict holds on the sampled frequencies only (a frequency response,
        a delayed model, or ``search`` "grid"/"refined"); a :class:`GridLimitedWarning` was
        emitted.
    certified : bool or ndarray
        The certified search closed: no destabilizing pair exists at any frequency of
        ``band`` below ``lower`` (False wherever ``grid_limited``).
    band : tuple of float
        Frequencies the verdict covers (rad/s): (0, ∞) for the certified search when the
        expansion at s = 0 decides the band below the search's start at every point, else
        (ε, ∞) with ε the grid's first frequency (s = 0 and s = ∞ decided in closed form);
        the grid's ends otherwise.
    notes : tuple of str
        What the analysis could not check for this input.
    """

    method: Literal["exact", "mu"]
    margin: float | NDArray
    lower: float | NDArray
    upper: float | NDArray
    critical_frequency: float | NDArray
    destabilizing: dict[str, float | NDArray]
    omega: NDArray
    per_frequency: NDArray
    mu_upper: NDArray | None
    mu_lower: NDArray | None
    nominal_stable: bool | NDArray
    nominal_stability_method: str
    capped_by: str | NDArray
    grid_limited: bool = False
    certified: bool | NDArray = False
    band: tuple[float, float] = (0.0, np.inf)
    notes: tuple[str, ...] = ()

    def __repr__(self) -> str:
        shape = np.shape(self.margin)
        what = f"margin={self.margin:.6g}" if shape == () else f"batch of {shape}"
        if self.grid_limited:
            scope = "grid-limited"
        elif np.all(self.certified):
            scope = "certified over all frequencies"
        else:
            scope = "certified search not closed everywhere"
        return f"RobustStabilityMargin({self.method}, {what}, {scope})"

    def summary(self, index: tuple[int, ...] = ()) -> str:
        """A report of one margin in the manner of MATLAB's ``robstab``.

        Parameters
        ----------
        index : tuple of int
            Which two-port of a batch (``()`` for a single one).

        Returns
        -------
        str
            The verdict, the margin with its bounds, the critical frequency and the
            destabilizing values, what limited the margin, and the band the verdict holds on.
        """
        pick = lambda x: np.asarray(x)[index]  # noqa: E731
        margin, lower, upper = (
            float(pick(self.margin)),
            float(pick(self.lower)),
            float(pick(self.upper)),
        )
        stable = bool(pick(self.nominal_stable))
        capped = str(pick(self.capped_by))
        certified = bool(pick(self.certified))
        w = float(pick(self.critical_frequency))
        lines = []
        if not stable:
            lines.append("The nominal loop is unstable: there is no robust-stability margin.")
        elif lower >= 1.0:
            lines.append("The loop is robustly stable for the modelled uncertainty.")
        elif upper < 1.0:
            lines.append("The loop is NOT robustly stable for the modelled uncertainty.")
        else:
            lines.append("Robust stability is undecided: the bounds bracket 1.")
        if stable:
            lines.append(
                f"-- It tolerates up to {100 * lower:.4g}% of the modelled uncertainty "
                f"(margin {margin:.6g}, bounds [{lower:.6g}, {upper:.6g}])."
            )
            if capped == "":
                values = ", ".join(
                    f"{k} = {float(pick(v)):.4g}" for k, v in self.destabilizing.items()
                )
                lines.append(
                    f"-- A destabilizing pair amounting to {100 * upper:.4g}% of the modelled "
                    f"uncertainty puts a closed-loop pole at ±j{w:.6g} rad/s: {values}."
                )
            else:
                what = {
                    "mass": "a mass of the scaled boxes reaches zero (the loop's degree changes)",
                    "zero frequency": "a real closed-loop pole crosses s = 0",
                    "infinite frequency": "closed-loop roots escape through s = ∞",
                }.get(capped, capped)
                lines.append(f"-- The margin is limited because {what}.")
        lo, hi = self.band
        if self.grid_limited:
            lines.append(
                f"-- Grid-limited: decided on {np.size(self.omega)} frequencies in "
                f"[{lo:.3g}, {hi:.3g}] rad/s only; a critical frequency between them can be missed."
            )
        elif certified:
            lines.append(f"-- Certified over every frequency of [{lo:.3g}, {hi:.3g}] rad/s.")
        else:
            lines.append("-- The certified search did not close: the lower bound is the grid's.")
        lines += [f"-- Note: {n}" for n in self.notes]
        return "\n".join(lines)

    def to_xarray(
        self,
        dims: tuple[str, ...] | None = None,
        coords: dict[str, ArrayLike] | None = None,
    ) -> object:
        """The result as a labelled :class:`xarray.Dataset`.

        Parameters
        ----------
        dims : tuple of str, optional
            Names of the batch axes (e.g. the regulator parameters ``("gain",
            "time_constant")``); ``batch_0``, ``batch_1``, … by default.
        coords : dict of str to array_like, optional
            Coordinate values of those axes.

        Returns
        -------
        xarray.Dataset
            Variables margin, lower, upper, critical_frequency (rad/s), nominal_stable,
            certified, complementary_stable, capped_by, the destabilizing values (SI units in
            their attributes) and per_frequency over the dimension ``omega`` (rad/s).
        """
        import xarray as xr

        shape = np.shape(self.margin)
        dims = tuple(dims) if dims is not None else tuple(f"batch_{i}" for i in range(len(shape)))
        if len(dims) != len(shape):
            raise ShapeError(f"dims {dims} do not match the batch shape {shape}")
        units = {"m": "kg", "c": "N·s/m", "k": "N/m"}
        data = {
            "margin": (dims, np.asarray(self.margin, dtype=float), {"units": "1"}),
            "lower": (dims, np.asarray(self.lower, dtype=float), {"units": "1"}),
            "upper": (dims, np.asarray(self.upper, dtype=float), {"units": "1"}),
            "critical_frequency": (
                dims,
                np.asarray(self.critical_frequency, dtype=float),
                {"units": "rad/s"},
            ),
            "nominal_stable": (dims, np.broadcast_to(self.nominal_stable, shape)),
            "certified": (dims, np.broadcast_to(self.certified, shape)),
            "complementary_stable": (dims, np.broadcast_to(self.complementary_stable, shape)),
            "capped_by": (dims, np.broadcast_to(np.asarray(self.capped_by, dtype=str), shape)),
            "per_frequency": ((*dims, "omega"), np.asarray(self.per_frequency, dtype=float)),
        }
        for name, value in self.destabilizing.items():
            data[name] = (dims, np.broadcast_to(value, shape), {"units": units[name[0]]})
        coords = {**(coords or {}), "omega": ("omega", np.asarray(self.omega), {"units": "rad/s"})}
        return xr.Dataset(
            data,
            coords=coords,
            attrs={
                "method": self.method,
                "grid_limited": int(self.grid_limited),
                "band": list(self.band),
                "nominal_stability_method": self.nominal_stability_method,
                "notes": "; ".join(self.notes),
            },
        )

    @property
    def complementary_stable(self) -> bool | NDArray:
        """Margin ≥ 1 with a stable nominal loop (eq. 2.11)."""
        out = np.asarray(self.margin) >= 1.0
        out &= np.asarray(self.nominal_stable)
        return bool(out) if out.ndim == 0 else out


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


def nominal_stability(
    A: ArrayLike,
    B: ArrayLike,
    C: ArrayLike,
    operator: UncertainImpedance,
    environment: UncertainImpedance,
) -> tuple[NDArray, NDArray]:
    """Closed-loop poles of a strictly proper two-port with the nominal impedances.

    The loop u = −diag(Z_o, Z_e) V with Z = m s + c + k/s is realized with the port positions
    ξ = ∫V of the ports with k ≠ 0; the mass term uses V̇ = C A x + C B u (D = 0), which
    needs I + diag(m) C B invertible. A may be singular: a regulator that integrates force
    into velocity (PI, a lead/lag with pole 0) puts eigenvalues of A at s = 0. The
    realization's characteristic polynomial is s^{n_k} det(sI − A) f(s) / det(I + diag(m) C B)
    with f = det(I + Y Z), and f has a pole of order P at s = 0 for generic impedances
    (its Laurent series, docs/robust.md, "Integrating regulators"), so n_k + n_0 − P of its
    eigenvalues at s = 0 (n_0 those of A) are fixed modes: a conserved combination of the
    port positions and the two-port's states, or an integrator combination that no port
    velocity sees. They are not closed-loop poles of det(I + Y Z) (seed 000, eqs. 2.3, 2.11)
    and are removed.

    Parameters
    ----------
    A, B, C : array_like, shapes (..., N, N), (..., N, 2), (..., 2, N)
        Two-port realization (strictly proper; A may have eigenvalues at s = 0).
    operator, environment : UncertainImpedance

    Returns
    -------
    stable : ndarray of bool, shape (...)
        All closed-loop poles in the open left half-plane, and no root of f's numerator at
        s = 0 (the leading coefficient of f at s = 0 non-zero).
    poles : ndarray, shape (..., N + n_k)
        Closed-loop poles, the fixed modes at s = 0 set to NaN.

    Raises
    ------
    SingularMatrixError
        If I + diag(m) C B is singular (the coupled loop is not well posed).
    ShapeError
        If the eigenvalues to remove are not at s = 0 (the fixed modes could not be told
        apart from the closed-loop poles).
    UnsupportedModelError
        If a non-zero pole of A is too close to s = 0 to separate (:class:`ZeroExpansion`).
    """
    stable, poles, _ = _nominal(
        tuple(np.asarray(x, dtype=float) for x in (A, B, C)), operator, environment
    )
    return stable, poles


def _nominal(
    realization: tuple[NDArray, NDArray, NDArray],
    operator: UncertainImpedance,
    environment: UncertainImpedance,
    expansion: ZeroExpansion | None = None,
) -> tuple[NDArray, NDArray, _ZeroEnd]:
    """:func:`nominal_stability` and the loop's expansion at s = 0 it is decided with.

    ``expansion``: the two-ports sampled about s = 0 (flat batch), when known cheaper than
    from the realization (a regulator grid on one robot, :meth:`ZeroExpansion.from_factors`).
    """
    A, B, C = realization
    batch = np.broadcast_shapes(A.shape[:-2], B.shape[:-2], C.shape[:-2])
    (mo, co, ko), (me, ce, ke) = operator.nominal, environment.nominal
    m, c, k = np.array([mo, me]), np.array([co, ce]), np.array([ko, ke])
    springs = np.flatnonzero(k != 0)
    CB = C @ B
    G = np.eye(2) + m[:, None] * CB
    if np.any(np.linalg.cond(G) > 1e12):
        raise SingularMatrixError("I + diag(m) C B is singular: the coupled loop is not well posed")
    Ux = -np.linalg.solve(G, m[:, None] * (C @ A) + c[:, None] * C)
    Uxi = -np.linalg.solve(
        G, np.broadcast_to(np.diag(k)[:, springs], (*G.shape[:-2], 2, springs.size))
    )
    N, nk = A.shape[-1], springs.size
    Acl = np.zeros((*batch, N + nk, N + nk))
    Acl[..., :N, :N] = A + B @ Ux
    Acl[..., :N, N:] = B @ Uxi
    Acl[..., N:, :N] = C[..., springs, :]
    poles = np.linalg.eigvals(Acl)
    if expansion is None:
        end = _ZeroEnd.from_realization(realization, operator, environment, batch)
    else:
        end = _ZeroEnd.from_expansion(expansion, operator, environment, batch)
    structural = nk + end.n_zero - end.order
    order = np.argsort(np.abs(poles), axis=-1)
    poles = np.take_along_axis(poles, order, axis=-1)
    drop = np.arange(N + nk) < structural[..., None]
    scale = np.maximum(1.0, np.abs(poles).max(axis=-1, keepdims=True))
    if np.any(structural < 0) or np.any(drop & (np.abs(poles) > 1e-6 * scale)):
        raise ShapeError(
            "could not identify the fixed modes at s = 0 (port positions, hidden integrators): "
            "the eigenvalues to remove are not at s = 0"
        )
    poles = np.where(drop, np.nan, poles)
    marginal = end.leading.vanishes(_vector(operator)[0], _vector(environment)[0])
    stable = np.all(np.where(drop, -1.0, poles.real) < 0, axis=-1) & ~marginal
    return stable, poles, end


@dataclass(frozen=True)
class _Multilinear:
    """F(z_o, z_e) = constant + linear_o·z_o + linear_e·z_e + z_oᵀ bilinear z_e.

    z = (k, c, m) per port, the coefficients of s⁻¹, s⁰, s¹ in Z(s) = m s + c + k/s; arrays
    have a batch shape (...) before the parameter axes.
    """

    constant: NDArray  # (...,)
    linear_o: NDArray  # (..., 3)
    linear_e: NDArray  # (..., 3)
    bilinear: NDArray  # (..., 3, 3)

    def __call__(self, z_o: NDArray, z_e: NDArray) -> NDArray:
        return (
            self.constant
            + self.linear_o @ z_o
            + self.linear_e @ z_e
            + np.einsum("a,...ab,b->...", z_o, self.bilinear, z_e)
        )

    def term(self, j: int) -> _Multilinear:
        """The j-th form of a stack of forms (the axis before the parameter axes)."""
        return _Multilinear(
            self.constant[..., j],
            self.linear_o[..., j, :],
            self.linear_e[..., j, :],
            self.bilinear[..., j, :, :],
        )

    def at_vertices(self, v_o: NDArray, v_e: NDArray) -> NDArray:
        """F at every pair of points v_o[..., i, :], v_e[..., j, :]; shape (..., I, J)."""
        return (
            self.constant[..., None, None]
            + np.einsum("...ia,...a->...i", v_o, self.linear_o)[..., :, None]
            + np.einsum("...ja,...a->...j", v_e, self.linear_e)[..., None, :]
            + np.einsum("...ia,...ab,...jb->...ij", v_o, self.bilinear, v_e)
        )

    def vanishes(self, z_o: NDArray, z_e: NDArray) -> NDArray:
        """F = 0 to rounding (LAURENT_RTOL of the size of its terms)."""
        size = (
            np.abs(self.constant)
            + np.abs(self.linear_o) @ np.abs(z_o)
            + np.abs(self.linear_e) @ np.abs(z_e)
            + np.einsum("a,...ab,b->...", np.abs(z_o), np.abs(self.bilinear), np.abs(z_e))
        )
        return np.abs(self(z_o, z_e)) <= LAURENT_RTOL * size

    def first_zero(self, operator: UncertainImpedance, environment: UncertainImpedance) -> NDArray:
        """Smallest κ > 0 with F = 0 somewhere on the κ-boxes (∞ if none).

        F is affine in each of the six parameters, so its range over a box is spanned by the
        box's vertices, and along each vertex ray z = z_n + κ σ∘z_d (σ ∈ {±1}³ per port) it is
        quadratic in κ: the first κ at which the range reaches 0 is the smallest positive
        root over the 64 rays.
        """
        (zo, do), (ze, de) = _vector(operator), _vector(environment)
        f0 = self(zo, ze)
        Do, De = _SIGNS * do, _SIGNS * de  # (8, 3)
        Q = self.bilinear
        side_o = (self.linear_o + np.einsum("...ab,b->...a", Q, ze)) @ Do.T  # (..., 8)
        side_e = (self.linear_e + np.einsum("a,...ab->...b", zo, Q)) @ De.T
        a1 = side_o[..., :, None] + side_e[..., None, :]
        a2 = np.einsum("ia,...ab,jb->...ij", Do, Q, De)
        roots = _positive_roots(a2, a1, np.broadcast_to(f0[..., None, None], a1.shape))
        return np.minimum(*roots).min(axis=(-2, -1))


#: Taylor terms J of s^P f at s = 0 used explicitly by :meth:`_ZeroEnd.band`.
ZERO_END_TERMS = 24
#: Bisection steps for the band of :meth:`_ZeroEnd.band` (relative resolution 2^−40).
BAND_BISECTIONS = 40
#: Safety factor on the maxima of G_μ sampled on the circle (:attr:`_ZeroEnd.bound`): the
#: samples resolve G_μ to 2^{−M}, and its maximum between them to a few per cent.
SAMPLING_SAFETY = 2.0
#: The eight sign patterns σ ∈ {±1}³ of a port's vertices.
_SIGNS = np.array([[a, b, c] for a in (-1.0, 1.0) for b in (-1.0, 1.0) for c in (-1.0, 1.0)])


def _vector(imp: UncertainImpedance) -> tuple[NDArray, NDArray]:
    """Nominal and deviation of z = (k, c, m), the Laurent coefficients of Z at s = 0."""
    (mn, cn, kn), (md, cd, kd) = imp.nominal, imp.deviation
    return np.array([kn, cn, mn]), np.array([kd, cd, md])


@dataclass(frozen=True)
class _ZeroEnd:
    """f = det(I + Y Z) about s = 0 for a batch of two-ports (docs/robust.md, "ω → 0").

    With the Laurent series Y_oo = Σ y^o_j s^j, Y_ee = Σ y^e_j s^j, det Y = Σ D_j s^j
    (:class:`ZeroExpansion`; Y may have a pole at s = 0) and Z = k/s + c + m s, the
    coefficient of s^ℓ in f = 1 + Y_oo Z_o + Y_ee Z_e + det(Y) Z_o Z_e is

        f_ℓ = [ℓ = 0] + Σ_u y^o_{ℓ−u} z^o_u + Σ_u y^e_{ℓ−u} z^e_u + Σ_{u,v} D_{ℓ−u−v} z^o_u z^e_v,

    u, v ∈ {−1, 0, 1} indexing z = (k, c, m): multilinear in the six parameters, and a form
    vanishes identically only if every one of its coefficients does. P = −ℓ* for the lowest
    ℓ* whose form has a non-zero coefficient on parameters that are not identically 0 on the
    boxes (a spring or damper range (0, 0) is absent). Then s^P f = Σ_{j≥0} F_j(θ) s^j with
    F_j = f_{ℓ*+j}: f's numerator has a root at s = 0 exactly where F_0(θ) = 0.

    Attributes
    ----------
    n_zero : ndarray of int, shape batch
        Eigenvalues of A at s = 0.
    order : ndarray of int, shape batch
        P.
    forms : _Multilinear
        F_0 … F_J (batch shape (*batch, J + 1)); F_0 is the leading coefficient.
    radius : ndarray, shape batch
        r, the circle of the expansion (rad/s).
    bound : ndarray, shape (*batch, 16)
        M_μ ≥ max_{|s| = r} |G_μ(s)| for the monomials μ = 1, z^o_u, z^e_v, z^o_u z^e_v (u and
        v fastest last) of s^P f = Σ_μ μ(θ) G_μ(s): the sampled maxima (of the rounding
        scales, ≥ the functions) times :data:`SAMPLING_SAFETY`.
    """

    n_zero: NDArray
    order: NDArray
    forms: _Multilinear
    radius: NDArray
    bound: NDArray

    @classmethod
    def from_realization(
        cls,
        realization: tuple[NDArray, NDArray, NDArray],
        operator: UncertainImpedance,
        environment: UncertainImpedance,
        batch: tuple[int, ...],
    ) -> _ZeroEnd:
        """Expand the two-ports (A, B, C), broadcast to ``batch``, about s = 0."""
        flat = [
            np.broadcast_to(x, (*batch, *x.shape[-2:])).reshape(-1, *x.shape[-2:])
            for x in realization
        ]
        return cls.from_expansion(
            ZeroExpansion.from_realization(*flat), operator, environment, batch
        )

    @classmethod
    def from_expansion(
        cls,
        ex: ZeroExpansion,
        operator: UncertainImpedance,
        environment: UncertainImpedance,
        batch: tuple[int, ...],
    ) -> _ZeroEnd:
        """The loop about s = 0 from the two-ports' samples on their circles (flat batch)."""
        Y = ex.Y
        det = Y[..., 0, 0] * Y[..., 1, 1] - Y[..., 0, 1] * Y[..., 1, 0]
        det_scale = np.abs(Y[..., 0, 0] * Y[..., 1, 1]) + np.abs(Y[..., 0, 1] * Y[..., 1, 0])
        lowest = -2 * int(ex.n_zero.max(initial=0)) - 4  # det Y has a pole of order ≤ 2 n_0
        orders = np.arange(lowest, ZERO_END_TERMS + 3)
        y_o = ex.coefficients(Y[..., 0, 0], orders)
        y_e = ex.coefficients(Y[..., 1, 1], orders)
        d = ex.coefficients(det, orders, det_scale)
        active_o, active_e = (
            np.array([v[0] != 0 or w[0] != 0, v[1] != 0 or w[1] != 0, True], dtype=float)
            for v, w in (_vector(operator), _vector(environment))
        )
        u = np.array([-1, 0, 1])

        def forms(ells: NDArray) -> _Multilinear:
            # f_ℓ for orders ℓ of shape (P, L), as (P, L, ...) arrays
            lin = ells[..., None] - u - lowest
            bil = ells[..., None, None] - u[:, None] - u[None, :] - lowest
            rows = np.arange(ells.shape[0]).reshape(-1, *(1,) * (ells.ndim - 1))
            return _Multilinear(
                constant=(ells == 0).astype(float),
                linear_o=y_o[rows[..., None], lin] * active_o,
                linear_e=y_e[rows[..., None], lin] * active_e,
                bilinear=d[rows[..., None, None], bil] * (active_o[:, None] * active_e[None, :]),
            )

        P_flat = ex.n_zero.size
        candidates = forms(np.broadcast_to(np.arange(lowest + 2, 1), (P_flat, -lowest - 1)))
        present = (
            (candidates.constant != 0)
            | np.any(candidates.linear_o != 0, axis=-1)
            | np.any(candidates.linear_e != 0, axis=-1)
            | np.any(candidates.bilinear != 0, axis=(-2, -1))
        )
        first = lowest + 2 + np.argmax(present, axis=-1)  # ℓ* (ℓ = 0 is always present)
        series = forms(first[:, None] + np.arange(ZERO_END_TERMS + 1))
        order = -first
        # G_μ on the circle: s^{P+u} Y_oo, s^{P+v} Y_ee, s^{P+u+v} det Y (and s^P for μ = 1),
        # with the rounding scales (≥ the functions' moduli) so that M_μ also bounds the floors.
        power = np.abs(ex.s[:, :, None]) ** (order[:, None, None] + np.arange(-2, 3))
        pairs = np.add.outer(np.arange(3), np.arange(3))
        parts = [
            power[..., 2:3],
            power[..., 1:4] * np.abs(Y[..., 0, 0, None]),
            power[..., 1:4] * np.abs(Y[..., 1, 1, None]),
            (power[..., pairs] * det_scale[..., None, None]).reshape(*det.shape, 9),
        ]
        bound = SAMPLING_SAFETY * np.concatenate(parts, axis=-1).max(axis=1)
        J = ZERO_END_TERMS + 1
        return cls(
            n_zero=ex.n_zero.reshape(batch),
            order=order.reshape(batch),
            forms=_Multilinear(
                constant=series.constant.reshape(*batch, J),
                linear_o=series.linear_o.reshape(*batch, J, 3),
                linear_e=series.linear_e.reshape(*batch, J, 3),
                bilinear=series.bilinear.reshape(*batch, J, 3, 3),
            ),
            radius=ex.radius.reshape(batch),
            bound=bound.reshape(*batch, 16),
        )

    @property
    def leading(self) -> _Multilinear:
        """F_0, the leading coefficient of f at s = 0 (batch shape)."""
        return self.forms.term(0)

    def kappa(self, operator: UncertainImpedance, environment: UncertainImpedance) -> NDArray:
        """Smallest κ at which a real closed-loop pole crosses s = 0 (∞ if none).

        f's numerator has a root at s = 0 exactly where F_0(θ) = 0, and F_0 is multilinear,
        so the first κ with a zero of F_0 on the κ-boxes lies on a vertex ray
        (:meth:`_Multilinear.first_zero`). This holds whether or not Y has a pole at s = 0
        (an integrating regulator): Y(jω) → ∞ only raises P.
        """
        return self.leading.first_zero(operator, environment)

    def band(
        self, kappa: ArrayLike, operator: UncertainImpedance, environment: UncertainImpedance
    ) -> NDArray:
        """ω_L such that f ≠ 0 on jω, 0 < ω ≤ ω_L, for every pair in the κ-boxes (0 if none).

        On s = jω the real part of s^P f is F_0(θ) − ω² F_2(θ) + R, with
        R = Σ_{i≥2} (−1)^i F_{2i}(θ) ω^{2i}. Each F_j = Σ_μ μ(θ) g_{μ,j} (g_{μ,j} the Taylor
        coefficients of G_μ), so with |μ| at most m_μ on the box, the coefficients known to
        j = J and Cauchy's estimate |g_{μ,j}| ≤ M_μ r^{−j} beyond (q = ω/r),

            |R| ≤ Σ_μ m_μ (Σ_{4 ≤ j ≤ J, even} |g_{μ,j}| ω^j + M_μ (q^{J+1} + ε)/(1 − q)),

        ε = LAURENT_RTOL for the coefficients' rounding floors. F_0 − ω² F_2 is multilinear
        for each ω and affine in ω², so while its values at the boxes' vertices keep one sign
        at ω = 0 and ω = ω_L, min over the box and over [0, ω_L] of |F_0 − ω² F_2| is the
        smallest of |F_0| and |F_0 − ω_L² F_2| at the vertices; no zero exists while that
        exceeds the bound of |R| at ω_L. ω_L is the largest such frequency below r, found
        by bisection.

        Parameters
        ----------
        kappa : array_like, broadcastable to the batch shape
            Box scale.
        """
        k = np.asarray(kappa, dtype=float)[..., None, None]
        (zo, do), (ze, de) = _vector(operator), _vector(environment)
        vo, ve = zo + k * _SIGNS * do, ze + k * _SIGNS * de  # (..., 8, 3)
        F0 = self.forms.term(0).at_vertices(vo, ve)
        F2 = self.forms.term(2).at_vertices(vo, ve)
        mo, me = np.abs(zo) + k[..., 0] * do, np.abs(ze) + k[..., 0] * de  # (..., 3)
        m = np.concatenate(
            [
                np.ones((*mo.shape[:-1], 1)),
                mo,
                me,
                (mo[..., :, None] * me[..., None, :]).reshape(*mo.shape[:-1], 9),
            ],
            axis=-1,
        )
        f = self.forms
        coeff = np.concatenate(  # |g_{μ,j}|, shape (..., J + 1, 16)
            [
                np.abs(f.constant)[..., None],
                np.abs(f.linear_o),
                np.abs(f.linear_e),
                np.abs(f.bilinear).reshape(*f.bilinear.shape[:-2], 9),
            ],
            axis=-1,
        )
        weights = np.einsum("...jm,...m->...j", coeff, np.broadcast_to(m, (*coeff.shape[:-2], 16)))
        high = np.arange(weights.shape[-1])
        weights = np.where((high >= 4) & (high % 2 == 0), weights, 0.0)
        cauchy = np.sum(self.bound * m, axis=-1)
        r = self.radius
        J = weights.shape[-1] - 1

        def holds(w: NDArray) -> NDArray:
            q = w / r
            tail = np.sum(weights * w[..., None] ** high, axis=-1)
            tail = tail + cauchy * (q ** (J + 1) + LAURENT_RTOL) / (1.0 - q)
            at_w = F0 - (w**2)[..., None, None] * F2
            lows, highs = np.minimum(F0, at_w), np.maximum(F0, at_w)
            one_sign = (lows.min(axis=(-2, -1)) > 0) | (highs.max(axis=(-2, -1)) < 0)
            least = np.minimum(np.abs(F0), np.abs(at_w)).min(axis=(-2, -1))
            return one_sign & (least > tail)

        lo = np.zeros(np.shape(F0)[:-2])
        hi = np.broadcast_to(r, lo.shape).astype(float)
        for _ in range(BAND_BISECTIONS):
            mid = 0.5 * (lo + hi)
            ok = holds(mid)
            lo, hi = np.where(ok, mid, lo), np.where(ok, hi, mid)
        return lo


# -- sources ---------------------------------------------------------------------------------

#: Relative size of D (against the largest |Y(jω)| on the grid) treated as rounding of D = 0.
D_TOLERANCE = 1e-9


@dataclass(frozen=True)
class _Problem:
    Y: NDArray  # (..., n_omega, 2, 2)
    omega: NDArray
    response_at: object  # callable ω of shape (..., k) -> (..., k, 2, 2), or None
    realization: tuple[NDArray, NDArray, NDArray] | None
    stability_method: str
    rational: bool  # the response is the realization's (no delay): certifiable
    # callable: two-port indices -> their modal form (shared robot part), or None
    modal_form: object = None
    # callable: () -> the two-ports' ZeroExpansion (flat batch), or None
    expansion: object = None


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
    twoport: TwoPort, axis: int | str, omega: NDArray, index: NDArray
) -> FactoredModalForm:
    """Modal form of the two-ports ``index`` of a TwoPort: one shared robot part, checked."""
    f = twoport.axis_factors(axis)
    H, go, ge = twoport.axis_factor_response(omega, axis)
    flat = lambda x: x.reshape(-1, *x.shape[-2:])[index]  # noqa: E731
    regulators = tuple(tuple(flat(x) for x in r) for r in (f.regulator_o, f.regulator_e))
    responses = tuple(g.reshape(-1, omega.size)[index] for g in (go, ge))
    return FactoredModalForm.from_factors(f.A, f.B, f.C, regulators, omega, H, responses)


def _factored_expansion(twoport: TwoPort, axis: int | str) -> ZeroExpansion:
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


#: Starts of the certified search per decade above the grid's first frequency.
START_STEPS = 4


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

    f has no zero on jω, 0 < ω ≤ ω_L (``low``, from :meth:`_ZeroEnd.band` at the search's
    first threshold, valid for every lower one), so the interval search starts at ω_s: the
    grid's first frequency times the largest power of 10^{1/START_STEPS} that keeps
    ω_s ≤ ω_L (groups of two-ports, each searched from its own start), or the grid's first
    frequency when ω_L lies below it. This matters for a two-port with a pole at s = 0 (an
    integrating regulator): there Y's entries vary like 1/ω while det Y stays finite, and the
    interval bound of det Y taken entry by entry (:func:`compliant.robust.certify.excluded`)
    cannot exclude intervals much below the first non-zero pole of the two-port.

    Parameters
    ----------
    index : ndarray of int, shape (P,)
        Flat batch indices of the two-ports searched.
    low, start : ndarray, shape (P,)
        ω_L (rad/s) and the starting upper bounds.
    evaluate : callable
        ``evaluate(form, p, omega, best)``, the exact brackets of :func:`certified_minimum`
        for the modal form ``form`` of a group.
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
    steps = np.floor(START_STEPS * np.log10(np.clip(low, w0, None) / w0))
    w_start = w0 * 10.0 ** (np.minimum(steps, max(limit, 0.0)) / START_STEPS)
    gaps = np.broadcast_to(np.asarray(gap, dtype=float), start.shape)
    P = index.size
    out = {
        name: np.zeros(P, dtype=dtype)
        for name, dtype in (
            ("upper", float),
            ("lower", float),
            ("frequency", float),
            ("certified", bool),
            ("intervals", int),
        )
    }
    for ws in np.unique(w_start):
        g = np.flatnonzero(w_start == ws)
        grid = omega if ws == w0 else np.concatenate([[ws], omega[omega > ws * (1 + 1e-12)]])
        form = _modal_form(prob, index[g], omega)

        def bracket(
            p: NDArray,
            points: NDArray,
            best: NDArray,
            form: ModalForm | FactoredModalForm = form,
        ) -> tuple[NDArray, NDArray]:
            return evaluate(form, p, points, best)

        cs = certified_minimum(
            form, grid, start[g], bracket, operator, environment, gaps[g], **options
        )
        for name in out:
            out[name][g] = getattr(cs, name)
    return CertifiedSearch(**out), low >= w_start


def _problem(twoport: object, omega: NDArray, axis: int | str | None) -> _Problem:
    if isinstance(twoport, TwoPort):
        if axis is None:
            raise ParameterError(
                "a TwoPort is reduced to one Cartesian axis: pass axis= ('x', 'y', 'z', "
                "'rx', 'ry' or 'rz')"
            )

        def response_at(w: NDArray) -> NDArray:
            return twoport.axis_response_at(w, axis)

        delayed = twoport.outer_loop.delay > 0
        return _Problem(
            twoport.axis_response(omega, axis),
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

        return _Problem(Y, omega, response_at, (A, B, C), "poles", True)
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


#: Relative floor of the rectangles' half-widths: a parameter with a zero-width range makes
#: the rectangle a segment or a point, which the crossing tests treat as a sliver this thin.
WIDTH_FLOOR = 1e-10


def _sides(center: NDArray, a: NDArray, b: NDArray, kappa: NDArray) -> tuple:
    floor = WIDTH_FLOOR * np.abs(center)
    return center, np.maximum(kappa * a, floor), np.maximum(kappa * b, floor)


def _decide(Y: NDArray, ro: tuple, re: tuple, kappa: NDArray) -> NDArray:
    """Exact zero test for flat arrays of pairs, after the cheap disk prefilter."""
    det = Y[..., 0, 0] * Y[..., 1, 1] - Y[..., 0, 1] * Y[..., 1, 0]
    return zero_possible(Y[..., 0, 0], Y[..., 1, 1], det, *_sides(*ro, kappa), *_sides(*re, kappa))


def _kappa_pairs(
    Y: NDArray,
    w: NDArray,
    pt: NDArray,
    n_pt: int,
    operator: UncertainImpedance,
    environment: UncertainImpedance,
    cap: float,
    tol: float,
    prune: bool,
    start: NDArray | None = None,
) -> tuple[NDArray, NDArray]:
    """Brackets lo ≤ κ(ω) ≤ hi for (two-port, frequency) pairs by bisection on the exact test.

    Y (P, 2, 2) at frequencies w (P,) of two-ports pt (P,). With ``prune``, pairs that cannot
    lower their two-port's running minimum (``start`` or found so far) are dropped: their lo
    stays a valid lower bound and hi becomes NaN.
    """
    ro, re = operator.rectangle(w), environment.rectangle(w)
    lo = np.zeros(w.size)
    hi = np.full(w.size, cap)
    best = np.full(n_pt, np.inf) if start is None else np.asarray(start, float).ravel().copy()
    test = np.minimum(hi, best[pt] * (1.0 - tol)) if prune else hi
    zero = _decide(Y, ro, re, test)
    lo[~zero] = test[~zero]
    hi[~zero] = np.where(test[~zero] < cap, np.nan, np.inf)
    hi[zero] = test[zero]
    active = np.flatnonzero(zero)
    while active.size:
        if prune:
            np.minimum.at(best, pt[active], hi[active])
            keep = lo[active] < best[pt[active]] * (1.0 - tol)
            dropped = active[~keep]
            hi[dropped] = np.where(hi[dropped] <= best[pt[dropped]], hi[dropped], np.nan)
            active = active[keep]
        active = active[hi[active] - lo[active] > tol * hi[active]]
        if not active.size:
            break
        mid = 0.5 * (lo[active] + hi[active])
        z = _decide(Y[active], tuple(r[active] for r in ro), tuple(r[active] for r in re), mid)
        hi[active] = np.where(z, mid, hi[active])
        lo[active] = np.where(z, lo[active], mid)
    return lo, hi


def _kappa_search(
    Y: NDArray,
    omega: NDArray,
    operator: UncertainImpedance,
    environment: UncertainImpedance,
    cap: float,
    tol: float,
    prune: bool,
) -> tuple[NDArray, NDArray]:
    """Brackets of κ(ω) on a common grid, shape (..., n_omega)."""
    batch = Y.shape[:-3]
    n_pt, n_w = int(np.prod(batch)), omega.size
    pt = np.repeat(np.arange(n_pt), n_w)
    lo, hi = _kappa_pairs(
        Y.reshape(n_pt * n_w, 2, 2),
        np.tile(omega, n_pt),
        pt,
        n_pt,
        operator,
        environment,
        cap,
        tol,
        prune,
    )
    return lo.reshape(*batch, n_w), hi.reshape(*batch, n_w)


def _refine(
    prob: _Problem,
    omega: NDArray,
    hi: NDArray,
    operator: UncertainImpedance,
    environment: UncertainImpedance,
    cap: float,
    tol: float,
) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """Zoom on each two-port's critical frequency between its grid neighbours.

    Returns the refined (κ upper, κ lower at the critical frequency, ω*, Y(jω*)) per two-port.
    """
    batch = hi.shape[:-1]
    n_pt = int(np.prod(batch))
    h = np.where(np.isnan(hi), np.inf, hi).reshape(n_pt, omega.size)
    j = np.argmin(h, axis=1)
    k_best = h[np.arange(n_pt), j]
    w_best = omega[j]
    w_left = omega[np.maximum(j - 1, 0)]
    w_right = omega[np.minimum(j + 1, omega.size - 1)]
    k_low = k_best.copy()
    for _ in range(REFINE_ROUNDS):
        active = np.flatnonzero(np.isfinite(k_best) & (w_right > w_left * (1 + tol)))
        if not active.size:
            break
        frac = np.linspace(0.0, 1.0, 9)[1:-1]
        cand = w_left[active, None] * (w_right[active] / w_left[active])[:, None] ** frac
        full = np.zeros((n_pt, cand.shape[1]))
        full[active] = cand
        Yc = prob.response_at(np.where(full > 0, full, 1.0).reshape(*batch, -1))
        Yc = Yc.reshape(n_pt, -1, 2, 2)[active]
        pt = np.repeat(active, cand.shape[1])
        lo_c, hi_c = _kappa_pairs(
            Yc.reshape(-1, 2, 2),
            cand.ravel(),
            pt,
            n_pt,
            operator,
            environment,
            cap,
            tol,
            True,
            start=k_best,
        )
        hi_c = np.where(np.isnan(hi_c), np.inf, hi_c).reshape(active.size, -1)
        lo_c = lo_c.reshape(active.size, -1)
        # Candidate list per two-port: left end, the new points, right end; the old best sits
        # between two new points or at an end and is kept unless beaten.
        grid_w = np.concatenate([w_left[active, None], cand, w_right[active, None]], axis=1)
        grid_k = np.concatenate(
            [np.full((active.size, 1), np.inf), hi_c, np.full((active.size, 1), np.inf)], axis=1
        )
        i = np.argmin(grid_k, axis=1)
        improved = grid_k[np.arange(active.size), i] < k_best[active]
        a = active[improved]
        ii = i[improved]
        k_best[a] = grid_k[improved, ii]
        k_low[a] = lo_c[improved, ii - 1]
        w_best[a] = grid_w[improved, ii]
        # New bracket: the sampled neighbours of the best point (a candidate, or the old best
        # lying between two candidates).
        below = np.sum(grid_w < w_best[active, None], axis=1) - 1
        above = np.sum(grid_w <= w_best[active, None], axis=1)
        rows = np.arange(active.size)
        w_left[active] = grid_w[rows, np.clip(below, 0, grid_w.shape[1] - 1)]
        w_right[active] = grid_w[rows, np.clip(above, 0, grid_w.shape[1] - 1)]
    Ybest = prob.response_at(np.where(np.isfinite(w_best), w_best, 1.0).reshape(*batch, 1))
    return (
        k_best.reshape(batch),
        k_low.reshape(batch),
        w_best.reshape(batch),
        Ybest.reshape(*batch, 2, 2),
    )


def _positive_roots(a2: NDArray, a1: NDArray, a0: NDArray) -> list[NDArray]:
    with np.errstate(invalid="ignore", divide="ignore"):
        disc = a1**2 - 4 * a2 * a0
        sq = np.sqrt(np.where(disc >= 0, disc, np.nan))
        quad = np.abs(a2) > 0
        r1 = np.where(quad, (-a1 - sq) / (2 * a2), -a0 / a1)
        r2 = np.where(quad, (-a1 + sq) / (2 * a2), np.nan)
    return [np.where(np.isfinite(r) & (r > 0), r, np.inf) for r in (r1, r2)]


def _parameters(z: NDArray, omega: NDArray, imp: UncertainImpedance) -> dict[str, NDArray]:
    """Split Z(jω) into (m, c, k) with the same normalized deviation for m and k."""
    (mn, _, kn), (md, _, kd) = imp.nominal, imp.deviation
    with np.errstate(invalid="ignore", divide="ignore"):
        width = md * omega + kd / omega
        t = np.where(width > 0, (z.imag - (mn * omega - kn / omega)) / width, 0.0)
    return {"m": mn + t * md, "c": z.real, "k": kn - t * kd}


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
    bilinear[..., 2, 2] = CB[..., 0, 0] * CB[..., 1, 1] - CB[..., 0, 1] * CB[..., 1, 0]
    limit = _Multilinear(np.ones(batch), linear_o, linear_e, bilinear)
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
        np.where(kappa0 <= kappa_inf, "zero frequency", "infinite frequency"),
        np.where(upper >= cap, "mass", ""),
    )
    w_crit = np.where(
        capped == "",
        w_star,
        np.where(capped == "zero frequency", 0.0, np.where(capped == "mass", np.nan, np.inf)),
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
    twoport: TwoPort | control.LTI | FrequencyResponse | control.FrequencyResponseData | ArrayLike,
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
    twoport : TwoPort, python-control 2x2 LTI, FrequencyResponse or FrequencyResponseData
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
    axis_used = axis if isinstance(twoport, TwoPort) else None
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
        prob = _Problem(fr.data, w, None, None, "stated", False)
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
        stable, _, zero_end = _nominal(prob.realization, operator, environment, _expansion(prob))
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
    lo, hi = _kappa_search(prob.Y, w, operator, environment, cap, tol_b, prune)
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
            return _kappa_pairs(
                Yq, points, owner, best.size, operator, environment, cap, tol_b, True, start=best
            )

        cs, covered = _certified_search(
            prob, idx, w, low, start, evaluate, operator, environment, gap=gap
        )
        covered_low = bool(np.all(covered))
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
        k_ref, k_ref_low, w_ref, _ = _refine(prob, w, hi, operator, environment, cap, tol_b)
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
    det = Yc[..., 0, 0] * Yc[..., 1, 1] - Yc[..., 0, 1] * Yc[..., 1, 0]
    (co, ao, bo), (ce, ae, be) = operator.rectangle(wc.ravel()), environment.rectangle(wc.ravel())
    shape = np.shape(wc)
    rect = [x.reshape(shape) for x in (co, ao, bo, ce, ae, be)]
    witness, zo, ze = zero_witness(
        Yc[..., 0, 0],
        Yc[..., 1, 1],
        det,
        *_sides(rect[0], rect[1], rect[2], upper),
        *_sides(rect[3], rect[4], rect[5], upper),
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
        capped_by=_scalar(np.where(unstable, "unstable nominal", capped)),
        grid_limited=grid_limited,
        certified=_scalar(certified),
        band=band,
        notes=tuple(notes)
        + (
            ()
            if np.all(witness | (capped != "") | ~stable)
            else ("no destabilizing witness found at some points",)
        ),
    )


def complementary_stability(
    twoport: TwoPort | control.LTI,
    operator: UncertainImpedance,
    environment: UncertainImpedance,
    omega: ArrayLike | None = None,
    *,
    axis: int | str | None = None,
    extend: bool = True,
) -> bool | NDArray:
    """Whether the margin is ≥ 1 (eq. 2.11), decided over all frequencies.

    Stable nominal loop, no zero of det(I + Y Z) on the unscaled boxes at any frequency in
    [ε, ∞) — the grid's points tested exactly, the rest excluded by the certified interval
    search at κ = 1, which starts where the expansion at s = 0 stops deciding the low band
    (the band then reaches down to 0; docs/robust.md, "Integrating regulators") — no real
    pole through s = 0, none through ∞, and no mass reaching zero inside the boxes. Points
    the search cannot close (a margin of exactly 1 to floating-point resolution) count as not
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
    axis_used = axis if isinstance(twoport, TwoPort) else None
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
    stable, _, zero_end = _nominal(prob.realization, operator, environment, _expansion(prob))
    batch = prob.Y.shape[:-3]
    n = int(np.prod(batch))
    wi = np.tile(np.arange(w.size), n)
    ro, re = operator.rectangle(w), environment.rectangle(w)
    zero = _decide(
        prob.Y.reshape(-1, 2, 2),
        tuple(r[wi] for r in ro),
        tuple(r[wi] for r in re),
        np.ones(wi.size),
    ).reshape(*batch, w.size)
    kappa0 = zero_end.kappa(operator, environment)
    kappa_inf = _infinite_frequency(prob.realization, operator, environment, batch)
    cap = min(operator.mass_limit, environment.mass_limit)
    out = np.broadcast_to(stable, batch) & ~zero.any(axis=-1)
    out &= (kappa0 >= 1.0) & (kappa_inf >= 1.0) & (cap >= 1.0)
    todo = np.flatnonzero(out.ravel())
    if todo.size:

        def evaluate(
            form: ModalForm | FactoredModalForm, owner: NDArray, points: NDArray, best: NDArray
        ) -> tuple[NDArray, NDArray]:
            Yq = form.at(owner, points)
            z = _decide(
                Yq, operator.rectangle(points), environment.rectangle(points), np.ones(points.size)
            )
            return np.zeros(points.size), np.where(z, 1.0 - 1e-3, np.inf)

        tol = 1e-9
        cs, _ = _certified_search(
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
        # A two-port the search cannot close (margin within rounding of 1) counts as not
        # complementary stable: the verdict never errs on the optimistic side.
        verdict = cs.certified & (cs.upper >= 1.0)
        flat_out = out.ravel().copy()
        flat_out[todo] = verdict
        out = flat_out.reshape(batch)
    return _scalar(out)
