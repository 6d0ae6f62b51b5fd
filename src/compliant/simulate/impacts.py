"""The impact tests and the stiction pull-off of seed 000, §2.6.2 (Figs. 2.15, 2.16).

Set-up (stated choices; the seed gives the surfaces' stiffness, the gains and the forces):

* the KUKA LWR 4+ model at the ``stiff`` pose, z-compliance 0.2 m/N (eq. 2.36 with K_θ = I),
  tool down, the end-effector sensor at z = 0.20 m;
* the operator: a firm grasp, m = 3.0 kg, c = 30 N·s/m, k = 10 N/m (inside the human box of
  §2.5.2: a heavy, well-damped hand; the low stiffness keeps the measured force close to the
  operator's own 20 N over the 1–3 cm the handle travels), pushing down with F* rising
  smoothly to 20 N over 0.1 s from t = 0.05 s, held until 2.1 s, released over 0.1 s;
* the surfaces, 10 mm below the tool, Kelvin–Voigt laws (push only): the spring
  k = 5.12·10³ N/m, c = 10 N·s/m (a steel spring, lightly damped); the rubber stopper
  k = 9.15·10⁴ N/m, c = 80 N·s/m (about 8 % damping with the tool's effective mass); the
  aluminium tube k = 5·10⁶ N/m (19 times the box's 2.6·10⁵ N/m: the local stiffness of a
  100 mm tube wall under a small tool), c = 50 N·s/m (lightly damped metal, the box's
  lowest damping);
* the admittance loop at 1 kHz with one sample of computation delay and 100 Hz sensor
  filters, G_o = β_o/c_v /(m_v/c_v s + 1), m_v/c_v = 0.005 s, amplification 5, and the
  lateral operator admittance 0.005 m/(N·s), 0.02 s.

Each run has two phases, measured by :class:`PhaseMetrics` (the definitions of
:mod:`compliant.simulate.metrics`): the *pressing* window [0.9, 2.05] s (after the impact
transient, before the release) and the *free* window [2.4, 3.0] s (the tool lifted off, the
hand still on the handle). In each, the residual amplitude r (half peak-to-peak) and the
envelope growth rate σ of the contact force and of the operator force are compared with a
scale (the mean contact force when pressing, the plateau's operator force when free):

* **divergent** — a safety stop (a force above 2 kN, the tool 0.3 m from its start, a joint
  out of its limits), or r above the bound 5 % of the scale with an envelope growing faster
  than σ = 0.5/s, the exponential fit of the envelope peaks having R² ≥ 0.8 (measured growth:
  the envelope at least doubles within 1.4 s);
* **sustained oscillation** — otherwise, r above the bound (an oscillation that does not
  measurably grow, however large: bounded by torque saturation or contact loss), or a
  contact loss while pressing;
* **settled** — otherwise.

A run takes the worse class of its two phases. The settling time is the time after the first
contact from which the contact force stays within 5 % of 5 |F_o,z| (the amplified operator
force) until the pressing window ends.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np

from compliant.controllers import Admittance
from compliant.errors import ParameterError
from compliant.robots import KUKA_LWR4_POSES, ElasticJointRobot, kuka_lwr4
from compliant.robust import RobustStabilityMargin, robust_stability_margin
from compliant.simulate.bilateral import (
    AdmittanceLoop,
    BilateralRun,
    Surface,
    simulate_bilateral,
)
from compliant.simulate.contacts import ContactLaw, KelvinVoigt
from compliant.simulate.elastic_joint import JointOptions
from compliant.simulate.friction import Friction
from compliant.simulate.metrics import envelope_fit, residual_amplitude, settling_time
from compliant.simulate.operator import Operator
from compliant.simulate.signals import Profile
from compliant.twoport import TwoPort
from compliant.uncertainty import UncertainImpedance

__all__ = [
    "FIT_QUALITY",
    "GAINS",
    "GROWTH",
    "RULE",
    "SEED_STATEMENTS",
    "SURFACES",
    "HandAblation",
    "ImpactOutcome",
    "ImpactStudy",
    "PhaseMetrics",
    "PullOff",
    "PullOffAblation",
    "best_per_surface",
    "classify",
    "firm_operator",
    "hand_ablation",
    "impact_study",
    "impact_test",
    "kuka_drive_friction",
    "pull_off",
    "pull_off_ablation",
]

#: β_o/c_v of Fig. 2.15 (m/(N·s)).
GAINS = (0.0115, 0.017, 0.033)
#: m_v/c_v of all the tests (s).
TIME_CONSTANT = 0.005
#: The surfaces of Fig. 2.15: name → (law, the seed's description).
SURFACES: dict[str, tuple[ContactLaw, str]] = {
    "spring": (KelvinVoigt(stiffness=5.12e3, damping=10.0), "stiff spring, 5.12e3 N/m"),
    "rubber": (KelvinVoigt(stiffness=9.15e4, damping=80.0), "rubber stopper, 9.15e4 N/m"),
    "aluminium": (KelvinVoigt(stiffness=5e6, damping=50.0), "aluminium tube, >> 2.6e5 N/m"),
}
#: What §2.6.2 says of each run (gain, surface) → statement.
SEED_STATEMENTS: dict[tuple[float, str], str] = {
    (0.033, "spring"): "unstable: divergent force on the operator",
    (0.033, "rubber"): "unstable (oscillations)",
    (0.033, "aluminium"): "unstable, larger oscillations than rubber",
    (0.017, "spring"): "fast and precise",
    (0.017, "rubber"): "fast and precise",
    (0.017, "aluminium"): "not perfectly stable",
    (0.0115, "spring"): "stable, slower transition",
    (0.0115, "rubber"): "stable, slower transition",
    (0.0115, "aluminium"): "best on the hard surface",
}
#: Time the operator's release starts (s).
RELEASE = 2.1
#: Window of the pressing phase (s): after the impact transient, before the release.
WINDOW = (0.9, 2.05)
#: Window of the free motion after the release, the hand still on the handle (s).
RELEASE_WINDOW = (2.4, 3.0)
#: Loop samples between Jacobian refreshes of the impact runs (contact events refresh it
#: too): 40 ms, over which M(q) and the port Jacobians barely change; refreshing every
#: sample instead moves the contact force by less than halving the step does
#: (``bench/bench_simulate.py`` prints both).
RELINEARIZE_SAMPLES = 40
#: Gap between the tool and the surface at rest (m).
GAP = 0.010
#: Relative band of the settling time and residual-amplitude thresholds.
TOLERANCE = 0.05
#: Envelope growth rate above which a residual oscillation is called divergent (1/s).
GROWTH = 0.5
#: Fit quality (R² of the log-envelope line) from which a growth rate counts as measured.
FIT_QUALITY = 0.8
#: The classification rule with its thresholds, as the reports print it.
RULE = (
    f"bound = {100 * TOLERANCE:g} % of the force scale; divergent: a residual r above the bound "
    f"whose envelope grows at σ > {GROWTH:g}/s with fit R² ≥ {FIT_QUALITY:g}, or a safety stop; "
    "sustained oscillation: r above the bound otherwise, or a contact loss while pressing"
)

Classification = Literal["settled", "sustained oscillation", "divergent", "undetermined"]


def firm_operator(force: float = 20.0, release: float = RELEASE) -> Operator:
    """The operator of the impact tests: m = 3 kg, c = 30 N·s/m, k = 10 N/m, pushing down.

    Parameters
    ----------
    force : float
        Plateau of the operator's own downward force F* (N).
    release : float
        Time the release starts (s).
    """
    push = Profile(
        times=[0.05, 0.15, release, release + 0.1],
        values=[[0, 0, 0], [0, 0, -force], [0, 0, -force], [0, 0, 0]],
        shape="smooth",
    )
    return Operator(mass=3.0, damping=30.0, stiffness=10.0, force=push)


@dataclass(frozen=True, kw_only=True)
class PhaseMetrics:
    """Metrics of one window of an impact run.

    Attributes
    ----------
    window : tuple of float
        (start, end) (s).
    residual_environment : float
        Half peak-to-peak of the contact force (N).
    residual_operator : float
        Half peak-to-peak of F_o,z (N).
    growth_environment, growth_operator : float
        Envelope growth rates of the contact force and of F_o,z (1/s), NaN without
        oscillation peaks (:func:`~compliant.simulate.metrics.envelope_fit`).
    fit_environment, fit_operator : float
        R² of those envelope fits (NaN without oscillation peaks).
    mean_environment, mean_operator : float
        Window means of the contact force and of −F_o,z (N).
    contact_losses : int
        Releases of the surface contact within the window.
    """

    window: tuple[float, float]
    residual_environment: float
    residual_operator: float
    growth_environment: float
    growth_operator: float
    fit_environment: float
    fit_operator: float
    mean_environment: float
    mean_operator: float
    contact_losses: int

    @classmethod
    def of(cls, run: BilateralRun, window: tuple[float, float]) -> PhaseMetrics:
        """Measure ``run`` on ``window`` (:mod:`compliant.simulate.metrics`).

        Parameters
        ----------
        run : BilateralRun
        window : tuple of float
            (start, end) (s).
        """
        d = run.data
        t = d.time.values
        contact, operator = d.contact_force.values, -d.operator_force.values[:, 2]
        inside = (t >= window[0]) & (t <= window[1])
        fit_e, fit_o = envelope_fit(t, contact, window), envelope_fit(t, operator, window)
        return cls(
            window=window,
            residual_environment=residual_amplitude(t, contact, window),
            residual_operator=residual_amplitude(t, operator, window),
            growth_environment=fit_e.rate,
            growth_operator=fit_o.rate,
            fit_environment=fit_e.r_squared,
            fit_operator=fit_o.r_squared,
            mean_environment=float(contact[inside].mean()),
            mean_operator=float(operator[inside].mean()),
            contact_losses=sum(
                (not ev.onset) and window[0] <= ev.time <= window[1] for ev in run.events
            ),
        )

    def _signals(self, pressing: bool) -> tuple[tuple[str, float, float, float], ...]:
        """(name, residual, growth rate, fit R²) of the forces that count in this window."""
        signals = (("F_o", self.residual_operator, self.growth_operator, self.fit_operator),)
        if pressing:
            signals += (
                ("F_e", self.residual_environment, self.growth_environment, self.fit_environment),
            )
        return signals

    def label(self, scale: float, pressing: bool) -> Classification:
        """Class of this window, oscillations measured against ``scale`` (N).

        Divergent: a residual above the bound :data:`TOLERANCE` × scale whose envelope grows
        faster than :data:`GROWTH` with a fit of R² ≥ :data:`FIT_QUALITY` (measured
        exponential growth). Sustained oscillation: otherwise a residual above the bound, or
        (when ``pressing``) a contact loss. Settled otherwise. When not ``pressing`` only the
        operator force counts (the surface may still be unloading).

        Parameters
        ----------
        scale : float
            Force the residuals are compared with (N), > 0.
        pressing : bool
            Whether the tool should stay on the surface in this window.
        """
        bound = TOLERANCE * scale
        signals = self._signals(pressing)
        if any(_grows(g, q) and r > bound for _, r, g, q in signals):
            return "divergent"
        if any(r > bound for _, r, _, _ in signals) or (pressing and self.contact_losses):
            return "sustained oscillation"
        return "settled"

    def evidence(self, scale: float, pressing: bool) -> str:
        """The measured quantities :meth:`label` decides on, as one line of text.

        Parameters
        ----------
        scale : float
            Force the residuals are compared with (N), > 0.
        pressing : bool
            Whether the tool should stay on the surface in this window.
        """
        bound = TOLERANCE * scale
        parts = [
            f"{name}: r = {r:.3g} N {'>' if r > bound else '≤'} {bound:.3g} N, "
            + ("σ –" if not np.isfinite(g) else f"σ = {g:+.2f}/s (R² {q:.2f})")
            for name, r, g, q in self._signals(pressing)
        ]
        if pressing and self.contact_losses:
            parts.append(f"{self.contact_losses} contact losses")
        return "; ".join(parts)


def _grows(rate: float, fit: float) -> bool:
    """Whether an envelope fit measures growth: σ > :data:`GROWTH`, R² ≥ :data:`FIT_QUALITY`."""
    return bool(np.isfinite(rate) and rate > GROWTH and np.isfinite(fit) and fit >= FIT_QUALITY)


@dataclass(frozen=True, kw_only=True)
class ImpactOutcome:
    """One impact run, its metrics and its class.

    Attributes
    ----------
    gain : float
        β_o/c_v (m/(N·s)).
    surface : str
        Key of :data:`SURFACES`.
    run : BilateralRun
    classification : {"settled", "sustained oscillation", "divergent", "undetermined"}
        The worse of the two phases (a safety stop is divergent); "undetermined" for a run
        that ended, without a safety stop, before the windows the classes are measured on
        (:data:`RELEASE_WINDOW` ends at 3 s): no class is given from data the run does not
        have.
    contact_phase, release_phase : PhaseMetrics or None
        Metrics on :data:`WINDOW` (pressing, measured against the mean contact force) and on
        :data:`RELEASE_WINDOW` (free motion with the hand after the release, measured
        against the plateau's mean operator force); None if the run stopped before.
    contact_class, release_class : str
        The class of each phase ("not reached" after a safety stop).
    evidence : str
        The measured quantities the class rests on: for the phase that decides it (the
        worse one, the pressing phase on a tie), each counted force's residual r against
        its bound, its envelope growth rate σ and the fit's R² (:meth:`PhaseMetrics.evidence`);
        the safety stop, or the run's end, when no phase was reached.
    settling_time : float
        After the first contact (s), from which the contact force stays within
        :data:`TOLERANCE` of 5 |F_o,z| until the plateau ends; NaN unless the contact phase
        settled.
    mean_ratio : float
        Mean contact force over mean |F_o,z| on the plateau (the amplification, 5 ideally).
    peak_force : float
        Largest contact force (N).
    itae : float
        ∫ (t − t_c) |F_c − 5 |F_o,z|| dt from the first contact t_c to the plateau's end
        (N·s²), the ranking of :func:`best_per_surface`; inf for a divergent run.
    """

    gain: float
    surface: str
    run: BilateralRun
    classification: Classification
    contact_phase: PhaseMetrics | None
    release_phase: PhaseMetrics | None
    contact_class: str
    release_class: str
    evidence: str
    settling_time: float
    mean_ratio: float
    peak_force: float
    itae: float


_RANK = {"settled": 0, "sustained oscillation": 1, "divergent": 2, "undetermined": 3}


def classify(run: BilateralRun, gain: float, surface: str) -> ImpactOutcome:
    """Apply the metrics of the module docstring to one run of :func:`impact_test`.

    Parameters
    ----------
    run : BilateralRun
        A run of :func:`impact_test` (duration at least :data:`RELEASE_WINDOW`'s end).
    gain : float
        Its β_o/c_v (m/(N·s)).
    surface : str
        Its surface.

    Returns
    -------
    ImpactOutcome
    """
    d = run.data
    t = d.time.values
    contact, operator = d.contact_force.values, -d.operator_force.values[:, 2]
    onsets = [ev.time for ev in run.events if ev.onset]
    t_c = onsets[0] if onsets else float("nan")
    reached = not run.stop_reason and t[-1] >= RELEASE_WINDOW[1] - 1e-9
    press = PhaseMetrics.of(run, WINDOW) if reached else None
    free = PhaseMetrics.of(run, RELEASE_WINDOW) if reached else None
    if press is None or free is None:
        press_class = free_class = "not reached"
        # A safety stop is divergence; a run that merely ended early has no verdict.
        label: Classification = "divergent" if run.stop_reason else "undetermined"
        evidence = (
            f"safety stop at {t[-1]:.3f} s: {run.stop_reason}"
            if run.stop_reason
            else f"the run ends at {t[-1]:.3g} s, before {RELEASE_WINDOW[1]:g} s"
        )
        ratio = settle = float("nan")
    else:
        press_scale, free_scale = max(press.mean_environment, 1e-9), max(press.mean_operator, 1e-9)
        press_class = press.label(press_scale, pressing=True)
        free_class = free.label(free_scale, pressing=False)
        label = max(press_class, free_class, key=_RANK.__getitem__)  # type: ignore[assignment]
        evidence = (
            f"pressing: {press.evidence(press_scale, pressing=True)}"
            if _RANK[press_class] >= _RANK[free_class]
            else f"after release: {free.evidence(free_scale, pressing=False)}"
        )
        ratio = press.mean_environment / press.mean_operator
        settle = float("nan")
        if press_class == "settled" and np.isfinite(t_c):
            upto = t <= WINDOW[1]
            settle = settling_time(
                t[upto],
                (contact - 5.0 * operator)[upto],
                0.0,
                TOLERANCE * press.mean_environment,
                start=t_c,
            )
    span = (t >= (t_c if np.isfinite(t_c) else t[-1])) & (t <= WINDOW[1])
    error = np.abs(contact - 5.0 * operator)
    itae = float(np.trapezoid((t[span] - t_c) * error[span], t[span])) if span.sum() > 1 else np.inf
    return ImpactOutcome(
        gain=gain,
        surface=surface,
        run=run,
        classification=label,
        contact_phase=press,
        release_phase=free,
        contact_class=press_class,
        release_class=free_class,
        evidence=evidence,
        settling_time=settle,
        mean_ratio=ratio,
        peak_force=float(contact.max()),
        itae=itae if label not in ("divergent", "undetermined") else float("inf"),
    )


def impact_test(
    gain: float,
    surface: str | ContactLaw,
    *,
    robot: ElasticJointRobot | None = None,
    pose: str = "stiff",
    operator: Operator | None = None,
    joint: JointOptions | None = None,
    duration: float = 3.0,
    substeps: int = 2,
    environment_mass: float = 0.0,
) -> BilateralRun:
    """One run of Fig. 2.15: the operator's push amplified five times onto a surface.

    Parameters
    ----------
    gain : float
        β_o/c_v (m/(N·s)), ≥ 0; m_v/c_v = 0.005 s.
    surface : str or ContactLaw
        A key of :data:`SURFACES` or a law of its own; the surface lies :data:`GAP` below
        the tool.
    robot : ElasticJointRobot, optional
        :func:`~compliant.robots.kuka_lwr4` by default.
    pose : str
        Named pose of :data:`~compliant.robots.KUKA_LWR4_POSES`.
    operator : Operator, optional
        :func:`firm_operator` by default.
    joint : JointOptions, optional
        Joint-model options (friction for the pull-off).
    duration : float
        Simulated time (s).
    substeps : int
        Integration steps per 1 ms sample; the Jacobian is refreshed every
        :data:`RELINEARIZE_SAMPLES` samples and at every contact event.
    environment_mass : float
        Mass of the environment's body at the tool (kg, :class:`~compliant.simulate.Surface`),
        0 for the massless surfaces of Fig. 2.15.

    Returns
    -------
    BilateralRun
    """
    robot = kuka_lwr4() if robot is None else robot
    q0 = KUKA_LWR4_POSES[pose]
    if isinstance(surface, str) and surface not in SURFACES:
        raise ParameterError(
            f"unknown surface {surface!r}; expected one of {sorted(SURFACES)} or a ContactLaw"
        )
    law = SURFACES[surface][0] if isinstance(surface, str) else surface
    tool = robot.frame_position(q0, robot.frames.end_effector)
    loop = AdmittanceLoop.amplification(gain, TIME_CONSTANT)
    return simulate_bilateral(
        robot,
        q0,
        loop,
        duration=duration,
        operator=firm_operator() if operator is None else operator,
        surface=Surface(law=law, height=float(tool[2]) - GAP, mass=environment_mass),
        joint=joint,
        substeps=substeps,
        relinearize_every=RELINEARIZE_SAMPLES * substeps,
    )


@dataclass(frozen=True, kw_only=True)
class ImpactStudy:
    """The nine impact runs next to the robust margins and the seed's statements.

    Attributes
    ----------
    outcomes : dict of (float, str) to ImpactOutcome
        (gain, surface) → outcome.
    margins : dict of float to RobustStabilityMargin
        Certified robust stability margin of each gain for the human and stiff-environment
        boxes of §2.5.2 (z axis, continuous outer loop, at the same pose).
    best : dict of str to float
        Surface → gain of its best response (:func:`best_per_surface`).
    """

    outcomes: dict[tuple[float, str], ImpactOutcome]
    margins: dict[float, RobustStabilityMargin]
    best: dict[str, float] = field(default_factory=dict)


def best_per_surface(outcomes: dict[tuple[float, str], ImpactOutcome]) -> dict[str, float]:
    """Gain of the best response on each surface: settled before oscillating before divergent,
    then the smallest ITAE of F_c − 5 |F_o|.

    Parameters
    ----------
    outcomes : dict of (float, str) to ImpactOutcome
    """
    best: dict[str, float] = {}
    for surface in dict.fromkeys(s for _, s in outcomes):
        runs = [o for (_, s), o in outcomes.items() if s == surface]
        best[surface] = min(runs, key=lambda o: (_RANK[o.classification], o.itae)).gain
    return best


def impact_study(
    *,
    robot: ElasticJointRobot | None = None,
    gains: tuple[float, ...] = GAINS,
    surfaces: tuple[str, ...] = tuple(SURFACES),
    operator: Operator | None = None,
    substeps: int = 2,
) -> ImpactStudy:
    """Run and classify the impact tests of Fig. 2.15 and the margin of each gain.

    Parameters
    ----------
    robot : ElasticJointRobot, optional
        :func:`~compliant.robots.kuka_lwr4` by default.
    gains : tuple of float
        β_o/c_v values (m/(N·s)).
    surfaces : tuple of str
        Keys of :data:`SURFACES`.
    operator : Operator, optional
        :func:`firm_operator` by default.
    substeps : int
        Integration steps per 1 ms sample.

    Returns
    -------
    ImpactStudy
    """
    robot = kuka_lwr4() if robot is None else robot
    outcomes = {
        (g, s): classify(impact_test(g, s, robot=robot, operator=operator, substeps=substeps), g, s)
        for g in gains
        for s in surfaces
    }
    q0 = KUKA_LWR4_POSES["stiff"]
    margins = {
        g: robust_stability_margin(
            TwoPort.from_robot(
                robot, q0, regulator_o=Admittance(gain=g, time_constant=TIME_CONSTANT)
            ),
            UncertainImpedance.human(),
            UncertainImpedance.stiff_environment(),
            axis="z",
        )
        for g in gains
    }
    study = ImpactStudy(outcomes=outcomes, margins=margins)
    return replace(study, best=best_per_surface(outcomes))


@dataclass(frozen=True, kw_only=True)
class PullOff:
    """Fig. 2.16: a quick pull-off at the low gain with and without drive friction.

    Attributes
    ----------
    with_friction, without_friction : BilateralRun
    pull_start : float
        Time the operator's force starts to reverse (s).
    stiction_time : float
        How much later the tool leaves the surface with friction than without (s), the
        lift-off being the contact's first release after the pull starts.
    extra_tool_force : float
        Largest difference of the end-effector contact force between the two runs during
        the pull (N): the force the friction makes the tool keep.
    operator_force_difference : float
        Largest difference of the operator's measured force between the two runs over the
        same time (N): what the operator feels of the friction.
    friction : Friction
        The drive friction used.
    """

    with_friction: BilateralRun
    without_friction: BilateralRun
    pull_start: float
    stiction_time: float
    extra_tool_force: float
    operator_force_difference: float
    friction: Friction


def kuka_drive_friction(robot: ElasticJointRobot | None = None) -> Friction:
    """Drive friction assumed for the pull-off: Coulomb 1.5 % of each joint's torque limit,
    breakaway 1.3 times that below 0.02 rad/s, viscous 0.5 N·m·s/rad, sign smoothed over
    2 mrad/s (harmonic drives lose a few per cent of their rated torque to friction).

    Parameters
    ----------
    robot : ElasticJointRobot, optional
        For its torque limits; :func:`~compliant.robots.kuka_lwr4` by default.
    """
    robot = kuka_lwr4() if robot is None else robot
    limits = np.array(robot.model.effortLimit)
    return Friction(
        coulomb=0.015 * limits,
        viscous=np.full(robot.n, 0.5),
        static=0.0195 * limits,
        stribeck_velocity=0.02,
        smoothing_velocity=2e-3,
    )


def pull_off(
    *,
    robot: ElasticJointRobot | None = None,
    gain: float = GAINS[0],
    surface: str = "rubber",
    friction: Friction | None = None,
    side: Literal["motor", "link"] = "link",
    pull_start: float = 1.0,
    substeps: int = 2,
) -> PullOff:
    """Press with 20 N (100 N on the surface), then pull off quickly (Fig. 2.16).

    The operator's own force goes from 20 N down to 15 N up within 0.05 s at
    ``pull_start``; the run ends 0.6 s later. Both runs relinearize every step (the drive
    friction's slope near zero velocity is steep).

    Parameters
    ----------
    robot : ElasticJointRobot, optional
        :func:`~compliant.robots.kuka_lwr4` by default.
    gain : float
        β_o/c_v (m/(N·s)); the low gain 0.0115 by default.
    surface : str
        Key of :data:`SURFACES`.
    friction : Friction, optional
        :func:`kuka_drive_friction` by default.
    side : {"link", "motor"}
        Where the friction acts (:class:`~compliant.simulate.elastic_joint.JointOptions`):
        at the link output by default; in the drives the joint-torque feedback rejects it.
    pull_start : float
        Time the pull starts (s), ≥ 0.5 (the press must have settled).
    substeps : int
        Integration steps per 1 ms sample.

    Returns
    -------
    PullOff
    """
    robot = kuka_lwr4() if robot is None else robot
    friction = kuka_drive_friction(robot) if friction is None else friction
    force = Profile(
        times=[0.05, 0.15, pull_start, pull_start + 0.05],
        values=[[0, 0, 0], [0, 0, -20.0], [0, 0, -20.0], [0, 0, 15.0]],
        shape="smooth",
    )
    hand = replace(firm_operator(), force=force)
    runs = {}
    joints = (
        ("with", JointOptions(friction=friction, friction_side=side)),
        ("without", JointOptions()),
    )
    for key, joint in joints:
        law = SURFACES[surface][0]
        q0 = KUKA_LWR4_POSES["stiff"]
        tool = robot.frame_position(q0, robot.frames.end_effector)
        runs[key] = simulate_bilateral(
            robot,
            q0,
            AdmittanceLoop.amplification(gain, TIME_CONSTANT),
            duration=pull_start + 0.6,
            operator=hand,
            surface=Surface(law=law, height=float(tool[2]) - GAP),
            joint=joint,
            substeps=substeps,
            relinearize_every=1,
        )

    def lift_off(run: BilateralRun) -> float:
        releases = [ev.time for ev in run.events if not ev.onset and ev.time >= pull_start]
        return releases[0] if releases else float("nan")

    w, wo = runs["with"], runs["without"]
    t = w.data.time.values
    during = t >= pull_start
    tool_diff = np.abs(w.data.contact_force.values - wo.data.contact_force.values)[during]
    op_diff = np.abs(w.data.operator_force.values[:, 2] - wo.data.operator_force.values[:, 2])[
        during
    ]
    return PullOff(
        with_friction=w,
        without_friction=wo,
        pull_start=pull_start,
        stiction_time=lift_off(w) - lift_off(wo),
        extra_tool_force=float(tool_diff.max()),
        operator_force_difference=float(op_diff.max()),
        friction=friction,
    )


@dataclass(frozen=True, kw_only=True)
class HandAblation:
    """The impact runs of one gain with another hand in the box (the suspected cause changed).

    Attributes
    ----------
    gain : float
        β_o/c_v (m/(N·s)).
    masses : tuple of float
        The hand's mass as simulated and as changed (kg).
    outcomes : dict of (float, str) to ImpactOutcome
        (hand mass, surface) → outcome.
    """

    gain: float
    masses: tuple[float, float]
    outcomes: dict[tuple[float, str], ImpactOutcome]

    def surfaces(self) -> tuple[str, ...]:
        """The surfaces run, in order."""
        return tuple(dict.fromkeys(s for _, s in self.outcomes))

    def changed(self) -> tuple[str, ...]:
        """The surfaces whose class differs between the two hands."""
        a, b = self.masses
        return tuple(
            s
            for s in self.surfaces()
            if self.outcomes[(a, s)].classification != self.outcomes[(b, s)].classification
        )

    def cause(self) -> str:
        """What the runs say of the hand as the cause of the classes, computed from them."""
        a, b = self.masses
        changed = self.changed()
        if not changed:
            return (
                f"The classes at β_o/c_v = {self.gain:g} do not depend on the hand: the same "
                f"with {a:g} kg and {b:g} kg on every surface."
            )
        moves = "; ".join(
            f"{s}: {self.outcomes[(a, s)].classification} with {a:g} kg, "
            f"{self.outcomes[(b, s)].classification} with {b:g} kg"
            for s in changed
        )
        return (
            f"The classes at β_o/c_v = {self.gain:g} depend on the hand, which the seed does not "
            f"give ({moves})."
        )


def hand_ablation(
    study: ImpactStudy,
    *,
    gain: float = GAINS[-1],
    mass: float = 2.1,
    robot: ElasticJointRobot | None = None,
) -> HandAblation:
    """Rerun the impact tests of ``gain`` with a hand of ``mass`` (the rest of the operator kept).

    Parameters
    ----------
    study : ImpactStudy
        The study whose runs of ``gain`` are compared (run with :func:`firm_operator`).
    gain : float
        β_o/c_v (m/(N·s)), one of the study's gains.
    mass : float
        The other hand's mass (kg), inside the human box of §2.5.2; 2.1 kg (the box's nominal
        hand) by default.
    robot : ElasticJointRobot, optional
        :func:`~compliant.robots.kuka_lwr4` by default.

    Returns
    -------
    HandAblation
    """
    surfaces = tuple(s for g, s in study.outcomes if g == gain)
    if not surfaces:
        raise ParameterError(f"gain {gain!r} is not among the study's gains")
    robot = kuka_lwr4() if robot is None else robot
    hand = firm_operator()
    other = replace(hand, mass=mass)
    outcomes = {(hand.mass, s): study.outcomes[(gain, s)] for s in surfaces}
    for s in surfaces:
        outcomes[(mass, s)] = classify(impact_test(gain, s, robot=robot, operator=other), gain, s)
    return HandAblation(gain=gain, masses=(hand.mass, mass), outcomes=outcomes)


@dataclass(frozen=True, kw_only=True)
class PullOffAblation:
    """The pull-off with softer joint position control (the suspected cause changed).

    The short lift-off delay with link friction is attributed to the stiff joint controllers
    overriding the friction; softening them is the test. The attribution is supported when the
    delay with the softened gains is positive and at least ten times the nominal delay.

    Attributes
    ----------
    nominal, softened : PullOff
        With the robot's joint gains and with K_P scaled by ``gain_scale`` (K_D by its square
        root, keeping the damping ratio of each joint's position loop).
    gain_scale : float
        The factor on K_P.
    """

    nominal: PullOff
    softened: PullOff
    gain_scale: float

    @property
    def supported(self) -> bool:
        """Whether softening the joint control lengthens the stiction delay tenfold."""
        a, b = self.nominal.stiction_time, self.softened.stiction_time
        return bool(b > 0 and b >= 10.0 * abs(a))

    def cause(self) -> str:
        """What the runs say of the stiff joint control as the cause, computed from them."""
        a, b = self.nominal, self.softened
        measured = (
            f"lift-off delay {1e3 * a.stiction_time:.1f} ms with the robot's joint gains, "
            f"{1e3 * b.stiction_time:.1f} ms with K_P × {self.gain_scale:g} (extra tool force "
            f"{a.extra_tool_force:.2f} N and {b.extra_tool_force:.2f} N)"
        )
        if self.supported:
            return f"Stiff joint control overriding the friction is supported: {measured}."
        return (
            "Stiff joint control overriding the friction is not supported as the reason for the "
            f"short delay: softening it does not lengthen the delay tenfold ({measured})."
        )


def pull_off_ablation(
    nominal: PullOff | None = None,
    *,
    robot: ElasticJointRobot | None = None,
    gain_scale: float = 0.1,
) -> PullOffAblation:
    """Rerun :func:`pull_off` with the joint position gains scaled by ``gain_scale``.

    Parameters
    ----------
    nominal : PullOff, optional
        The pull-off with the robot's gains (run here if not given).
    robot : ElasticJointRobot, optional
        :func:`~compliant.robots.kuka_lwr4` by default.
    gain_scale : float
        Factor on K_P, in (0, 1); K_D is scaled by its square root.

    Returns
    -------
    PullOffAblation
    """
    if not (isinstance(gain_scale, int | float) and 0 < gain_scale < 1):
        raise ParameterError(f"gain_scale must lie in (0, 1), got {gain_scale!r}")
    robot = kuka_lwr4() if robot is None else robot
    nominal = pull_off(robot=robot) if nominal is None else nominal
    g = robot.gains
    soft = replace(
        robot,
        gains=replace(
            g, KP=gain_scale * np.asarray(g.KP), KD=math.sqrt(gain_scale) * np.asarray(g.KD)
        ),
    )
    return PullOffAblation(
        nominal=nominal,
        softened=pull_off(robot=soft, friction=nominal.friction),
        gain_scale=float(gain_scale),
    )
