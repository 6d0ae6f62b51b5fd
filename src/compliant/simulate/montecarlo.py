"""Monte Carlo of the impact runs against the robust-stability certificate (seed 000, §2.6.2).

The certificate (:func:`~compliant.robust.robust_stability_margin`, eqs. 2.9–2.10) is a
statement about the linearized, continuous-time two-port at one pose: with margin ≥ 1, no
operator of the human box and no environment of the stiff-environment box (§2.5.2)
destabilizes the loop; with margin κ < 1 it reports a destabilizing pair inside the κ-scaled
boxes. :func:`monte_carlo` puts both statements to the nonlinear, sampled robot of
:func:`~compliant.simulate.impact_test`: for one gain β_o/c_v it simulates the impact run
with

* ``samples`` pairs drawn uniformly and independently in the six intervals
  (m_o, c_o, k_o, m_e, c_e, k_e) with a seeded generator (``numpy.random.default_rng``);
* the 2⁶ = 64 vertices of the box;
* when the margin κ is below 1, the destabilizing pair the margin reports (on the boundary
  of the κ-scaled box, where the linear loop has a pole on the imaginary axis) and its image
  on the box itself, the nominal plus the pair's deviation divided by κ (the same direction
  at the full size of the box, clipped into it against rounding).

Each member is one run: the operator (:class:`~compliant.simulate.Operator`) has the pair's
m_o, c_o, k_o and the push of :func:`~compliant.simulate.firm_operator` (20 N, released at
2.1 s); the surface 10 mm below the tool is a Kelvin–Voigt law k_e, c_e with the body m_e at
the tool (:class:`~compliant.simulate.Surface`), so in contact the robot sees
Z_e = m_e s + c_e + k_e/s. Every run is classified by
:func:`~compliant.simulate.classify`; the summary counts the classes per kind of member.

The runs are independent and each deterministic, so the counts do not depend on the number
of worker threads (the compiled loop releases the interpreter lock).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Literal

import numpy as np

from compliant.controllers import Admittance
from compliant.errors import InputTypeError, ParameterError
from compliant.robots import KUKA_LWR4_POSES, ElasticJointRobot, kuka_lwr4
from compliant.robust import RobustStabilityMargin, robust_stability_margin
from compliant.simulate.contacts import KelvinVoigt
from compliant.simulate.impacts import TIME_CONSTANT, classify, firm_operator, impact_test
from compliant.simulate.operator import Operator
from compliant.twoport import TwoPort
from compliant.uncertainty import PARAMETER_NAMES, UncertainImpedance

__all__ = ["CLASSES", "KINDS", "MonteCarloResult", "MonteCarloRun", "box_members", "monte_carlo"]

#: Kinds of member, in the order of the summary.
KINDS = ("sample", "vertex", "destabilizing", "destabilizing on the box")
#: Run classes of :func:`~compliant.simulate.classify`, in the order of the summary.
CLASSES = ("settled", "sustained oscillation", "divergent", "undetermined")

Kind = Literal["sample", "vertex", "destabilizing", "destabilizing on the box"]


@dataclass(frozen=True, kw_only=True)
class MonteCarloRun:
    """One member of the boxes and the class of its impact run.

    Attributes
    ----------
    kind : {"sample", "vertex", "destabilizing", "destabilizing on the box"}
    parameters : dict of str to float
        m_o (kg), c_o (N·s/m), k_o (N/m), m_e (kg), c_e (N·s/m), k_e (N/m).
    classification : str
        Class of the run (one of :data:`CLASSES`).
    evidence : str
        The measured quantities behind the class (:attr:`ImpactOutcome.evidence
        <compliant.simulate.ImpactOutcome>`).
    peak_force : float
        Largest contact force (N).
    stop_reason : str
        Why the run stopped early ("" if it ran its duration).
    """

    kind: Kind
    parameters: dict[str, float]
    classification: str
    evidence: str
    peak_force: float
    stop_reason: str


@dataclass(frozen=True, kw_only=True)
class MonteCarloResult:
    """The runs of :func:`monte_carlo` and the certificate they test.

    Attributes
    ----------
    gain : float
        β_o/c_v (m/(N·s)).
    margin : RobustStabilityMargin
        The robust margin of the gain for the two boxes (z axis, continuous loop).
    operator_box, environment_box : UncertainImpedance
    samples : int
        Number of uniform samples.
    seed : int
        Seed of the generator.
    runs : tuple of MonteCarloRun
        Samples, then vertices, then the destabilizing pair and its image on the box (if any).
    """

    gain: float
    margin: RobustStabilityMargin
    operator_box: UncertainImpedance
    environment_box: UncertainImpedance
    samples: int
    seed: int
    runs: tuple[MonteCarloRun, ...]

    def counts(self) -> dict[str, dict[str, int]]:
        """Kind → class → number of runs (every kind and class listed, zeros included)."""
        table = {kind: dict.fromkeys(CLASSES, 0) for kind in KINDS}
        for run in self.runs:
            table[run.kind][run.classification] += 1
        return table

    def summary(self) -> str:
        """A plain-text table of the counts per kind and class, with the certificate."""
        margin = float(self.margin.margin)
        capped = (
            f" (capped by the {self.margin.capped_by} limit)" if str(self.margin.capped_by) else ""
        )
        verdict = (
            f"complementary stable{capped}"
            if margin >= 1.0 and bool(self.margin.certified)
            else f"destabilizing pair reported at scale {margin:.3g}"
            if margin < 1.0
            else "not certified"
        )
        extra = [
            name
            for kind, name in (
                ("vertex", "the 64 vertices"),
                ("destabilizing", "the reported pair"),
                ("destabilizing on the box", "its image on the box"),
            )
            if self._has(kind)
        ]
        lines = [
            f"Monte Carlo of the KUKA impact run, β_o/c_v = {self.gain:g} m/(N·s): robust "
            f"margin {'≥ ' if capped else ''}{margin:.4g}, {verdict}; {self.samples} uniform "
            f"samples (seed "
            f"{self.seed})" + "".join(f", {e}" for e in extra),
            f"{'members':24s} {'runs':>5s} " + " ".join(f"{c:>21s}" for c in CLASSES),
        ]
        for kind, row in self.counts().items():
            total = sum(row.values())
            if total:
                lines.append(f"{kind:24s} {total:5d} " + " ".join(f"{row[c]:21d}" for c in CLASSES))
        return "\n".join(lines)

    def markdown(self) -> str:
        """The counts as a Markdown table (kind, runs, one column per class)."""
        lines = [
            "| members | runs | " + " | ".join(CLASSES) + " |",
            "|---|---|" + "---|" * len(CLASSES),
        ]
        for kind, row in self.counts().items():
            total = sum(row.values())
            if total:
                lines.append(
                    f"| {kind} | {total} | " + " | ".join(str(row[c]) for c in CLASSES) + " |"
                )
        return "\n".join(lines)

    def _has(self, kind: str) -> bool:
        return any(r.kind == kind for r in self.runs)


def _box_array(box: UncertainImpedance) -> np.ndarray:
    return np.array([box.m, box.c, box.k], dtype=float)


def box_members(
    operator_box: UncertainImpedance,
    environment_box: UncertainImpedance,
    samples: int,
    seed: int,
    destabilizing: dict[str, float] | None = None,
    scale: float | None = None,
    *,
    vertices: bool = True,
) -> list[tuple[Kind, dict[str, float]]]:
    """The members :func:`monte_carlo` simulates: uniform samples, vertices, destabilizing.

    Parameters
    ----------
    operator_box, environment_box : UncertainImpedance
        The boxes (translational).
    samples : int
        Number of uniform samples, ≥ 0.
    seed : int
        Seed of ``numpy.random.default_rng``.
    destabilizing : dict of str to float, optional
        A destabilizing pair (the margin's ``destabilizing``), added when all six are finite.
    scale : float, optional
        The box scale κ of that pair (the margin), in (0, 1): its image on the box, nominal
        + (pair − nominal)/κ clipped into the box, is added too.
    vertices : bool
        Include the 64 vertices.

    Returns
    -------
    list of (kind, parameters)
    """
    bounds = np.vstack([_box_array(operator_box), _box_array(environment_box)])  # (6, 2)
    rng = np.random.default_rng(seed)
    drawn = bounds[:, 0] + (bounds[:, 1] - bounds[:, 0]) * rng.random((samples, 6))
    members: list[tuple[Kind, dict[str, float]]] = [
        ("sample", dict(zip(PARAMETER_NAMES, map(float, row), strict=True))) for row in drawn
    ]
    for corner in itertools.product(*bounds) if vertices else ():
        members.append(("vertex", dict(zip(PARAMETER_NAMES, map(float, corner), strict=True))))
    if destabilizing is not None:
        values = np.array([float(np.asarray(destabilizing[k])) for k in PARAMETER_NAMES])
        if np.all(np.isfinite(values)):
            members.append(("destabilizing", dict(zip(PARAMETER_NAMES, values, strict=True))))
            if scale is not None and 0.0 < scale < 1.0:
                centre = bounds.mean(axis=1)
                image = np.clip(centre + (values - centre) / scale, bounds[:, 0], bounds[:, 1])
                members.append(
                    (
                        "destabilizing on the box",
                        dict(zip(PARAMETER_NAMES, map(float, image), strict=True)),
                    )
                )
    return members


def _run(
    gain: float,
    kind: Kind,
    parameters: dict[str, float],
    robot: ElasticJointRobot,
    operator_box: UncertainImpedance,
    duration: float,
    substeps: int,
) -> MonteCarloRun:
    p = parameters
    push = firm_operator().force
    hand = Operator(
        mass=p["m_o"], damping=p["c_o"], stiffness=p["k_o"], force=push, box=operator_box
    )
    law = KelvinVoigt(stiffness=p["k_e"], damping=p["c_e"])
    run = impact_test(
        gain,
        law,
        robot=robot,
        operator=hand,
        duration=duration,
        substeps=substeps,
        environment_mass=p["m_e"],
    )
    outcome = classify(run, gain, "Kelvin-Voigt")
    return MonteCarloRun(
        kind=kind,
        parameters=dict(parameters),
        classification=outcome.classification,
        evidence=outcome.evidence,
        peak_force=outcome.peak_force,
        stop_reason=run.stop_reason,
    )


def monte_carlo(
    gain: float,
    samples: int = 1000,
    *,
    seed: int = 0,
    robot: ElasticJointRobot | None = None,
    operator_box: UncertainImpedance | None = None,
    environment_box: UncertainImpedance | None = None,
    vertices: bool = True,
    members: Sequence[tuple[Kind, dict[str, float]]] | None = None,
    workers: int = 2,
    duration: float = 3.0,
    substeps: int = 2,
) -> MonteCarloResult:
    """Simulate the impact run for members of the boxes and classify each (module docstring).

    Parameters
    ----------
    gain : float
        β_o/c_v (m/(N·s)), > 0; m_v/c_v = 0.005 s.
    samples : int
        Number of uniform samples, ≥ 0 (the vertices and the destabilizing pair come on top).
    seed : int
        Seed of the sampling, ≥ 0.
    robot : ElasticJointRobot, optional
        :func:`~compliant.robots.kuka_lwr4` by default.
    operator_box, environment_box : UncertainImpedance, optional
        The human and stiff-environment boxes of §2.5.2 by default (translational).
    vertices : bool
        Include the box's 64 vertices.
    members : sequence of (kind, parameters), optional
        Members to simulate instead of :func:`box_members`'s.
    workers : int
        Threads running the simulations, ≥ 1 (the result does not depend on it).
    duration : float
        Simulated time of each run (s); the classes need 3 s.
    substeps : int
        Integration steps per 1 ms sample.

    Returns
    -------
    MonteCarloResult

    Raises
    ------
    ParameterError
        If a count, the seed or the gain is out of range.
    InputTypeError
        If a box is not a translational :class:`~compliant.uncertainty.UncertainImpedance`.
    """
    for name, value, low in (("samples", samples, 0), ("seed", seed, 0), ("workers", workers, 1)):
        if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < low:
            raise ParameterError(f"{name} must be an integer >= {low}, got {value!r}")
    if isinstance(gain, bool) or not (
        isinstance(gain, int | float) and np.isfinite(gain) and gain > 0
    ):
        raise ParameterError(f"gain must be a positive β_o/c_v (m/(N·s)), got {gain!r}")
    operator_box = UncertainImpedance.human() if operator_box is None else operator_box
    environment_box = (
        UncertainImpedance.stiff_environment() if environment_box is None else environment_box
    )
    for name, box in (("operator_box", operator_box), ("environment_box", environment_box)):
        if not isinstance(box, UncertainImpedance) or box.motion != "translational":
            raise InputTypeError(f"{name} must be a translational UncertainImpedance")
    robot = kuka_lwr4() if robot is None else robot
    margin = robust_stability_margin(
        TwoPort.from_robot(
            robot,
            KUKA_LWR4_POSES["stiff"],
            regulator_o=Admittance(gain=float(gain), time_constant=TIME_CONSTANT),
        ),
        operator_box,
        environment_box,
        axis="z",
    )
    if members is None:
        kappa = float(margin.margin)
        destabilizing = margin.destabilizing if kappa < 1.0 else None
        members = box_members(
            operator_box, environment_box, samples, seed, destabilizing, kappa, vertices=vertices
        )
    with ThreadPoolExecutor(max_workers=workers) as pool:
        runs = tuple(
            pool.map(
                lambda member: _run(
                    float(gain), member[0], member[1], robot, operator_box, duration, substeps
                ),
                members,
            )
        )
    return MonteCarloResult(
        gain=float(gain),
        margin=margin,
        operator_box=operator_box,
        environment_box=environment_box,
        samples=int(samples),
        seed=int(seed),
        runs=runs,
    )
