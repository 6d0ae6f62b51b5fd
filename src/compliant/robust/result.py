"""The result of a robust-stability margin (seed 000, eq. 2.11): bounds, critical frequency,
destabilizing values, what limited it and what the verdict covers."""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from compliant._validation import freeze_arrays
from compliant.errors import (
    ShapeError,
)

__all__ = ["CappedBy", "RobustStabilityMargin", "Verdict", "margin_verdict"]


class CappedBy(StrEnum):
    """What bounds a margin (:attr:`RobustStabilityMargin.capped_by`).

    Members compare equal to their values, so arrays of ``capped_by`` hold these strings.
    """

    #: A destabilizing operator and environment at ``critical_frequency``.
    CROSSING = ""
    #: A mass of the scaled boxes reaches zero first (the loop's degree would change).
    MASS = "mass"
    #: A real closed-loop pole crosses s = 0.
    ZERO_FREQUENCY = "zero frequency"
    #: Closed-loop roots escape through s = ∞.
    INFINITE_FREQUENCY = "infinite frequency"
    #: The nominal loop is unstable: there is no margin.
    UNSTABLE_NOMINAL = "unstable nominal"


class Verdict(StrEnum):
    """What a margin result establishes about complementary stability (eq. 2.11).

    Members compare equal to their values (:func:`margin_verdict`).
    """

    #: The nominal loop is unstable.
    NOMINALLY_UNSTABLE = "nominally unstable"
    #: No operator and environment of the unscaled boxes destabilize the loop at any frequency
    #: of (0, ∞), nor at s = 0 or s = ∞: certified, with the band below the grid decided.
    COMPLEMENTARY_STABLE = "complementary stable"
    #: A destabilizing pair inside the unscaled boxes was found and verified (upper < 1).
    NOT_COMPLEMENTARY_STABLE = "not complementary stable"
    #: No destabilizing pair on the frequencies analysed (lower ≥ 1), but these do not cover
    #: (0, ∞): a grid, or a certified band that starts above 0. Not robust stability.
    STABLE_ON_BAND_ONLY = "stable on the analysed band only"
    #: The bounds bracket 1.
    UNDECIDED = "undecided"


def margin_verdict(
    *,
    nominal_stable: bool | ArrayLike,
    lower: float | ArrayLike,
    upper: float | ArrayLike,
    certified: bool | ArrayLike,
    band_closed: bool | ArrayLike,
) -> Verdict | NDArray:
    """The verdict of a margin: the one rule every report of complementary stability uses.

    Complementary stable only where the nominal loop is stable, the certified search closed
    with a lower bound ≥ 1, and the analysed band is the whole axis (0, ∞) (``band_closed``);
    not complementary stable wherever a verified destabilizing pair lies inside the unscaled
    boxes (upper < 1); stable on the analysed band only where lower ≥ 1 holds on a band that
    is not (0, ∞) or on a grid; undecided otherwise.

    Parameters
    ----------
    nominal_stable, certified, band_closed : bool or array_like of bool
        Per two-port: nominal loop stable; certified search closed; verdict band (0, ∞).
    lower, upper : float or array_like
        Bounds of the margin κ (dimensionless).

    Returns
    -------
    Verdict or ndarray of str
        A :class:`Verdict` for scalar inputs, else an array of their values (broadcast shape).
    """
    stable, lo, up, cert, closed = np.broadcast_arrays(
        np.asarray(nominal_stable, dtype=bool),
        np.asarray(lower, dtype=float),
        np.asarray(upper, dtype=float),
        np.asarray(certified, dtype=bool),
        np.asarray(band_closed, dtype=bool),
    )
    out = np.full(stable.shape, str(Verdict.UNDECIDED), dtype="<U32")
    out[lo >= 1.0] = Verdict.STABLE_ON_BAND_ONLY
    out[(lo >= 1.0) & cert & closed] = Verdict.COMPLEMENTARY_STABLE
    out[up < 1.0] = Verdict.NOT_COMPLEMENTARY_STABLE
    out[~stable] = Verdict.NOMINALLY_UNSTABLE
    return Verdict(str(out)) if out.ndim == 0 else out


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
    capped_by : CappedBy, or ndarray of its values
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
    band_closed : bool or ndarray
        Per two-port: the certified search closed over the whole axis (0, ∞), the band below
        the grid decided at s = 0. Only there can the verdict be complementary stable.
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
    band_closed: bool | NDArray = False
    notes: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        freeze_arrays(self)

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
        closed = bool(pick(self.band_closed))
        verdict = self.verdict if np.ndim(self.verdict) == 0 else Verdict(str(pick(self.verdict)))
        lo, hi = (0.0, np.inf) if closed else self.band
        lines = [_headline(verdict, lo, hi, np.size(self.omega), certified)]
        if stable:
            where = (
                "On the analysed band only, it" if verdict == Verdict.STABLE_ON_BAND_ONLY else "It"
            )
            lines.append(
                f"-- {where} tolerates up to {100 * lower:.4g}% of the modelled uncertainty "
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
                    CappedBy.MASS: "a mass of the scaled boxes reaches zero (the loop's degree "
                    "changes)",
                    CappedBy.ZERO_FREQUENCY: "a real closed-loop pole crosses s = 0",
                    CappedBy.INFINITE_FREQUENCY: "closed-loop roots escape through s = ∞",
                }.get(capped, capped)
                lines.append(f"-- The margin is limited because {what}.")
        if self.grid_limited:
            lines.append(
                f"-- Grid-limited: decided on {np.size(self.omega)} frequencies in "
                f"[{lo:.3g}, {hi:.3g}] rad/s only; a critical frequency between them can be missed."
            )
        elif certified and closed:
            lines.append("-- Certified over every frequency of (0, ∞) rad/s, s = 0 and s = ∞.")
        elif certified:
            lines.append(
                f"-- Certified over every frequency of [{lo:.3g}, ∞) rad/s only: below "
                f"{lo:.3g} rad/s no pole crossing is excluded except the real one through s = 0."
            )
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
            certified, band_closed, verdict, complementary_stable, capped_by, the
            destabilizing values (SI units in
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
            "band_closed": (dims, np.broadcast_to(self.band_closed, shape)),
            "verdict": (dims, np.broadcast_to(np.asarray(self.verdict, dtype=str), shape)),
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
    def verdict(self) -> Verdict | NDArray:
        """What the result establishes (:func:`margin_verdict`)."""
        return margin_verdict(
            nominal_stable=self.nominal_stable,
            lower=self.lower,
            upper=self.upper,
            certified=np.asarray(self.certified) & (not self.grid_limited),
            band_closed=np.asarray(self.band_closed) & (not self.grid_limited),
        )

    @property
    def complementary_stable(self) -> bool | NDArray:
        """The verdict is complementary stable (eq. 2.11): certified over (0, ∞) with a lower
        bound ≥ 1 and a stable nominal loop. False on a grid or a band that is not (0, ∞),
        whatever the margin there (:attr:`verdict` says what holds)."""
        out = np.asarray(self.verdict) == Verdict.COMPLEMENTARY_STABLE
        return bool(out) if out.ndim == 0 else out


def _headline(verdict: Verdict, lo: float, hi: float, n_omega: int, certified: bool) -> str:
    """The first line of :meth:`RobustStabilityMargin.summary`."""
    if verdict == Verdict.NOMINALLY_UNSTABLE:
        return "The nominal loop is unstable: there is no robust-stability margin."
    if verdict == Verdict.COMPLEMENTARY_STABLE:
        return "The loop is robustly stable for the modelled uncertainty."
    if verdict == Verdict.NOT_COMPLEMENTARY_STABLE:
        return "The loop is NOT robustly stable for the modelled uncertainty."
    if verdict == Verdict.UNDECIDED:
        return "Robust stability is undecided: the bounds bracket 1."
    if certified:
        return (
            f"No verdict on robust stability: stable for the modelled uncertainty on "
            f"[{lo:.3g}, ∞) rad/s only; below {lo:.3g} rad/s it is not decided."
        )
    return (
        f"No verdict on robust stability: stable for the modelled uncertainty on the "
        f"{n_omega} frequencies analysed in [{lo:.3g}, {hi:.3g}] rad/s only, not between or "
        "beyond them."
    )
