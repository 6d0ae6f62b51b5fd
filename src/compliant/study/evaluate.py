"""Evaluation of one unit of a study: stability, margin and costs of a chunk of parameter sets.

One :class:`~compliant.twoport.TwoPort` holds the whole chunk (its regulators carry the chunk's
parameter arrays), so the margin (eq. 2.11), the frequency responses of C_β and C_T
(eqs. 2.23–2.24) and the step responses of C_I (eq. 2.25) are computed for the chunk at once.
"""

from __future__ import annotations

import warnings
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from compliant._threads import single_threaded
from compliant.errors import GridLimitedWarning, UnstableNominalLoopError
from compliant.robots import ElasticJointRobot
from compliant.robots.elastic_joint import ElasticJointLinearization
from compliant.robust import destabilizing_grid_frequency, robust_stability_margin
from compliant.robust.result import CappedBy
from compliant.study.spec import RobotSpec, StudySpec
from compliant.study.units import Unit
from compliant.twoport import TwoPort, performance_costs

__all__ = [
    "CAPPED_BY",
    "COST_FIELDS",
    "MARGIN_FIELDS",
    "RESULT_FIELDS",
    "SCREEN_FIELDS",
    "WITNESS_LEVEL",
    "evaluate_unit",
]

#: The scale of the boxes a margin unit first tests for a destabilizing pair on the analysis
#: grid (:func:`~compliant.robust.margin.destabilizing_grid_frequency`): below 1 by twice the
#: margin's relative bracket width (``tol`` = 1e-6), so a set decided by a pair found there is
#: not complementary stable by the same rule as with its margin (an upper bound < 1).
WITNESS_LEVEL = 1.0 - 2e-6

#: What bounds a margin (``capped_by`` of :class:`~compliant.robust.RobustStabilityMargin`),
#: by its code in the results.
CAPPED_BY = tuple(str(c) for c in CappedBy)
#: What a margin unit returns, one entry per parameter set (``evaluated``: True).
MARGIN_FIELDS = (
    "evaluated",
    "nominal_stable",
    "certified",
    "band_closed",
    "margin",
    "margin_lower",
    "margin_upper",
    "critical_frequency",
    "capped_by",
)
#: What a screening unit returns: the :data:`MARGIN_FIELDS` (``evaluated`` True where the
#: screening decided the set) and ``screened`` (True for every set).
SCREEN_FIELDS = (*MARGIN_FIELDS, "screened")
#: What a costs unit returns.
COST_FIELDS = ("C_beta", "C_T", "C_I")
#: The arrays of a fully evaluated set (a ``"full"`` unit returns all of them).
RESULT_FIELDS = (*MARGIN_FIELDS, *COST_FIELDS)


@lru_cache(maxsize=64)
def _robot(spec: RobotSpec, q: tuple[float, ...]) -> ElasticJointRobot:
    return spec.build_at(np.array(q))


@lru_cache(maxsize=64)
def _linearization(spec: RobotSpec, q: tuple[float, ...]) -> ElasticJointLinearization:
    return _robot(spec, q).linearize(np.array(q))


def robot_at(spec: RobotSpec, q: NDArray) -> ElasticJointRobot:
    """The robot of a spec at a configuration (:meth:`RobotSpec.build_at`: its gains may be
    designed there), built once per process and configuration."""
    return _robot(spec, tuple(float(x) for x in np.asarray(q).ravel()))


def evaluate_unit(spec: StudySpec, q: NDArray, unit: Unit) -> dict[str, NDArray]:
    """Nominal stability, robust stability margin and costs of every parameter set of a unit.

    A ``"full"`` unit returns all of :data:`RESULT_FIELDS`, a ``"margin"`` unit
    :data:`MARGIN_FIELDS` (the certified search of every set), a ``"screen"`` unit
    :data:`SCREEN_FIELDS` and a ``"costs"`` unit :data:`COST_FIELDS`. A set's margin does not
    depend on the other sets of its unit (the searches bracket each set on its own), so a set
    evaluated in a margin unit has the same bits as in a full one. A screening unit (asked for
    by a pruned evaluation) decides nominal stability and tests the analysis grid for a
    destabilizing pair of the boxes scaled by :data:`WITNESS_LEVEL`; a set with such a pair is
    not complementary stable — its ``margin`` and ``margin_lower`` are NaN, ``margin_upper``
    is :data:`WITNESS_LEVEL` and ``critical_frequency`` the pair's frequency. The sets it
    leaves open (nominally stable, no pair found) are ``evaluated`` False: only their
    certified search, in a margin unit, decides them.

    The operator regulator G_o has the unit's parameters (β_o = 1 in its gain) and the
    environment regulator is G_e = G_o/β with β = ``spec.amplification`` (§2.5.2). The margin
    is :func:`~compliant.robust.robust_stability_margin` against ``spec.operator`` and
    ``spec.environment`` (eq. 2.11) with the study's search; C_β and C_T are eqs. 2.23–2.24 on
    ``spec.cost_omega``; C_I is the ITAE (eq. 2.25) of the step response of Y_eo over the
    horizon τ, against its set point. The unit runs with one BLAS and OpenMP thread
    (``compliant._threads``), so its results are the same bits on every executor and machine
    load.

    Parameters
    ----------
    spec : StudySpec
        The study.
    q : ndarray, shape (n,)
        The unit's configuration (rad).
    unit : Unit
        The unit.

    Returns
    -------
    dict of str to ndarray, each of shape (unit.size,)
        ``evaluated`` (True), ``nominal_stable``, ``certified`` and ``band_closed`` (bool:
        the verdict covers (0, ∞),
        :attr:`~compliant.robust.RobustStabilityMargin.band_closed`); ``margin``,
        ``margin_lower`` and ``margin_upper`` (dimensionless, NaN for a nominally unstable
        loop, which has no margin);
        ``critical_frequency`` (rad/s, NaN when capped or unstable); ``capped_by`` (int8
        code into :data:`CAPPED_BY`); ``C_beta`` (–), ``C_T`` (m/(N·s)), ``C_I`` (m·s/N, ∞
        where a nominally unstable response overflows, NaN where Y_eo has no set point:
        :func:`~compliant.twoport.performance_costs` with the study's ``itae_reference``).
    """
    with single_threaded():
        return _evaluate(spec, q, unit)


def _twoport(spec: StudySpec, q: NDArray, unit: Unit, rows: NDArray | None = None) -> TwoPort:
    """The two-port of a unit's sets (those of ``rows`` only, if given), G_e = G_o/β, on the
    process's one linearization of the configuration (its bases are shared)."""
    params = unit.parameters if rows is None else {k: v[rows] for k, v in unit.parameters.items()}
    regulator = spec.structure(unit.structure).regulator(params)
    return TwoPort(
        linearization=_linearization(spec.robot, tuple(float(x) for x in np.asarray(q).ravel())),
        regulator_o=regulator,
        regulator_e=regulator.scaled(1.0 / spec.amplification),
    )


def _evaluate(spec: StudySpec, q: NDArray, unit: Unit) -> dict[str, NDArray]:
    """:func:`evaluate_unit` with the thread count already fixed."""
    out: dict[str, NDArray] = {}
    if unit.kind == "full":
        twoport = _twoport(spec, q, unit)
        out.update(_margins(spec, twoport, unit.size, unit.axis))
    elif unit.kind == "margin":
        out.update(_margins(spec, _twoport(spec, q, unit), unit.size, unit.axis))
    elif unit.kind == "screen":
        out.update(_screened(spec, q, unit))
    if unit.kind in ("full", "costs"):
        twoport = twoport if unit.kind == "full" else _twoport(spec, q, unit)
        out.update(
            performance_costs(
                twoport,
                unit.axis,
                spec.amplification,
                spec.cost_omega,
                tau=spec.cost.itae_horizon,
                n_samples=spec.cost.itae_samples,
                reference=spec.cost.itae_reference,
            )
        )
    return out


def _screened(spec: StudySpec, q: NDArray, unit: Unit) -> dict[str, NDArray]:
    """The :data:`SCREEN_FIELDS` of a screening unit: nominal stability and the grid's
    destabilizing pairs; the sets they leave open are not evaluated."""
    stable, witness = destabilizing_grid_frequency(
        _twoport(spec, q, unit),
        spec.operator,
        spec.environment,
        spec.margin_omega,
        axis=unit.axis,
        extend=spec.margin.extend,
        level=WITNESS_LEVEL,
    )
    n = unit.size
    out = _unstable(n)
    decided = stable & ~np.isnan(witness)
    out["nominal_stable"] = decided.copy()
    out["margin_upper"][decided] = WITNESS_LEVEL
    out["critical_frequency"][decided] = witness[decided]
    out["capped_by"][decided] = CAPPED_BY.index(str(CappedBy.CROSSING))
    undecided = stable & np.isnan(witness)
    out["evaluated"] = ~undecided
    out["capped_by"][undecided] = -1
    out["screened"] = np.ones(n, dtype=bool)
    return out


def _unstable(n: int) -> dict[str, NDArray]:
    """The :data:`MARGIN_FIELDS` of nominally unstable sets: no margin."""
    out: dict[str, NDArray] = {"evaluated": np.ones(n, dtype=bool)}
    for name in ("nominal_stable", "certified", "band_closed"):
        out[name] = np.zeros(n, dtype=bool)
    for name in ("margin", "margin_lower", "margin_upper", "critical_frequency"):
        out[name] = np.full(n, np.nan)
    out["capped_by"] = np.full(n, CAPPED_BY.index("unstable nominal"), dtype=np.int8)
    return out


def _margins(spec: StudySpec, twoport: TwoPort, n: int, axis: str) -> dict[str, NDArray]:
    """The :data:`MARGIN_FIELDS` of the ``n`` sets of a two-port, by the certified search."""
    out: dict[str, NDArray] = {"evaluated": np.ones(n, dtype=bool)}
    with warnings.catch_warnings():
        # A grid-limited search is the study's stated choice; the results say so.
        warnings.simplefilter("ignore", GridLimitedWarning)
        try:
            m = robust_stability_margin(
                twoport,
                spec.operator,
                spec.environment,
                omega=spec.margin_omega,
                axis=axis,
                search=spec.margin.search,
                extend=spec.margin.extend,
            )
        except UnstableNominalLoopError:
            m = None
    if m is None:  # every set of the chunk is nominally unstable
        return _unstable(n)
    out["nominal_stable"] = np.asarray(m.nominal_stable, dtype=bool).reshape(n)
    out["certified"] = np.asarray(m.certified, dtype=bool).reshape(n)
    out["band_closed"] = np.broadcast_to(np.asarray(m.band_closed, dtype=bool), n).copy()
    # A nominally unstable loop has no margin: NaN, never a value that reads like one.
    stable = out["nominal_stable"]
    for name, value in (
        ("margin", m.margin),
        ("margin_lower", m.lower),
        ("margin_upper", m.upper),
    ):
        out[name] = np.where(stable, np.asarray(value, dtype=float).reshape(n), np.nan)
    out["critical_frequency"] = np.asarray(m.critical_frequency, dtype=float).reshape(n)
    capped = np.asarray(m.capped_by).reshape(n)
    out["capped_by"] = np.array([CAPPED_BY.index(str(c)) for c in capped], dtype=np.int8)
    return out
