"""Seed 000 before stability: the KUKA LWR 4+ two-port and its performance indices.

:func:`amplification_study` computes the per-axis two-ports at the Fig. 2.13 pose, the
transmitted-impedance range, the cost maps C_β, C_T, C_I over the admittance grid
(β_o/c_v, m_v/c_v) (analogues of Figs. 2.8–2.10, before the stability filter), the model
reduction of app. 2.9.2, and a sensitivity study of the assumed joint parameters;
:func:`write_amplification_report` writes figures and ``summary.md``.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from compliant.controllers import Admittance
from compliant.robots import KUKA_LWR4_POSES, ElasticJointRobot, kuka_lwr4, kuka_lwr4_trajectory
from compliant.robots.kuka_lwr4 import load_kuka_lwr4_data
from compliant.robust import RobustStabilityMargin, robust_stability_margin
from compliant.twoport import (
    DEFAULT_OMEGA,
    OuterLoop,
    ReducedModel,
    TwoPort,
    amplification_cost,
    itae,
    transmitted_impedance_max,
    transmitted_impedance_min,
    transparency_cost,
)
from compliant.uncertainty import UncertainImpedance

__all__ = [
    "AMPLIFICATION",
    "REFERENCE_REGULATOR",
    "AmplificationStudy",
    "amplification_study",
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
#: Coarse grid of the μ comparison (ab13md costs ~10–300 ms per frequency here).
MU_OMEGA = np.logspace(-2, 2, 60)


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
    costs : dict
        "C_beta", "C_T", "C_I" → (50, 50) maps over (gain, time constant) for the z axis.
    reduced : ReducedModel
        Reduction of the z-axis model (app. 2.9.2).
    compliance : ndarray, shape (6, 6)
        Cartesian compliance J K_θ⁻¹ Jᵀ at q, K_θ = I (eq. 2.36).
    sensitivity : list of dict
        One row per varied parameter: label, factor, relative change of Y_z and the costs.
    margins : RobustStabilityMargin
        Exact margin map over the grid, z axis, human operator and stiff environment (§2.5.2).
    margin_seconds : float
        Time of the exact margin map in this run (s).
    mu_example : RobustStabilityMargin
        μ bounds on a coarse grid for :data:`MU_EXAMPLE_REGULATOR`.
    mu_seconds : float
        Time of that μ computation in this run (s).
    exact_example : RobustStabilityMargin
        The exact method for the same two-port and grid.
    impact_margins : dict
        β_o/c_v of the seed's impact tests (m_v/c_v = 0.005 s) → exact margin.
    """

    robot: ElasticJointRobot
    q: NDArray
    omega: NDArray
    responses: dict[str, NDArray]
    seed_responses: dict[str, NDArray]
    sampled_responses: dict[str, NDArray]
    costs: dict[str, NDArray]
    reduced: ReducedModel
    compliance: NDArray
    sensitivity: list[dict[str, float | str]]
    margins: RobustStabilityMargin
    margin_seconds: float
    mu_example: RobustStabilityMargin
    mu_seconds: float
    exact_example: RobustStabilityMargin
    impact_margins: dict[float, float]


def _costs_at(robot: ElasticJointRobot, q: NDArray, regulator: Admittance) -> dict[str, NDArray]:
    tp = TwoPort.from_robot(robot, q, regulator_o=regulator, amplification=AMPLIFICATION)
    Y = tp.axis_response(DEFAULT_OMEGA, "z")
    t, y, sp = tp.step_response_eo("z")
    return {
        "C_beta": amplification_cost(Y, AMPLIFICATION),
        "C_T": transparency_cost(Y),
        "C_I": itae(t, y, sp),
    }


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
    t0 = time.perf_counter()
    margins = robust_stability_margin(
        TwoPort.from_robot(robot, q, regulator_o=grid), human, wall, omega=w, axis="z"
    )
    margin_seconds = time.perf_counter() - t0
    example = TwoPort.from_robot(robot, q, regulator_o=MU_EXAMPLE_REGULATOR)
    t0 = time.perf_counter()
    mu_example = robust_stability_margin(
        example, human, wall, omega=MU_OMEGA, method="mu", extend=False, axis="z"
    )
    mu_seconds = time.perf_counter() - t0
    impact = {
        g: float(
            robust_stability_margin(
                TwoPort.from_robot(robot, q, regulator_o=Admittance(gain=g, time_constant=0.005)),
                human,
                wall,
                omega=w,
                axis="z",
            ).margin
        )
        for g in (0.0115, 0.017, 0.033)
    }
    return AmplificationStudy(
        robot=robot,
        q=q,
        omega=w,
        responses=responses(),
        seed_responses=responses(variant="seed"),
        sampled_responses=responses(outer_loop=loop),
        costs=_costs_at(robot, q, grid),
        reduced=reference.reduced_axis_model("z"),
        compliance=robot.cartesian_compliance(q),
        sensitivity=_sensitivity(robot, q),
        margins=margins,
        margin_seconds=margin_seconds,
        mu_example=mu_example,
        mu_seconds=mu_seconds,
        exact_example=robust_stability_margin(
            example, human, wall, omega=MU_OMEGA, search="grid", extend=False, axis="z"
        ),
        impact_margins=impact,
    )


def _relative_difference(a: NDArray, b: NDArray) -> float:
    return float(np.max(np.linalg.norm(a - b, axis=(-2, -1)) / np.linalg.norm(b, axis=(-2, -1))))


def _summary(study: AmplificationStudy, figures: list[Path]) -> str:
    robot, q = study.robot, study.q
    lin = robot.linearize(q)
    Yz = study.responses["z"]
    ee = robot.frame_position(q, robot.frames.end_effector)
    zmin = np.abs(transmitted_impedance_min(Yz))
    zmax = np.abs(transmitted_impedance_max(Yz))
    best = {k: np.unravel_index(np.argmin(v), v.shape) for k, v in study.costs.items()}
    g = robot.gains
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
        f" M(q) eigenvalues {np.round(np.linalg.eigvalsh(lin.M), 4).tolist()} kg·m²",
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
        f"- seed's literal (2.58)–(2.65) against the single-robot derivation, z axis: largest "
        f"relative difference {_relative_difference(study.seed_responses['z'], Yz):.3g} "
        "(ERRATA item 2: factor 2 and a missing s)",
        f"- 1 kHz outer loop (delay, 100 Hz sensor filters) against the continuous loop, z: "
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
    lines += [
        "",
        "## Cost maps, z axis, before the stability filter (Figs. 2.8–2.10)",
        "",
        "| cost | minimum | at β_o/c_v | at m_v/c_v (s) |",
        "|---|---|---|---|",
    ]
    for name, (i, j) in best.items():
        lines.append(
            f"| {name} | {study.costs[name][i, j]:.4g} | {GAIN_GRID[i]:.4g} | "
            f"{TIME_CONSTANT_GRID[j]:.4g} |"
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
    m = study.margins
    stable = np.asarray(m.complementary_stable)
    mu, ex = study.mu_example, study.exact_example
    k = ex.per_frequency
    finite = np.isfinite(k)
    inside = bool(np.all(1.0 / mu.mu_upper[finite] <= k[finite] * (1 + 1e-5)))
    lines += [
        "",
        "## Complementary stability, z axis (Fig. 2.7 analogue)",
        "",
        "Human operator m ∈ [0.1, 4.1] kg, c ∈ [0.01, 41] N·s/m, k ∈ [1, 401] N/m; stiff "
        "environment m ∈ [0.1, 1] kg, c ∈ [50, 300] N·s/m, k ∈ [4e4, 2.6e5] N/m (§2.5.2). "
        "Exact method (docs/robust.md) on the seed's 200 frequencies, searched 2 decades below "
        "and 3 above (extended grid), with refinement.",
        "",
        f"- complementary stable (margin ≥ 1): {stable.mean():.1%} of the "
        f"{stable.size} grid points; nominally unstable: "
        f"{np.mean(~np.asarray(m.nominal_stable)):.1%}",
        f"- margins are capped at {min(UncertainImpedance.human().mass_limit, 1e9):.3g}, where "
        "the human mass box reaches zero (the loop's degree would change): "
        f"{np.mean(np.asarray(m.capped_by) == 'mass'):.1%} of the grid",
        "- margin at the impact-test gains (m_v/c_v = 0.005 s, §2.6.2): "
        + ", ".join(f"β_o/c_v = {g:g}: {v:.4f}" for g, v in study.impact_margins.items()),
        f"- exact margin map computed in {study.margin_seconds:.2f} s in this run",
        "",
        f"μ against exact for β_o/c_v = {float(MU_EXAMPLE_REGULATOR.gain):g}, m_v/c_v = "
        f"{float(MU_EXAMPLE_REGULATOR.time_constant):g} s on {MU_OMEGA.size} frequencies: "
        f"μ bounds give a margin in [{mu.lower:.4f}, {mu.upper:.4f}], the exact method "
        f"{ex.margin:.4f} on the same grid; 1/μ_upper(ω) ≤ κ(ω) at every frequency: "
        f"{'yes' if inside else 'NO'}. The μ bounds for this one two-port took "
        f"{study.mu_seconds:.1f} s ({study.mu_seconds / MU_OMEGA.size * 1e3:.0f} ms per "
        "frequency), the exact margin map of all grid points above "
        f"{study.margin_seconds:.1f} s.",
    ]
    lines += ["", "## Figures", ""] + [f"- `{f.name}`" for f in figures]
    return "\n".join(lines) + "\n"


def write_amplification_report(out_dir: str | Path) -> list[Path]:
    """Write the seed-000 figures and ``summary.md`` into ``out_dir``.

    Returns
    -------
    list of Path
        The files written.
    """
    from compliant.plotting.amplification import amplification_figures

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    study = amplification_study()
    figures = amplification_figures(
        study, kuka_lwr4_trajectory(), GAIN_GRID, TIME_CONSTANT_GRID, out
    )
    summary = out / "summary.md"
    summary.write_text(_summary(study, figures), encoding="utf-8")
    return [*figures, summary]
