"""Seed 000 before stability: the KUKA LWR 4+ two-port and its performance indices.

:func:`amplification_study` computes the per-axis two-ports at the Fig. 2.13 pose, the
transmitted-impedance range, the cost maps C_β, C_T, C_I over the admittance grid
(β_o/c_v, m_v/c_v) (analogues of Figs. 2.8–2.10) with their minima over the complementary-stable
set, the certified margin map, a μ-against-exact comparison on the full searched band, the model
reduction of app. 2.9.2, and a sensitivity study of the assumed joint parameters;
:func:`write_amplification_report` writes figures and ``summary.md``.
"""

from __future__ import annotations

import dataclasses
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

import numpy as np
from numpy.typing import NDArray

from compliant.controllers import Admittance
from compliant.errors import GridLimitedWarning
from compliant.progress import Stages
from compliant.reproduce.classical import (
    ClassicalComparison,
    classical_comparison,
    classical_lines,
)
from compliant.robots import KUKA_LWR4_POSES, ElasticJointRobot, kuka_lwr4, kuka_lwr4_trajectory
from compliant.robots.kuka_lwr4 import load_kuka_lwr4_data
from compliant.robust import RobustStabilityMargin, robust_stability_margin
from compliant.robust.classical import classical_tests
from compliant.robust.margin import extended_grid
from compliant.twoport import (
    DEFAULT_OMEGA,
    OuterLoop,
    ReducedModel,
    TwoPort,
    performance_costs,
    transmitted_impedance_max,
    transmitted_impedance_min,
)
from compliant.uncertainty import UncertainImpedance

__all__ = [
    "AMPLIFICATION",
    "COST_UNITS",
    "MARGIN_CLASSES",
    "MU_COMPARISON_OMEGA",
    "REFERENCE_REGULATOR",
    "AmplificationStudy",
    "CostMinimum",
    "SeedFormComparison",
    "amplification_study",
    "cost_minima",
    "margin_classes",
    "margin_text",
    "mu_comparison",
    "seed_form_comparison",
    "verified_complementary_stable",
    "write_amplification_report",
]

#: Force amplification β_o/β_e (β_o = 1, β_e = 1/5, §2.5.2).
AMPLIFICATION = 5.0
#: The admittance of the seed's impact tests: β_o/c_v = 0.017, m_v/c_v = 0.005 (§2.6.2).
REFERENCE_REGULATOR = Admittance(gain=0.017, time_constant=0.005)
#: The (β_o/c_v, m_v/c_v) grid of the cost maps, log-spaced.
GAIN_GRID = np.logspace(-3, np.log10(0.3), 50)
TIME_CONSTANT_GRID = np.logspace(np.log10(0.002), np.log10(0.2), 50)
TRANSLATIONS = ("x", "y", "z")
#: A regulator near the stability boundary, for the μ-against-exact comparison.
MU_EXAMPLE_REGULATOR = Admittance(gain=0.05, time_constant=0.005)
#: Seed-style coarse grid, 60 points in [10⁻², 10²] rad/s. Its upper end lies below the
#: example's critical frequency (a joint resonance near 150 rad/s), so it is used only for a
#: grid-limited number labelled as such, never for a verdict.
MU_OMEGA = np.logspace(-2, 2, 60)
#: Grid of the μ-against-exact comparison: :data:`MU_OMEGA` extended 2 decades below and
#: 3 above at its density (``extended_grid``), 160 points in [10⁻⁴, 10⁵] rad/s, the band the
#: certified exact search starts from (ab13md costs ~10–300 ms per frequency here).
MU_COMPARISON_OMEGA = extended_grid(MU_OMEGA)
#: Quantity and unit of each cost map (eqs. 2.23–2.25).
COST_UNITS = {
    "C_beta": ("amplification cost C_β", "–"),
    "C_T": ("transparency cost C_T", "m/(N·s)"),
    "C_I": ("ITAE cost C_I", "m·s/N"),
}
#: The band where the seed's literal form is compared with the derivation at low frequency.
SEED_LOW_BAND = 0.1


@dataclass(frozen=True, kw_only=True)
class CostMinimum:
    """Minimum of one cost map over the complementary-stable grid points.

    Attributes
    ----------
    cost : str
        "C_beta", "C_T" or "C_I".
    value : float
        The cost there (unit of :data:`COST_UNITS`).
    index : tuple of int
        (gain index, time-constant index) in the grid.
    gain, time_constant : float
        β_o/c_v (m/(N·s)) and m_v/c_v (s) there.
    margin, lower : float
        Exact margin κ* and its certified lower bound there.
    capped_by : str
        What limits the margin there ("mass": at least the cap).
    complementary_stable : bool
        ``complementary_stable`` of the margin result there (margin ≥ 1, nominally stable);
        True by construction, since the candidates also have a certified lower bound ≥ 1.
    certified : bool
        The certified search closed there.
    n_admissible : int
        Number of grid points the minimum is taken over.
    unconstrained_value : float
        The map's minimum over all grid points, stable or not (for comparison only).
    """

    cost: str
    value: float
    index: tuple[int, int]
    gain: float
    time_constant: float
    margin: float
    lower: float
    capped_by: str
    complementary_stable: bool
    certified: bool
    n_admissible: int
    unconstrained_value: float


@dataclass(frozen=True, kw_only=True)
class SeedFormComparison:
    """The seed's literal two-port (2.58)–(2.65) against the derived one, z axis.

    The literal form returns the port position J q_tot, not the velocity, and counts the
    robot's mechanical response twice. Its velocity form is jω Y_seed.

    Attributes
    ----------
    literal_ratio_magnitude_error : float
        Below :data:`SEED_LOW_BAND` rad/s: largest ||Y_seed/Y| ω − 1| over the four entries
        (0 for a pure position-for-velocity misprint, Y_seed = Y/(jω)).
    literal_ratio_phase_error : float
        Below :data:`SEED_LOW_BAND` rad/s: largest |arg(Y_seed/Y) + 90°| (deg).
    velocity_low_band : float
        Below :data:`SEED_LOW_BAND` rad/s: largest ‖jω Y_seed − Y‖_F/‖Y‖_F.
    velocity_at : dict of float to float
        ω (rad/s) → ‖jω Y_seed − Y‖_F/‖Y‖_F at the grid point nearest ω.
    velocity_max : float
        Largest ‖jω Y_seed − Y‖_F/‖Y‖_F on the grid.
    velocity_max_omega : float
        Where it occurs (rad/s).
    ten_percent_omega : float
        Lowest grid frequency where it exceeds 0.1 (rad/s; NaN if nowhere).
    """

    literal_ratio_magnitude_error: float
    literal_ratio_phase_error: float
    velocity_low_band: float
    velocity_at: dict[float, float]
    velocity_max: float
    velocity_max_omega: float
    ten_percent_omega: float


@dataclass(frozen=True, kw_only=True)
class AmplificationStudy:
    """Results of the seed-000 two-port study at one configuration.

    Attributes
    ----------
    robot : ElasticJointRobot
    q : ndarray
        Configuration (rad).
    omega : ndarray
        Frequencies (rad/s).
    responses : dict
        Axis → per-axis Y (n_omega, 2, 2) for the reference regulator (physical variant).
    seed_responses : dict
        The same with the seed's literal (2.58)–(2.65).
    sampled_responses : dict
        The same with the 1 kHz outer loop (delay and sensor filters).
    seed_comparison : SeedFormComparison
        The seed's literal z-axis form against the derived one.
    costs : dict
        "C_beta", "C_T", "C_I" → (50, 50) maps over (gain, time constant) for the z axis.
    cost_minima : dict of str to CostMinimum
        Minimum of each map over the complementary-stable points of :attr:`margins`.
    reduced : ReducedModel
        Reduction of the z-axis model (app. 2.9.2).
    compliance : ndarray, shape (6, 6)
        Cartesian compliance J K_θ⁻¹ Jᵀ at q, K_θ = I (eq. 2.36).
    sensitivity : list of dict
        One row per varied parameter: label, factor, relative change of Y_z and the costs.
    margins : RobustStabilityMargin
        Certified exact margin map over the grid, z axis, human operator and stiff
        environment (§2.5.2).
    margin_seconds : float
        Time of the exact margin map in this run (s).
    mu_example : RobustStabilityMargin
        μ bounds for :data:`MU_EXAMPLE_REGULATOR` on :data:`MU_COMPARISON_OMEGA`
        (grid-limited: the μ method covers its grid).
    mu_seconds : float
        Time of that μ computation in this run (s).
    exact_example : RobustStabilityMargin
        The certified exact search for the same two-port, started from the same grid, so
        that ``per_frequency`` is reported on the frequencies of :attr:`mu_example`.
    grid_only_example : RobustStabilityMargin
        The exact method for the same two-port on :data:`MU_OMEGA` alone (``search="grid"``,
        grid-limited; shown only to explain why that grid is not enough).
    impact_margins : dict of float to RobustStabilityMargin
        β_o/c_v of the seed's impact tests (m_v/c_v = 0.005 s) → certified exact margin.
    end_effector_position : ndarray, shape (3,)
        The end-effector sensor's position at q (m).
    mass_matrix_eigenvalues : ndarray
        Eigenvalues of M(q) (kg·m²).
    transmitted_impedance_range : tuple of ndarray
        |Z_t,min|, |Z_t,max| of the z axis on :attr:`omega` (eqs. 2.19–2.20; N·s/m).
    margin_class_counts : dict of str to int
        Points of the margin map per class of :data:`MARGIN_CLASSES`.
    capped_lower_bounds : dict of float to int
        Certified lower bounds (rounded to 4 digits) of the points at the mass cap → count.
    classical : ClassicalComparison
        Passivity, Llewellyn and the Z-width test against the margin on the map (§2.1).
    """

    robot: ElasticJointRobot
    q: NDArray
    omega: NDArray
    responses: dict[str, NDArray]
    seed_responses: dict[str, NDArray]
    sampled_responses: dict[str, NDArray]
    seed_comparison: SeedFormComparison
    costs: dict[str, NDArray]
    cost_minima: dict[str, CostMinimum]
    reduced: ReducedModel
    compliance: NDArray
    sensitivity: list[dict[str, float | str]]
    margins: RobustStabilityMargin
    margin_seconds: float
    mu_example: RobustStabilityMargin
    mu_seconds: float
    exact_example: RobustStabilityMargin
    grid_only_example: RobustStabilityMargin
    impact_margins: dict[float, RobustStabilityMargin]
    end_effector_position: NDArray
    mass_matrix_eigenvalues: NDArray
    transmitted_impedance_range: tuple[NDArray, NDArray]
    margin_class_counts: dict[str, int]
    capped_lower_bounds: dict[float, int]
    classical: ClassicalComparison


def verified_complementary_stable(margins: RobustStabilityMargin) -> NDArray:
    """Points whose complementary stability is certified over all frequencies.

    Parameters
    ----------
    margins : RobustStabilityMargin
        A margin result (scalar or batch).

    Returns
    -------
    ndarray of bool
        Where the verdict is complementary stable
        (:attr:`~compliant.robust.RobustStabilityMargin.complementary_stable`: nominally
        stable, not grid-limited, certified over (0, ∞), certified lower bound ≥ 1).
    """
    return np.asarray(margins.complementary_stable, dtype=bool)


#: Classes of :func:`margin_classes`, in the order of their codes 0–4.
MARGIN_CLASSES = (
    "nominally unstable",
    "margin < 1",
    "undecided",
    "complementary stable",
    "at the mass cap",
)


def margin_classes(margins: RobustStabilityMargin) -> NDArray:
    """Classify each point of a margin map by what was verified there.

    Parameters
    ----------
    margins : RobustStabilityMargin
        A margin result (scalar or batch).

    Returns
    -------
    ndarray of int
        Codes into :data:`MARGIN_CLASSES`: 0 nominally unstable; 1 nominally stable with a
        verified destabilizing pair below 1 (margin < 1); 2 undecided (margin ≥ 1 but the
        certified lower bound < 1, or the search not certified); 3 complementary stable
        below the mass cap; 4 complementary stable, margin at the human-mass cap (at least
        the cap).
    """
    nominal = np.asarray(margins.nominal_stable, dtype=bool)
    below = nominal & (np.asarray(margins.margin, dtype=float) < 1.0)
    verified = verified_complementary_stable(margins)
    capped = verified & (np.asarray(margins.capped_by) == "mass")
    out = np.full(nominal.shape, 2, dtype=int)
    out[~nominal] = 0
    out[below] = 1
    out[verified] = 3
    out[capped] = 4
    return out


def cost_minima(
    costs: dict[str, NDArray], margins: RobustStabilityMargin
) -> dict[str, CostMinimum]:
    """Minimum of each cost map over the certified complementary-stable grid points.

    Parameters
    ----------
    costs : dict of str to ndarray, shape (n_gain, n_time_constant)
        Cost maps over :data:`GAIN_GRID` × :data:`TIME_CONSTANT_GRID`.
    margins : RobustStabilityMargin
        Margin map over the same grid.

    Returns
    -------
    dict of str to CostMinimum

    Raises
    ------
    ValueError
        If no grid point is complementary stable.
    """
    admissible = verified_complementary_stable(margins)
    if not admissible.any():
        raise ValueError("no grid point is complementary stable: the minima are undefined")
    out = {}
    for name, c in costs.items():
        c = np.asarray(c, dtype=float)
        i, j = (
            int(v) for v in np.unravel_index(np.argmin(np.where(admissible, c, np.inf)), c.shape)
        )
        out[name] = CostMinimum(
            cost=name,
            value=float(c[i, j]),
            index=(i, j),
            gain=float(GAIN_GRID[i]),
            time_constant=float(TIME_CONSTANT_GRID[j]),
            margin=float(np.asarray(margins.margin)[i, j]),
            lower=float(np.asarray(margins.lower)[i, j]),
            capped_by=str(np.asarray(margins.capped_by)[i, j]),
            complementary_stable=bool(np.asarray(margins.complementary_stable)[i, j]),
            certified=bool(np.asarray(margins.certified)[i, j]),
            n_admissible=int(admissible.sum()),
            unconstrained_value=float(c.min()),
        )
    return out


def seed_form_comparison(
    omega: NDArray, seed: NDArray, derived: NDArray, at: tuple[float, ...] = (1.0, 10.0, 100.0)
) -> SeedFormComparison:
    """Compare the seed's literal two-port with the derived one.

    Parameters
    ----------
    omega : ndarray, shape (n_omega,)
        Frequencies (rad/s).
    seed : ndarray, shape (n_omega, 2, 2)
        The literal form (2.58)–(2.65): port position per force (m/N).
    derived : ndarray, shape (n_omega, 2, 2)
        The derived two-port: port velocity per force (m/(N·s)).
    at : tuple of float
        Frequencies (rad/s) at which the velocity-form difference is reported.

    Returns
    -------
    SeedFormComparison
    """
    w = np.asarray(omega, dtype=float)
    s = 1j * w[:, None, None]
    low = w <= SEED_LOW_BAND
    ratio = seed / derived
    velocity = np.linalg.norm(s * seed - derived, axis=(-2, -1)) / np.linalg.norm(
        derived, axis=(-2, -1)
    )
    over = np.flatnonzero(velocity > 0.1)
    k = int(np.argmax(velocity))
    return SeedFormComparison(
        literal_ratio_magnitude_error=float(
            np.max(np.abs(np.abs(ratio[low]) * w[low, None, None] - 1.0))
        ),
        literal_ratio_phase_error=float(np.max(np.abs(np.angle(ratio[low], deg=True) + 90.0))),
        velocity_low_band=float(np.max(velocity[low])),
        velocity_at={float(x): float(velocity[np.argmin(np.abs(np.log(w / x)))]) for x in at},
        velocity_max=float(velocity[k]),
        velocity_max_omega=float(w[k]),
        ten_percent_omega=float(w[over[0]]) if over.size else float("nan"),
    )


def _costs_at(robot: ElasticJointRobot, q: NDArray, regulator: Admittance) -> dict[str, NDArray]:
    tp = TwoPort.from_robot(robot, q, regulator_o=regulator, amplification=AMPLIFICATION)
    return performance_costs(tp, "z", AMPLIFICATION)


def _sensitivity(robot: ElasticJointRobot, q: NDArray) -> list[dict[str, float | str]]:
    ref_Y = TwoPort.from_robot(robot, q, regulator_o=REFERENCE_REGULATOR).axis_response(
        DEFAULT_OMEGA, "z"
    )
    ref = _costs_at(robot, q, REFERENCE_REGULATOR)
    g = robot.gains
    rows: list[dict[str, float | str]] = []
    variants = {
        "joint stiffness K": lambda f: {"stiffness": robot.stiffness * f},
        "joint damping D₁": lambda f: {"damping": robot.damping * f},
        "rotor inertia B": lambda f: {"rotor_inertia": robot.rotor_inertia * f},
        "position gains K_P, K_D": lambda f: {
            "gains": dataclasses.replace(g, KP=g.KP * f, KD=g.KD * f)
        },
        "torque gains K_T, K_S": lambda f: {
            "gains": dataclasses.replace(g, KT=g.KT * f, KS=g.KS * f)
        },
    }
    for label, change in variants.items():
        for factor in (0.5, 2.0):
            varied = kuka_lwr4(**change(factor))
            Y = TwoPort.from_robot(varied, q, regulator_o=REFERENCE_REGULATOR).axis_response(
                DEFAULT_OMEGA, "z"
            )
            c = _costs_at(varied, q, REFERENCE_REGULATOR)
            rel = np.abs(Y - ref_Y) / np.maximum(np.abs(ref_Y), 1e-300)
            rows.append(
                {
                    "parameter": label,
                    "factor": factor,
                    "max_rel_change_Y": float(rel.max()),
                    "C_beta": float(c["C_beta"] / ref["C_beta"]),
                    "C_T": float(c["C_T"] / ref["C_T"]),
                    "C_I": float(c["C_I"] / ref["C_I"]),
                }
            )
    return rows


def amplification_study(pose: str = "fig_2_13") -> AmplificationStudy:
    """Run the seed-000 two-port study for the KUKA LWR 4+ at a named pose.

    Parameters
    ----------
    pose : str
        A key of :data:`compliant.robots.KUKA_LWR4_POSES`.
    """
    robot = kuka_lwr4()
    q = KUKA_LWR4_POSES[pose]
    w = DEFAULT_OMEGA

    def responses(**kw: object) -> dict[str, NDArray]:
        tp = TwoPort.from_robot(
            robot, q, regulator_o=REFERENCE_REGULATOR, amplification=AMPLIFICATION, **kw
        )
        return {axis: tp.axis_response(w, axis) for axis in TRANSLATIONS}

    data = load_kuka_lwr4_data()["outer_loop"]
    loop = OuterLoop(
        sample_time=float(data["fri_sample_time"]["value"]),
        force_filter_bandwidth=2 * np.pi * float(data["force_filter"]["cutoff_hz"]),
    )
    grid = Admittance(gain=GAIN_GRID[:, None], time_constant=TIME_CONSTANT_GRID[None, :])
    reference = TwoPort.from_robot(robot, q, regulator_o=REFERENCE_REGULATOR)
    human, wall = UncertainImpedance.human(), UncertainImpedance.stiff_environment()
    grid_twoport = TwoPort.from_robot(robot, q, regulator_o=grid)
    t0 = time.perf_counter()
    margins = robust_stability_margin(grid_twoport, human, wall, omega=w, axis="z")
    margin_seconds = time.perf_counter() - t0
    example = TwoPort.from_robot(robot, q, regulator_o=MU_EXAMPLE_REGULATOR)
    with warnings.catch_warnings():
        # μ covers its grid only, and so does the grid-only exact run: both results carry
        # grid_limited=True and are labelled as such in the report.
        warnings.simplefilter("ignore", GridLimitedWarning)
        t0 = time.perf_counter()
        mu_example = robust_stability_margin(
            example, human, wall, omega=MU_COMPARISON_OMEGA, method="mu", extend=False, axis="z"
        )
        mu_seconds = time.perf_counter() - t0
        grid_only = robust_stability_margin(
            example, human, wall, omega=MU_OMEGA, search="grid", extend=False, axis="z"
        )
    exact_example = robust_stability_margin(
        example, human, wall, omega=MU_COMPARISON_OMEGA, extend=False, axis="z"
    )
    impact = {
        g: robust_stability_margin(
            TwoPort.from_robot(robot, q, regulator_o=Admittance(gain=g, time_constant=0.005)),
            human,
            wall,
            omega=w,
            axis="z",
        )
        for g in (0.0115, 0.017, 0.033)
    }
    physical, seed = responses(), responses(variant="seed")
    costs = _costs_at(robot, q, grid)
    classical = classical_comparison(
        classical_tests(grid_twoport, wall, omega=w, axis="z"), margins, costs
    )
    classes = margin_classes(margins)
    at_cap = np.asarray(margins.capped_by) == "mass"
    capped = np.unique(
        np.round(np.asarray(margins.lower, dtype=float)[at_cap], 4), return_counts=True
    )
    return AmplificationStudy(
        robot=robot,
        q=q,
        omega=w,
        responses=physical,
        seed_responses=seed,
        sampled_responses=responses(outer_loop=loop),
        seed_comparison=seed_form_comparison(w, seed["z"], physical["z"]),
        costs=costs,
        cost_minima=cost_minima(costs, margins),
        reduced=reference.reduced_axis_model("z"),
        compliance=robot.cartesian_compliance(q),
        sensitivity=_sensitivity(robot, q),
        margins=margins,
        margin_seconds=margin_seconds,
        mu_example=mu_example,
        mu_seconds=mu_seconds,
        exact_example=exact_example,
        grid_only_example=grid_only,
        impact_margins=impact,
        end_effector_position=robot.frame_position(q, robot.frames.end_effector),
        mass_matrix_eigenvalues=np.linalg.eigvalsh(robot.linearize(q).M),
        transmitted_impedance_range=(
            np.abs(transmitted_impedance_min(physical["z"])),
            np.abs(transmitted_impedance_max(physical["z"])),
        ),
        margin_class_counts={
            name: int(np.sum(classes == k)) for k, name in enumerate(MARGIN_CLASSES)
        },
        capped_lower_bounds={float(b): int(c) for b, c in zip(*capped, strict=True)},
        classical=classical,
    )


def _relative_difference(a: NDArray, b: NDArray) -> float:
    return float(np.max(np.linalg.norm(a - b, axis=(-2, -1)) / np.linalg.norm(b, axis=(-2, -1))))


def _mass_cap() -> float:
    """κ at which a mass of the human or stiff-environment box reaches zero."""
    return min(
        UncertainImpedance.human().mass_limit, UncertainImpedance.stiff_environment().mass_limit
    )


def margin_text(margin: float, lower: float, capped_by: str, certified: bool) -> str:
    """Words for one exact margin, saying what it certifies.

    Parameters
    ----------
    margin, lower : float
        The margin (a verified destabilizing scale, or the mass cap) and its certified lower
        bound.
    capped_by : str
        ``capped_by`` of the result ("mass": no destabilizing pair below the cap).
    certified : bool
        Whether the certified search closed.

    Returns
    -------
    str
    """
    if capped_by == "mass":
        text = f"at least {margin:.3g} (limited by the human mass range; certified ≥ {lower:.4g})"
    elif capped_by == "unstable nominal":
        text = "none (nominally unstable)"
    else:
        text = f"{margin:.4f} (certified ≥ {lower:.4f})"
    return text if certified else f"{text}, certified search NOT closed"


def _summary(study: AmplificationStudy, figures: list[Path]) -> str:
    robot, q = study.robot, study.q
    Yz = study.responses["z"]
    ee = study.end_effector_position
    zmin, zmax = study.transmitted_impedance_range
    g = robot.gains
    sc = study.seed_comparison
    at = ", ".join(f"{v:.3g} at {w:g} rad/s" for w, v in sc.velocity_at.items())
    lines = [
        "# Seed 000: KUKA LWR 4+ two-port and performance indices",
        "",
        "Model data: `src/compliant/robots/data/kuka_lwr4.json` (sources and assumptions),",
        "derivation: `docs/twoport.md`, model choices: `docs/kuka_lwr4.md`.",
        "",
        "## Model",
        "",
        f"- pose `fig_2_13`: q = {np.round(np.rad2deg(q), 2).tolist()} deg; end-effector sensor at"
        f" {np.round(ee, 4).tolist()} m",
        f"- total link mass {sum(robot.model.inertias[i].mass for i in range(1, 8)):.2f} kg;"
        f" M(q) eigenvalues {np.round(study.mass_matrix_eigenvalues, 4).tolist()} kg·m²",
        f"- K = {robot.stiffness.round(0).tolist()} N·m/rad; D₁ = "
        f"{robot.damping.round(3).tolist()} N·m·s/rad; B = {robot.rotor_inertia.tolist()} kg·m²",
        f"- K_P = {g.KP.round(0).tolist()}; K_D = {g.KD.round(1).tolist()}; "
        f"K_T = {g.KT.round(2).tolist()}; K_S = {g.KS.round(4).tolist()}",
        "- Cartesian compliance J K_θ⁻¹ Jᵀ (K_θ = I), translational diagonal: "
        f"{np.round(np.diag(study.compliance)[:3], 4).tolist()} m/N",
        f"- reference regulator: admittance β_o/c_v = {float(REFERENCE_REGULATOR.gain)}, "
        f"m_v/c_v = {float(REFERENCE_REGULATOR.time_constant)} s, amplification {AMPLIFICATION:g}",
        "",
        "## Checks",
        "",
        f"- Y_eo,z at ω = {study.omega[0]:g} rad/s: {abs(Yz[0, 1, 0]):.6g} m/(N·s) "
        f"(hand derivation: β_o/c_v = {float(REFERENCE_REGULATOR.gain):g}); "
        f"Y_ee,z: {abs(Yz[0, 1, 1]):.6g} (β_e/c_v = {float(REFERENCE_REGULATOR.gain) / 5:g})",
        "- seed's literal (2.58)–(2.65) against the single-robot derivation, z axis. The printed "
        "form returns the port position J q_tot where the two-port needs the velocity (the "
        "factor s is missing), and it adds the robot's mechanical response twice (the factor "
        f"2). Below {SEED_LOW_BAND:g} rad/s its entries are Y/(jω): |Y_seed/Y|·ω − 1 within "
        f"{sc.literal_ratio_magnitude_error:.1e}, arg(Y_seed/Y) within "
        f"{sc.literal_ratio_phase_error:.2f}° of −90°. Its velocity form jω·Y_seed against the "
        f"derived Y, ‖jω·Y_seed − Y‖_F/‖Y‖_F: ≤ {sc.velocity_low_band:.1e} below "
        f"{SEED_LOW_BAND:g} rad/s, {at}; it exceeds 0.1 from {sc.ten_percent_omega:.3g} "
        f"rad/s on and peaks at {sc.velocity_max:.3g} at {sc.velocity_max_omega:.3g} rad/s "
        "(the end of the grid)",
        "- 1 kHz outer loop (delay, 100 Hz sensor filters) against the continuous loop, z: "
        "largest ‖Y_sampled − Y‖_F/‖Y‖_F "
        f"{_relative_difference(study.sampled_responses['z'], Yz):.3g}",
        f"- model reduction (app. 2.9.2), z axis: {study.reduced.full.nstates} states, "
        f"{study.reduced.n_removed} with Hankel singular values < 1e-7 removed; reduced model "
        f"{'stable' if study.reduced.stable else 'UNSTABLE'}, largest relative error "
        f"{study.reduced.max_relative_error:.2e}",
        "",
        "## Transmitted impedance, z axis (eqs. 2.19–2.20)",
        "",
        "| ω (rad/s) | abs Z_t,min (N·s/m) | abs Z_t,max (N·s/m) |",
        "|---|---|---|",
    ]
    for k in (0, 50, 100, 150, 199):
        lines.append(f"| {study.omega[k]:.3g} | {zmin[k]:.4g} | {zmax[k]:.4g} |")
    m = study.margins
    n_points = int(np.size(m.margin))
    first = next(iter(study.cost_minima.values()))
    lines += [
        "",
        "## Cost maps, z axis (Figs. 2.8–2.10)",
        "",
        f"Minima over the {first.n_admissible} of {n_points} grid points that are complementary "
        "stable (nominally stable, certified margin lower bound ≥ 1, see below); the other "
        "points are excluded (hatched in the figures).",
        "",
        "| cost | unit | minimum | at β_o/c_v (m/(N·s)) | at m_v/c_v (s) | margin there |",
        "|---|---|---|---|---|---|",
    ]
    for name, c in study.cost_minima.items():
        lines.append(
            f"| {name} | {COST_UNITS[name][1]} | {c.value:.4g} | {c.gain:.4g} | "
            f"{c.time_constant:.4g} | {margin_text(c.margin, c.lower, c.capped_by, c.certified)} |"
        )
    lines += [
        "",
        "C_I is the ITAE (2.25) of the step response of Y_eo over τ = 1 s, ε measured "
        "against the set point Y_eo(0).",
        "",
        "## Sensitivity to the assumed joint parameters (z axis, reference regulator)",
        "",
        "| parameter | factor | largest relative change of Y_z entries | C_β ratio | "
        "C_T ratio | C_I ratio |",
        "|---|---|---|---|---|---|",
    ]
    for row in study.sensitivity:
        lines.append(
            f"| {row['parameter']} | {row['factor']:g} | {row['max_rel_change_Y']:.3g} "
            f"| {row['C_beta']:.3g} | {row['C_T']:.3g} | {row['C_I']:.3g} |"
        )
    nominal = np.asarray(m.nominal_stable, dtype=bool)
    count = study.margin_class_counts
    certified = np.asarray(m.certified, dtype=bool)
    capped = np.asarray(m.capped_by) == "mass"
    cap = _mass_cap()
    cap_bounds = ", ".join(
        f"{b:.4f} at {c}" for b, c in sorted(study.capped_lower_bounds.items(), key=lambda x: -x[0])
    )
    search = (
        "grid-limited (NOT certified)"
        if m.grid_limited
        else f"the search closed at {int(np.sum(certified & nominal))} of the "
        f"{int(nominal.sum())} nominally stable grid points"
    )
    lines += [
        "",
        "## Complementary stability, z axis (Fig. 2.7 analogue)",
        "",
        "Human operator m ∈ [0.1, 4.1] kg, c ∈ [0.01, 41] N·s/m, k ∈ [1, 401] N/m; stiff "
        "environment m ∈ [0.1, 1] kg, c ∈ [50, 300] N·s/m, k ∈ [4e4, 2.6e5] N/m (§2.5.2). "
        "Exact method (docs/robust.md), certified search over all frequencies "
        f"ω ≥ {m.band[0]:g} rad/s (s = 0 and s = ∞ in closed form), started from the seed's "
        f"{study.omega.size} frequencies extended 2 decades below and 3 above; {search}.",
        "",
        f"Of the {n_points} grid points (β_o/c_v, m_v/c_v):",
        "",
        "- complementary stable (nominally stable, certified margin lower bound ≥ 1): "
        f"{count['complementary stable'] + count['at the mass cap']} "
        f"({(count['complementary stable'] + count['at the mass cap']) / n_points:.1%}), of "
        f"which {count['at the mass cap']} at the mass cap",
        f"- nominally stable, margin < 1 (a verified destabilizing pair inside the boxes): "
        f"{count['margin < 1']} ({count['margin < 1'] / n_points:.1%})",
        f"- nominally unstable: {count['nominally unstable']} "
        f"({count['nominally unstable'] / n_points:.1%})",
        f"- undecided (margin ≥ 1, but the certified lower bound is below 1): "
        f"{count['undecided']}; counted neither stable nor unstable",
        f"- a margin of {cap:.3g} means at least {cap:.3g}: limited by the human mass range (the "
        f"box's mass reaches zero at κ = {cap:.3g}, where the loop's degree would change). "
        f"{int(capped.sum())} points ({np.mean(capped):.1%}) are at the cap; the certified "
        f"search excludes instability below {cap_bounds} of them (the gap widens where κ(ω) "
        "stays flat near the cap)",
        "- margin at the impact-test gains (m_v/c_v = 0.005 s, §2.6.2): "
        + "; ".join(
            f"β_o/c_v = {gain:g}: "
            + margin_text(float(r.margin), float(r.lower), str(r.capped_by), bool(r.certified))
            for gain, r in study.impact_margins.items()
        ),
        f"- exact margin map computed in {study.margin_seconds:.2f} s in this run",
    ]
    lines += _mu_lines(study)
    lines += classical_lines(study.classical, GAIN_GRID, TIME_CONSTANT_GRID)
    lines += ["", "## Figures", ""] + [f"- `{f.name}`" for f in figures]
    return "\n".join(lines) + "\n"


def mu_comparison(study: AmplificationStudy) -> dict[str, float | int | bool]:
    """The μ bounds against the certified exact search for :data:`MU_EXAMPLE_REGULATOR`.

    Uses only the results' public fields (margin, lower, upper, per_frequency, omega), so it
    holds whichever algorithm supplies the μ bounds.

    Parameters
    ----------
    study : AmplificationStudy

    Returns
    -------
    dict
        ``bracketed``: the exact margin lies in the μ interval [lower, upper] (relative slack
        1e-5); ``n_finite``: grid frequencies with κ(ω) below the cap, ``omega_min`` and
        ``omega_max`` their range (rad/s); ``n_above_cap``: frequencies with κ(ω) = ∞ (no
        destabilizing pair below the cap); ``n_pruned``: frequencies not reported (NaN);
        ``pointwise``: 1/μ_upper(ω) ≤ κ(ω) wherever κ(ω) is finite (slack 1e-5).

    Raises
    ------
    ValueError
        If the two results are not reported on the same frequencies.
    """
    mu, ex = study.mu_example, study.exact_example
    if not np.array_equal(mu.omega, ex.omega):
        raise ValueError("the μ and exact results are not reported on the same frequencies")
    k = np.asarray(ex.per_frequency, dtype=float)
    finite = np.isfinite(k)
    bound = np.asarray(mu.per_frequency, dtype=float)[finite]
    w = np.asarray(ex.omega)[finite]
    return {
        "bracketed": bool(
            mu.lower <= ex.margin * (1 + 1e-5) and ex.margin <= mu.upper * (1 + 1e-5)
        ),
        "n_finite": int(finite.sum()),
        "omega_min": float(w.min()) if w.size else float("nan"),
        "omega_max": float(w.max()) if w.size else float("nan"),
        "n_above_cap": int(np.sum(np.isinf(k))),
        "n_pruned": int(np.sum(np.isnan(k))),
        "pointwise": bool(np.all(bound <= k[finite] * (1 + 1e-5))),
    }


def _mu_lines(study: AmplificationStudy) -> list[str]:
    mu, ex, coarse = study.mu_example, study.exact_example, study.grid_only_example
    w = mu.omega
    cmp = mu_comparison(study)
    verdict = (
        ("complementary stable" if ex.lower >= 1 else "not complementary stable")
        if bool(ex.certified) and not ex.grid_limited
        else "no verdict (certified search not closed)"
    )
    return [
        "",
        "### μ against exact",
        "",
        f"Regulator β_o/c_v = {float(MU_EXAMPLE_REGULATOR.gain):g}, m_v/c_v = "
        f"{float(MU_EXAMPLE_REGULATOR.time_constant):g} s. Grid of the comparison: {w.size} "
        f"log-spaced frequencies in [{w[0]:g}, {w[-1]:g}] rad/s ({MU_OMEGA.size} points in "
        f"[{MU_OMEGA[0]:g}, {MU_OMEGA[-1]:g}] rad/s extended 2 decades below and 3 above at the "
        "same density), the same frequencies for both methods.",
        "",
        f"- certified exact margin {ex.margin:.4f} (certified in [{ex.lower:.6f}, "
        f"{ex.upper:.6f}] over ω ≥ {ex.band[0]:g} rad/s) at ω* = "
        f"{ex.critical_frequency:.2f} rad/s: {verdict}",
        f"- μ bounds (ab13md) on the grid above: margin in [{mu.lower:.4f}, {mu.upper:.4f}]"
        + (" (grid-limited: μ covers its grid)" if mu.grid_limited else "")
        + "; the certified exact margin lies in this interval: "
        + ("yes" if cmp["bracketed"] else "NO"),
        f"- per frequency: κ(ω) is below the cap at {cmp['n_finite']} grid frequencies "
        f"({cmp['omega_min']:.3g}–{cmp['omega_max']:.3g} rad/s), and 1/μ_upper(ω) ≤ κ(ω) at "
        "each of them: " + ("yes" if cmp["pointwise"] else "NO") + f"; at {cmp['n_above_cap']} "
        "no destabilizing pair exists below the cap"
        + (f", {cmp['n_pruned']} were pruned by the search" if cmp["n_pruned"] else ""),
        f"- grid-limited, not a verdict: on the {MU_OMEGA.size} frequencies in "
        f"[{MU_OMEGA[0]:g}, {MU_OMEGA[-1]:g}] rad/s alone the exact method finds "
        f"{coarse.margin:.4f} at {coarse.critical_frequency:.3g} rad/s; the critical frequency "
        f"{ex.critical_frequency:.2f} rad/s (a joint resonance) lies above that grid, so the "
        "comparison there says nothing about stability",
        f"- the μ bounds for this one two-port took {study.mu_seconds:.1f} s "
        f"({study.mu_seconds / w.size * 1e3:.0f} ms per frequency), the exact margin map of "
        f"all {np.size(study.margins.margin)} grid points above {study.margin_seconds:.1f} s",
    ]


def write_amplification_report(out_dir: str | Path, progress: TextIO | None = None) -> list[Path]:
    """Write the seed-000 figures and ``summary.md`` into ``out_dir``.

    ``progress``: a text stream for the stages as they run (none by default).

    Returns
    -------
    list of Path
        The files written.
    """
    from compliant.plotting.amplification import amplification_figures

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    stages = Stages("amplification", 3, progress)
    with stages.stage("model, margin map (2,500 two-ports, certified), μ example and costs"):
        study = amplification_study()
    with stages.stage("figures"):
        figures = amplification_figures(
            study, kuka_lwr4_trajectory(), GAIN_GRID, TIME_CONSTANT_GRID, out
        )
    summary = out / "summary.md"
    with stages.stage("summary"):
        summary.write_text(_summary(study, figures), encoding="utf-8")
    return [*figures, summary]
