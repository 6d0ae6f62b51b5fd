"""Gain scheduling from a study: the optimal admittance gain against the Cartesian compliance.

Seed 000, §2.6: the Cartesian compliance J K_θ⁻¹ Jᵀ (eq. 2.36, K_θ = I) along the axis normal
to the interaction surface is the configuration-dependent variable; the optimal β_o/c_v found
at each configuration is fitted linearly against it (Fig. 2.14) and m_v/c_v is kept at the
common optimum (the seed: the hardware limit). :func:`fit_gain_schedule` makes the
:class:`GainSchedule` from a study's optima; :func:`verify_gain_schedule` checks it rather
than assuming it: the scheduled regulator must be complementary stable (certified margin
lower bound ≥ 1) at every configuration of the study and between successive ones, and where it
is not, the gain is scaled down until it is.
"""

from __future__ import annotations

import itertools
import json
import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, replace
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from compliant.controllers import Admittance
from compliant.errors import (
    GridLimitedWarning,
    ScheduleError,
    StudySpecError,
    UnstableNominalLoopError,
)
from compliant.robots import ElasticJointRobot
from compliant.robust import robust_stability_margin
from compliant.study.evaluate import robot_at
from compliant.study.results import StudyResults
from compliant.study.spec import TRANSLATIONAL_AXES, ParameterGrid, RobotSpec, StudySpec
from compliant.study.store import atomic_write
from compliant.twoport import TwoPort

__all__ = [
    "SCHEDULE_FORMAT",
    "GainSchedule",
    "ScheduleCheck",
    "evaluated_time_constant",
    "fit_gain_schedule",
    "verify_gain_schedule",
]

#: Version of the schedule's JSON form.
SCHEDULE_FORMAT = 1
#: Gain factors tried when the schedule is backed off at a configuration (1, 0.98, …, 0.02).
BACKOFF_FACTORS = 1.0 - 0.02 * np.arange(50)


@lru_cache(maxsize=4)
def _robot(spec: RobotSpec) -> ElasticJointRobot:
    return spec.build()


@dataclass(frozen=True, kw_only=True)
class GainSchedule:
    """A linear admittance gain schedule in the Cartesian compliance (seed 000, §2.6.1).

    β_o/c_v = ``backoff`` · (``intercept`` + ``slope`` · C) and
    m_v/c_v = max(``time_constant`` + ``time_constant_slope`` · C, ``min_time_constant``), with
    C the compliance of the end-effector port along ``axis`` at the configuration (eq. 2.36,
    K_θ = I). The seed keeps m_v/c_v constant (``time_constant_slope`` = 0).

    Parameters
    ----------
    robot : RobotSpec
        The robot whose compliance schedules the gain.
    axis : {"x", "y", "z"}
        The axis of the compliance (and of the study's optima).
    slope : float
        Fitted slope of β_o/c_v in C ((m/(N·s)) per (m/N)).
    intercept : float
        Fitted β_o/c_v at C = 0 (m/(N·s)).
    time_constant : float
        m_v/c_v at C = 0 (s); with ``time_constant_slope`` = 0 the constant m_v/c_v, > 0.
    compliance_range : tuple of float
        (low, high) compliance the fit covers (m/N); outside it the schedule does not apply.
    r_squared : float
        Coefficient of determination of the fit.
    backoff : float
        Factor in (0, 1] on the fitted gain, from :func:`verify_gain_schedule`; 1 if none.
    time_constant_slope : float
        Slope of m_v/c_v in C (s per (m/N)); 0 for a constant time constant.
    min_time_constant : float
        The hardware limit (s) below which m_v/c_v is not scheduled, ≥ 0.
    fit_compliance, fit_gain : tuple of float
        The (compliance, optimal β_o/c_v) points the line was fitted to.
    fit_configurations : tuple of str
        Their configuration names.
    amplification : float, optional
        β = β_o/β_e of the study (dimensionless, > 0): the environment regulator is
        G_e = G_o/β (§2.5.2). Needed to run the schedule on a controller
        (:mod:`compliant.study.export`).

    Raises
    ------
    ScheduleError
        If a field is out of range.
    """

    robot: RobotSpec
    axis: str
    slope: float
    intercept: float
    time_constant: float
    compliance_range: tuple[float, float]
    r_squared: float
    backoff: float = 1.0
    time_constant_slope: float = 0.0
    min_time_constant: float = 0.0
    fit_compliance: tuple[float, ...] = ()
    fit_gain: tuple[float, ...] = ()
    fit_configurations: tuple[str, ...] = ()
    amplification: float | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.robot, RobotSpec):
            raise ScheduleError(f"robot must be a RobotSpec, got {self.robot!r}")
        if self.axis not in TRANSLATIONAL_AXES:
            raise ScheduleError(f"axis must be one of {TRANSLATIONAL_AXES}, got {self.axis!r}")
        for name in (
            "slope",
            "intercept",
            "time_constant",
            "time_constant_slope",
            "min_time_constant",
            "r_squared",
            "backoff",
        ):
            value = getattr(self, name)
            if (
                isinstance(value, bool)
                or not isinstance(value, int | float)
                or not math.isfinite(value)
            ):
                raise ScheduleError(f"{name} must be a finite number, got {value!r}")
            object.__setattr__(self, name, float(value))
        if self.min_time_constant < 0:
            raise ScheduleError(
                f"min_time_constant must be >= 0 (s), got {self.min_time_constant!r}"
            )
        if self.time_constant_slope == 0 and max(self.time_constant, self.min_time_constant) <= 0:
            raise ScheduleError(f"time_constant must be > 0 (s), got {self.time_constant!r}")
        if not 0 < self.backoff <= 1:
            raise ScheduleError(f"backoff must lie in (0, 1], got {self.backoff!r}")
        lo, hi = (float(x) for x in self.compliance_range)
        if not (math.isfinite(lo) and math.isfinite(hi) and 0 <= lo <= hi):
            raise ScheduleError(
                f"compliance_range must be 0 <= low <= high, got {self.compliance_range!r}"
            )
        object.__setattr__(self, "compliance_range", (lo, hi))
        if not (len(self.fit_compliance) == len(self.fit_gain) == len(self.fit_configurations)):
            raise ScheduleError("fit_compliance, fit_gain and fit_configurations differ in length")
        if self.amplification is not None:
            beta = self.amplification
            if isinstance(beta, bool) or not isinstance(beta, int | float) or not beta > 0:
                raise ScheduleError(f"amplification must be a number > 0, got {beta!r}")
            if not math.isfinite(beta):
                raise ScheduleError(f"amplification must be finite, got {beta!r}")
            object.__setattr__(self, "amplification", float(beta))

    # -- use ------------------------------------------------------------------------------

    def compliance(self, q: ArrayLike) -> float:
        """Compliance of the end-effector port along :attr:`axis` at ``q`` (m/N, eq. 2.36).

        Parameters
        ----------
        q : array_like, shape (n,)
            Configuration (rad).
        """
        k = TRANSLATIONAL_AXES.index(self.axis)
        return float(_robot(self.robot).cartesian_compliance(q)[k, k])

    def gain(self, compliance: ArrayLike) -> NDArray:
        """Scheduled β_o/c_v (m/(N·s)) at compliances inside the range of validity.

        Parameters
        ----------
        compliance : array_like
            Compliance along :attr:`axis` (m/N).

        Raises
        ------
        ScheduleError
            If a compliance lies outside :attr:`compliance_range` (with a relative slack of
            1e-9), or the scheduled gain is not positive there.
        """
        c = np.asarray(compliance, dtype=float)
        lo, hi = self.compliance_range
        slack = 1e-9 * max(hi, 1e-300)
        if np.any(~np.isfinite(c)) or np.any(c < lo - slack) or np.any(c > hi + slack):
            raise ScheduleError(
                f"compliance {c.tolist()} m/N lies outside the schedule's range of validity "
                f"[{lo:.6g}, {hi:.6g}] m/N"
            )
        g = self.backoff * (self.intercept + self.slope * c)
        if np.any(g <= 0):
            raise ScheduleError(
                f"the scheduled gain is not positive at compliance {c.tolist()} m/N"
            )
        return g

    def time_constant_at(self, compliance: ArrayLike) -> NDArray:
        """Scheduled m_v/c_v (s) at compliances inside the range of validity.

        Parameters
        ----------
        compliance : array_like
            Compliance along :attr:`axis` (m/N).

        Raises
        ------
        ScheduleError
            If a compliance lies outside :attr:`compliance_range`, or the scheduled time
            constant is not positive there.
        """
        self.gain(compliance)  # the range check
        c = np.asarray(compliance, dtype=float)
        tau = np.maximum(self.time_constant + self.time_constant_slope * c, self.min_time_constant)
        if np.any(tau <= 0):
            raise ScheduleError(
                f"the scheduled time constant is not positive at compliance {compliance!r} m/N"
            )
        return tau

    def regulator_at(self, q: ArrayLike) -> Admittance:
        """The scheduled admittance at configuration ``q`` (eq. 2.29).

        Parameters
        ----------
        q : array_like, shape (n,)
            Configuration (rad).

        Raises
        ------
        ScheduleError
            If the compliance at ``q`` lies outside the range of validity.
        """
        c = self.compliance(q)
        return Admittance(gain=float(self.gain(c)), time_constant=float(self.time_constant_at(c)))

    # -- JSON -----------------------------------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        """The schedule as JSON-compatible data."""
        return {
            "format": SCHEDULE_FORMAT,
            "structure": "admittance",
            "axis": self.axis,
            "slope": self.slope,
            "intercept": self.intercept,
            "time_constant": self.time_constant,
            "time_constant_slope": self.time_constant_slope,
            "min_time_constant": self.min_time_constant,
            "compliance_range": list(self.compliance_range),
            "r_squared": self.r_squared,
            "backoff": self.backoff,
            "amplification": self.amplification,
            "fit": {
                "configurations": list(self.fit_configurations),
                "compliance": list(self.fit_compliance),
                "gain": list(self.fit_gain),
            },
            "robot": self.robot.to_dict(),
        }

    def save(self, path: str | Path) -> Path:
        """Write the schedule as JSON (atomically).

        Parameters
        ----------
        path : str or Path
            The file.
        """
        p = Path(path)
        text = json.dumps(self.to_dict(), indent=1, ensure_ascii=False) + "\n"
        atomic_write(p, lambda f: f.write(text.encode("utf-8")))
        return p

    @classmethod
    def load(cls, path: str | Path) -> GainSchedule:
        """Read a schedule written by :meth:`save`.

        Parameters
        ----------
        path : str or Path
            The file.

        Raises
        ------
        ScheduleError
            If the file cannot be read or is not a schedule of this format.
        """
        try:
            data = json.loads(Path(path).read_text(encoding="utf-8"))
            if data.get("format") != SCHEDULE_FORMAT or data.get("structure") != "admittance":
                raise ScheduleError(
                    f"{path} is not an admittance gain schedule of format {SCHEDULE_FORMAT}"
                )
            robot = data["robot"]
            gains = robot.get("gains")
            frames = robot.get("frames")
            return cls(
                robot=RobotSpec(
                    model=robot["model"],
                    urdf=robot.get("urdf"),
                    stiffness=robot.get("stiffness"),
                    damping=robot.get("damping"),
                    rotor_inertia=robot.get("rotor_inertia"),
                    gains=None if gains is None else tuple(gains[n] for n in RobotSpec.GAIN_NAMES),
                    frames=None
                    if frames is None
                    else tuple(frames[n] for n in RobotSpec.FRAME_NAMES),
                ),
                axis=data["axis"],
                slope=data["slope"],
                intercept=data["intercept"],
                time_constant=data["time_constant"],
                time_constant_slope=data["time_constant_slope"],
                min_time_constant=data["min_time_constant"],
                compliance_range=tuple(data["compliance_range"]),
                r_squared=data["r_squared"],
                backoff=data["backoff"],
                fit_compliance=tuple(data["fit"]["compliance"]),
                fit_gain=tuple(data["fit"]["gain"]),
                fit_configurations=tuple(data["fit"]["configurations"]),
                amplification=data.get("amplification"),
            )
        except (OSError, ValueError, KeyError, TypeError, AttributeError, StudySpecError) as err:
            if isinstance(err, ScheduleError):
                raise
            raise ScheduleError(f"{path} is not a readable gain schedule: {err!r}") from None


def fit_gain_schedule(
    results: StudyResults,
    *,
    structure: str = "admittance",
    axis: str = "z",
    schedule_time_constant: bool = False,
) -> GainSchedule:
    """Fit the optimal β_o/c_v of a study linearly against the compliance (Fig. 2.14).

    Parameters
    ----------
    results : StudyResults
        A study with an admittance structure evaluated at several configurations.
    structure : str
        Name of the admittance structure in the study.
    axis : {"x", "y", "z"}
        The axis whose optima and compliance are used.
    schedule_time_constant : bool
        Also fit m_v/c_v linearly in the compliance (by default it is constant, as in the
        seed).

    Returns
    -------
    GainSchedule
        Least-squares line through (compliance, optimal gain) of every configuration with an
        optimum; the time constant is :func:`evaluated_time_constant` of the optima (one that
        the study evaluated at every configuration), or its own line with
        ``schedule_time_constant``, never below the study's hardware limit; the range of
        validity is the fitted compliances' span.

    Raises
    ------
    ScheduleError
        If the structure is not an admittance, or fewer than two configurations have an
        optimum (or all share one compliance).
    """
    spec = results.spec
    try:
        kind = spec.structure(structure).type
    except StudySpecError as err:
        raise ScheduleError(str(err)) from None
    if kind != "admittance":
        raise ScheduleError(
            f"a gain schedule needs the admittance structure, {structure!r} is {kind}"
        )
    table = results.optimum
    rows = table[(table.structure == structure) & (table.axis == axis) & (table.level >= 0)]
    if len(rows) < 2 or rows.compliance.nunique() < 2:
        raise ScheduleError(
            f"{len(rows)} configurations have an optimum along {axis!r}: a line needs two with "
            "different compliances"
        )
    c = rows.compliance.to_numpy(dtype=float)
    g = rows.gain.to_numpy(dtype=float)
    slope, intercept = np.polyfit(c, g, 1)
    residual = g - (intercept + slope * c)
    total = np.sum((g - g.mean()) ** 2)
    r2 = 1.0 - float(np.sum(residual**2) / total) if total > 0 else 1.0
    taus = rows.time_constant.to_numpy(dtype=float)
    tau_slope = 0.0
    if schedule_time_constant:
        tau_slope, tau = (float(x) for x in np.polyfit(c, taus, 1))
    else:
        tau = evaluated_time_constant(spec.structure(structure).grids["time_constant"], taus)
    return GainSchedule(
        robot=spec.robot,
        axis=axis,
        slope=float(slope),
        intercept=float(intercept),
        time_constant=tau,
        time_constant_slope=tau_slope,
        min_time_constant=spec.min_time_constant,
        compliance_range=(float(c.min()), float(c.max())),
        r_squared=r2,
        fit_compliance=tuple(float(x) for x in c),
        fit_gain=tuple(float(x) for x in g),
        fit_configurations=tuple(str(x) for x in rows.configuration),
        amplification=spec.amplification,
    )


def evaluated_time_constant(grid: ParameterGrid, optima: ArrayLike) -> float:
    """The constant m_v/c_v of a schedule: a value the study evaluated at every configuration.

    The optimal m_v/c_v common to every configuration when they agree; otherwise the value of
    the level-0 grid (evaluated at every configuration) nearest, in the grid's scale, to the
    median of the optima in that scale. The median of two differing optima would be a value
    evaluated nowhere. The schedule is verified at the configurations either way
    (:func:`verify_gain_schedule`).

    Parameters
    ----------
    grid : ParameterGrid
        The structure's ``time_constant`` grid (s).
    optima : array_like
        The optimal m_v/c_v of each configuration (s).

    Returns
    -------
    float
        m_v/c_v (s).
    """
    taus = np.asarray(optima, dtype=float)
    if np.all(taus == taus[0]):
        return float(taus[0])
    values = grid.values()
    centre = np.median(grid.forward(taus))
    return float(values[np.argmin(np.abs(grid.forward(values) - centre))])


@dataclass(frozen=True, kw_only=True)
class ScheduleCheck:
    """The verification of a gain schedule (see :func:`verify_gain_schedule`).

    Attributes
    ----------
    schedule : GainSchedule
        The schedule checked (its ``backoff`` as given).
    verified : GainSchedule
        The schedule with the ``backoff`` that makes every checked configuration complementary
        stable (equal to ``schedule`` when no back-off was needed).
    names : tuple of str
        The checked configurations: the study's, and ``"a|b"`` halfway (in joint space)
        between successive ones.
    compliance, gain, time_constant, margin, margin_lower : ndarray
        At each checked configuration, with ``schedule``: compliance (m/N), scheduled gain
        (m/(N·s)) and time constant (s), margin and its certified lower bound (0 when
        nominally unstable).
    stable : ndarray of bool
        Complementary stable as verified (nominally stable, certified, lower bound ≥ 1).
    required : ndarray
        The largest factor of :data:`BACKOFF_FACTORS` at which the configuration (and every
        smaller factor tried) is verified complementary stable; 1 where ``stable``, 0 where no
        factor is.
    """

    schedule: GainSchedule
    verified: GainSchedule
    names: tuple[str, ...]
    compliance: NDArray
    gain: NDArray
    time_constant: NDArray
    margin: NDArray
    margin_lower: NDArray
    stable: NDArray
    required: NDArray

    @property
    def backoff(self) -> float:
        """The factor applied to the schedule's gain (1 when none was needed)."""
        return self.verified.backoff / self.schedule.backoff


def _verified_stable(
    spec: StudySpec, q: NDArray, gains: NDArray, time_constant: float, axis: str
) -> tuple[NDArray, NDArray, NDArray]:
    """(stable, margin, lower) of admittances with ``gains`` at ``q``, certified search."""
    twoport = TwoPort.from_robot(
        robot_at(spec.robot, q),
        q,
        regulator_o=Admittance(gain=np.asarray(gains, dtype=float), time_constant=time_constant),
        amplification=spec.amplification,
    )
    n = np.size(gains)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", GridLimitedWarning)
            m = robust_stability_margin(
                twoport, spec.operator, spec.environment, omega=spec.margin_omega, axis=axis
            )
    except UnstableNominalLoopError:
        return np.zeros(n, dtype=bool), np.zeros(n), np.zeros(n)
    lower = np.asarray(m.lower, dtype=float).reshape(n)
    stable = np.asarray(m.complementary_stable, dtype=bool).reshape(n)
    return stable, np.asarray(m.margin, dtype=float).reshape(n), lower


def verify_gain_schedule(
    schedule: GainSchedule,
    spec: StudySpec,
    configurations: Sequence[tuple[str, NDArray]],
    *,
    between: bool = True,
) -> ScheduleCheck:
    """Check that the scheduled admittance is complementary stable, backing it off where not.

    At every configuration (and, with ``between``, halfway in joint space between successive
    ones) the scheduled regulator's margin is computed with the certified search against the
    study's operator and environment boxes (eq. 2.11). Where it is not verified complementary
    stable, the factors of :data:`BACKOFF_FACTORS` are tried on the gain there (one batched
    margin call) and the largest factor stable together with every smaller one is recorded;
    the verified schedule carries the smallest of these factors. Configurations whose
    compliance lies outside the schedule's range are checked at the nearest end of the range.

    Parameters
    ----------
    schedule : GainSchedule
        The schedule.
    spec : StudySpec
        The study that supplies the boxes, the amplification and the margin grid.
    configurations : sequence of (str, ndarray)
        Named configurations (rad), in path order.
    between : bool
        Also check halfway between successive configurations.

    Returns
    -------
    ScheduleCheck

    Raises
    ------
    ScheduleError
        If even the smallest factor is not complementary stable somewhere.
    """
    points = list(configurations)
    if between:
        mids = [
            (f"{a}|{b}", 0.5 * (np.asarray(qa) + np.asarray(qb)))
            for (a, qa), (b, qb) in itertools.pairwise(points)
        ]
        points = [
            p for pair in zip(points, [*mids, None], strict=True) for p in pair if p is not None
        ]
    lo, hi = schedule.compliance_range
    names, comp, gain, taus, margin, lower, stable, required = ([] for _ in range(8))
    for name, q in points:
        c = float(np.clip(schedule.compliance(q), lo, hi))
        g = float(schedule.gain(c))
        tau = float(schedule.time_constant_at(c))
        ok, m, low = _verified_stable(spec, q, np.array([g]), tau, schedule.axis)
        factor = 1.0
        if not ok[0]:
            tried, _, _ = _verified_stable(spec, q, g * BACKOFF_FACTORS, tau, schedule.axis)
            # the largest factor stable together with every smaller one tried
            bad = np.flatnonzero(~tried[::-1])
            good = tried[::-1][: bad[0]] if bad.size else tried[::-1]
            factor = float(BACKOFF_FACTORS[::-1][good.size - 1]) if good.size else 0.0
        names.append(name)
        comp.append(c)
        gain.append(g)
        taus.append(tau)
        margin.append(float(m[0]))
        lower.append(float(low[0]))
        stable.append(bool(ok[0]))
        required.append(factor)
    required_arr = np.array(required)
    if np.any(required_arr == 0):
        where = [n for n, f in zip(names, required, strict=True) if f == 0]
        raise ScheduleError(
            f"no gain factor down to {BACKOFF_FACTORS[-1]:g} makes the schedule complementary "
            f"stable at {where}"
        )
    factor = float(required_arr.min())
    return ScheduleCheck(
        schedule=schedule,
        verified=replace(schedule, backoff=schedule.backoff * factor),
        names=tuple(names),
        compliance=np.array(comp),
        gain=np.array(gain),
        time_constant=np.array(taus),
        margin=np.array(margin),
        margin_lower=np.array(lower),
        stable=np.array(stable),
        required=required_arr,
    )
