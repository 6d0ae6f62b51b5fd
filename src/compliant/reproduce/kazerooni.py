"""Reproduction of seed 001's worked examples: every printed value against the library.

:func:`reproduce_kazerooni` computes, from the seed's inputs only, each quantity the seed
prints for Examples 6.1 and 6.2, appendix B and chapter 7, and checks the seed's
qualitative robustness statements against the uncertainty bound :data:`EXAMPLE_6_1_BOUND`
(documented in ``docs/kazerooni.md``). :func:`write_kazerooni_report` adds the figures and
``summary.md``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import control
import numpy as np
from numpy.typing import ArrayLike, NDArray

from compliant.design.impedance_design import (
    ImpedanceDesign,
    design_impedance_controller,
    force_free_inertia,
)
from compliant.design.ltr import design_ltr_observer, transmission_zeros
from compliant.design.robustness import BendingModeBound
from compliant.impedance import TargetImpedance, modal_matrix
from compliant.plant import ManipulatorModel
from compliant.reproduce.kazerooni_data import (
    APPENDIX_B,
    CHAPTER_7,
    EXAMPLE_6_1,
    EXAMPLE_6_2,
    DesignCase,
    example_6_1_inertia_and_jacobian,
)

__all__ = [
    "DEFAULT_TOLERANCE",
    "EXAMPLE_6_1_BOUND",
    "KazerooniReproduction",
    "StatementCheck",
    "ValueComparison",
    "build_case",
    "relative_error",
    "reproduce_kazerooni",
    "write_kazerooni_report",
]

#: Relative tolerance against printed values (ERRATA 1: inputs are printed to 4–5 digits).
DEFAULT_TOLERANCE = 5e-3

#: e(ω) for Example 6.1 (ERRATA 10): 0.4 at low frequency, 2 at the 35 Hz bending mode.
EXAMPLE_6_1_BOUND = BendingModeBound(e0=0.4, omega_v=220.0, e_peak=2.0)

#: Frequency grid of the robustness tests and figures (rad/s).
OMEGA = np.logspace(-2, 4, 1500)
#: Bands used to compare robustness "at low frequencies" and "at high frequencies".
LOW_BAND = (0.1, 10.0)
HIGH_BAND = (220.0, 2200.0)


@dataclass(frozen=True, kw_only=True)
class ValueComparison:
    """One printed seed value next to the computed one.

    ``rel_error`` is max_k |c_k − p_k| / max(|p_k|, 0.01 max|p|): entrywise relative
    error, with entries below 1 % of the largest compared relative to that 1 %.
    """

    example: str
    quantity: str
    printed: NDArray
    computed: NDArray
    rel_error: float
    tolerance: float = DEFAULT_TOLERANCE
    note: str = ""

    @property
    def passed(self) -> bool:
        """Whether the relative error is within tolerance."""
        return self.rel_error <= self.tolerance


@dataclass(frozen=True, kw_only=True)
class StatementCheck:
    """A qualitative statement of the seed and whether the computation reproduces it."""

    example: str
    statement: str
    reproduced: bool
    evidence: str


@dataclass(frozen=True, kw_only=True)
class KazerooniReproduction:
    """All comparisons and statement checks of seed 001."""

    comparisons: list[ValueComparison]
    statements: list[StatementCheck]
    designs: dict[str, ImpedanceDesign]

    def largest_errors(self) -> dict[str, float]:
        """Largest relative error per example."""
        out: dict[str, float] = {}
        for c in self.comparisons:
            out[c.example] = max(out.get(c.example, 0.0), c.rel_error)
        return out


def relative_error(computed: ArrayLike, printed: ArrayLike, floor: float = 0.01) -> float:
    """Entrywise relative error with a floor of ``floor`` times the largest printed entry."""
    c, p = np.asarray(computed), np.asarray(printed)
    scale = np.maximum(np.abs(p), floor * np.abs(p).max())
    return float(np.max(np.abs(c - p) / scale))


def _compare(
    example: str, quantity: str, computed: ArrayLike, printed: ArrayLike, **kw: object
) -> ValueComparison:
    c, p = np.asarray(computed), np.asarray(printed)
    return ValueComparison(
        example=example,
        quantity=quantity,
        printed=p,
        computed=c,
        rel_error=relative_error(c, p),
        **kw,
    )


def _match(computed: NDArray, printed: NDArray) -> NDArray:
    """Index into ``computed`` of the nearest value to each printed value (one-to-one)."""
    free = list(range(len(computed)))
    idx = []
    for p in printed:
        j = min(free, key=lambda k: abs(computed[k] - p))
        free.remove(j)
        idx.append(j)
    return np.array(idx)


def _align_columns(computed: NDArray, printed: NDArray) -> NDArray:
    """Scale each computed column onto the printed one (eigenvectors are defined up to scale)."""
    out = np.empty_like(printed, dtype=float)
    for k in range(printed.shape[1]):
        c, p = computed[:, k], printed[:, k]
        scale = np.vdot(c, p) / np.vdot(c, c)
        out[:, k] = (c * scale).real
    return out


def build_case(case: DesignCase, alpha: float | None = None) -> ImpedanceDesign:
    """Design the controller of a chapter-6 case (optionally with another α)."""
    plant = ManipulatorModel(M=case.M, Jc=case.Jc, actuator_bandwidths=case.actuator_bandwidths)
    J = force_free_inertia(plant) if case.force_free else case.J
    target = TargetImpedance(J=J, C=case.C, K=case.K)
    a = case.alpha if alpha is None else alpha
    return design_impedance_controller(plant, target, alpha=a)


def _eigen_comparisons(label: str, design: ImpedanceDesign, case: DesignCase) -> list:
    out = []
    pr = case.printed
    lam = design.target.eigenvalues
    if "Lambda" in pr:
        j = _match(lam, pr["Lambda"])
        out.append(_compare(label, "Λ (target eigenvalues)", lam[j], pr["Lambda"]))
        if "V" in pr:
            V = design.target.joint_space_eigenvectors(design.plant.Jc)[:, j]
            out.append(
                _compare(label, "V (up to column scale)", _align_columns(V, pr["V"]), pr["V"])
            )
        if "U" in pr:
            n = design.plant.n
            cols = np.concatenate([j, 2 * n + np.arange(n)])
            U = design.U[:, cols]
            out.append(
                _compare(label, "U (up to column scale)", _align_columns(U, pr["U"]), pr["U"])
            )
    if "actuator_poles" in pr:
        out.append(
            _compare(
                label, "actuator poles α(−λ_a)", design.actuator_poles.real, pr["actuator_poles"]
            )
        )
    if "G" in pr:
        out.append(_compare(label, "G (eq. 5.26)", design.G, pr["G"]))
    if "Gd" in pr and np.abs(pr["Gd"]).max() > 0:
        out.append(_compare(label, "G_d (eq. 5.37)", design.Gd, pr["Gd"]))
    if "Gt_dc" in pr:
        dc = np.diag(np.linalg.inv(design.target.K))
        out.append(_compare(label, "G_t(0) diagonal", dc, pr["Gt_dc"]))
    return out


def _band_min(omega: NDArray, values: NDArray, band: tuple[float, float]) -> float:
    sel = (omega >= band[0]) & (omega <= band[1])
    return float(values[sel].min())


def _example_6_1(comparisons: list, statements: list, designs: dict) -> None:
    w = OMEGA
    e = EXAMPLE_6_1_BOUND
    M_phys, Jc_phys = example_6_1_inertia_and_jacobian()
    c1 = EXAMPLE_6_1["case 1"]
    comparisons.append(_compare("6.1", "M(Θ₀) from link data", M_phys, c1.M))
    comparisons.append(_compare("6.1", "Jc from link data", Jc_phys, c1.Jc))
    for key in ("case 1", "case 2", "case 3", "case 4"):
        case = EXAMPLE_6_1[key]
        d = build_case(case)
        designs[case.name] = d
        comparisons.extend(_eigen_comparisons(case.name, d, case))
    d1 = designs["6.1 case 1"]
    comparisons.append(
        _compare(
            "6.1 case 1",
            "A block M⁻¹ (eq. 4.18)",
            d1.plant.A[2:4, 4:6],
            c1.printed["A_manipulator_block"],
        )
    )
    p2 = designs["6.1 case 2"].plant
    comparisons.append(
        _compare(
            "6.1 case 2",
            "J = Jc⁻ᵀ M Jc⁻¹ (eq. 5.41)",
            force_free_inertia(p2),
            EXAMPLE_6_1["case 2"].printed["J"],
        )
    )
    d4 = designs["6.1 case 4"]
    comparisons.append(
        ValueComparison(
            example="6.1 case 4",
            quantity="G_d = 0 (eq. C.5), max|G_d| / max|G|",
            printed=np.zeros(1),
            computed=np.array([np.abs(d4.Gd).max()]),
            rel_error=float(np.abs(d4.Gd).max() / np.abs(d4.G).max()),
            note="J from eq. 5.41 (unrounded), as the seed computed it",
        )
    )

    checks = {a: build_case(c1, alpha=a).check_robustness(e, w) for a in (5.0, 10.0)}
    for a, verb, want in ((5.0, "meets", True), (10.0, "violates", False)):
        chk = checks[a]
        statements.append(
            StatementCheck(
                example="6.1 case 1",
                statement=f"α = {a:g} {verb} the robustness test (5.43) (Fig. 6-3)",
                reproduced=chk.satisfied is want,
                evidence=f"min σ_min[G_o]/e = {chk.ratio:.3f} "
                f"at ω = {chk.worst_frequency:.0f} rad/s",
            )
        )
    dev = {
        a: float(build_case(c1, alpha=a).target_deviation(w[w <= 6.283]).max())
        for a in (2.0, 5.0, 10.0, 20.0)
    }
    statements.append(
        StatementCheck(
            example="6.1 case 1",
            statement="larger α brings Jc G_cl closer to G_t on 0 < ω < ω₀ (Fig. 6-4, Thm 5.3.1)",
            reproduced=all(np.diff(list(dev.values())) < 0),
            evidence="max relative deviation "
            + ", ".join(f"α={a:g}: {v:.3f}" for a, v in dev.items()),
        )
    )
    c2 = EXAMPLE_6_1["case 2"]
    chk2 = designs["6.1 case 2"].check_robustness(e, w)
    statements.append(
        StatementCheck(
            example="6.1 case 2",
            statement="α = 100 violates the robustness test (Fig. 6-5-b)",
            reproduced=not chk2.satisfied,
            evidence=f"min σ_min[G_o]/e = {chk2.ratio:.3f} at ω = {chk2.worst_frequency:.0f} rad/s",
        )
    )
    band = w[w <= 0.6283]
    dev0 = {
        a: float(build_case(c2, alpha=a).without_feedforward().target_deviation(band).max())
        for a in (10.0, 30.0, 100.0)
    }
    statements.append(
        StatementCheck(
            example="6.1 case 2",
            statement="without force feedforward, α = 100 is the smallest α achieving the "
            "stiffness on 0 < ω < 0.6283 rad/s (criterion: max relative deviation ≤ 10 %)",
            reproduced=dev0[100.0] <= 0.1 < dev0[30.0],
            evidence=", ".join(f"α={a:g}: {v:.3f}" for a, v in dev0.items()),
        )
    )
    exact = TargetImpedance(J=force_free_inertia(p2), C=c2.C, K=c2.K)
    gd = {a: design_impedance_controller(p2, exact, alpha=a) for a in (5.0, 100.0, 1e4)}
    statements.append(
        StatementCheck(
            example="6.1 case 2",
            statement="with J from eq. 5.41, G_d approaches zero for large α",
            reproduced=bool(np.linalg.norm(gd[1e4].Gd, 2) < 0.1 * np.linalg.norm(gd[5.0].Gd, 2)),
            evidence="‖G_d‖₂ from eq. 5.37: "
            + ", ".join(
                f"α={a:g}: {np.linalg.norm(d.Gd, 2):.3f} (‖G_d‖/‖G‖ = "
                f"{np.linalg.norm(d.Gd, 2) / np.linalg.norm(d.G, 2):.1e})"
                for a, d in gd.items()
            )
            + "; only the ratio vanishes — the G_d = 0 design converges instead (line above)",
        )
    )
    s = {k: designs[f"6.1 case {k}"].robustness(w) for k in (1, 3, 4)}
    chk3 = designs["6.1 case 3"].check_robustness(e, w)
    statements.append(
        StatementCheck(
            example="6.1 case 3",
            statement="fast actuators meet the robustness test (Fig. 6-6-b)",
            reproduced=chk3.satisfied,
            evidence=f"min σ_min[G_o]/e = {chk3.ratio:.3f}",
        )
    )
    hi = {k: _band_min(w, v, HIGH_BAND) for k, v in s.items()}
    lo = {k: _band_min(w, v, LOW_BAND) for k, v in s.items()}
    statements.append(
        StatementCheck(
            example="6.1 case 3",
            statement="case 3 is more robust than case 1 at high frequencies and less at low ones",
            reproduced=hi[3] > hi[1] and lo[3] < lo[1],
            evidence=f"min σ_min on {HIGH_BAND} rad/s: case 1 {hi[1]:.3f}, case 3 {hi[3]:.3f}; "
            f"on {LOW_BAND}: case 1 {lo[1]:.3f}, case 3 {lo[3]:.3f}",
        )
    )
    chk4 = designs["6.1 case 4"].check_robustness(e, w)
    statements.append(
        StatementCheck(
            example="6.1 case 4",
            statement="case 4 meets the test and is more robust at high frequencies than case 3",
            reproduced=chk4.satisfied and hi[4] > hi[3],
            evidence=f"min σ_min/e = {chk4.ratio:.3f}; min σ_min on {HIGH_BAND}: case 3 "
            f"{hi[3]:.3f}, case 4 {hi[4]:.3f}",
        )
    )


def _example_6_2(comparisons: list, statements: list, designs: dict) -> None:
    for key in ("case 1", "case 2"):
        case = EXAMPLE_6_2[key]
        designs[case.name] = build_case(case)
        comparisons.extend(_eigen_comparisons(case.name, designs[case.name], case))
    d1 = designs["6.2 case 1"]
    comparisons.append(
        _compare(
            "6.2 case 1",
            "A block M⁻¹Ts diagonal (eq. 4.18)",
            np.diag(d1.plant.A[2:4, 4:6]),
            EXAMPLE_6_2["case 1"].printed["A_manipulator_block"],
        )
    )
    comparisons.extend(_elemental_zeros(d1, EXAMPLE_6_2["case 1"]))
    w = OMEGA
    s1, s2 = d1.robustness(w), designs["6.2 case 2"].robustness(w)
    hi1, hi2 = _band_min(w, s1, HIGH_BAND), _band_min(w, s2, HIGH_BAND)
    lo1, lo2 = _band_min(w, s1, LOW_BAND), _band_min(w, s2, LOW_BAND)
    statements.append(
        StatementCheck(
            example="6.2",
            statement="the wider ω₀ of case 2 is less robust at high frequencies and more robust "
            "at low frequencies than case 1 (Figs. 6-10-b, 6-11-b)",
            reproduced=hi2 < hi1 and lo2 > lo1,
            evidence=f"min σ_min on {HIGH_BAND}: case 1 {hi1:.3f}, case 2 {hi2:.3f}; on "
            f"{LOW_BAND}: case 1 {lo1:.3f}, case 2 {lo2:.3f}",
        )
    )


def _elemental_zeros(design: ImpedanceDesign, case: DesignCase) -> list[ValueComparison]:
    """Zeros of each entry of Jc G_cl(s), without those cancelling closed-loop poles."""
    out = []
    cl = design.closed_loop()
    poles = cl.poles()
    scale = float(np.abs(poles).max())
    for i in range(2):
        for j in range(2):
            key = f"JcGcl_zeros_{i + 1}{j + 1}"
            entry = control.ss(cl.A, cl.B[:, [j]], cl.C[[i], :], 0)
            z = entry.zeros()
            z = z[[np.min(np.abs(poles - x)) > 1e-6 * scale for x in z]].real
            printed = case.printed[key]
            j_match = _match(z, printed)
            out.append(
                ValueComparison(
                    example=case.name,
                    quantity=f"zeros of Jc G_cl entry ({i + 1},{j + 1})",
                    printed=printed,
                    computed=z[j_match],
                    rel_error=relative_error(z[j_match], printed, floor=0.001),
                    note="zeros cancelling closed-loop poles removed",
                )
            )
    eps = 1e-6
    slope = float(np.real(design.compliance_response([eps])[0, 1, 0] / (1j * eps)))
    out.append(
        _compare(
            case.name,
            "slope of Jc G_cl entry (2,1) at s = 0",
            [slope],
            case.printed["JcGcl_slope_21"],
            note="printed to 3 digits",
        )
    )
    return out


def _appendix_b(comparisons: list) -> None:
    ex = APPENDIX_B
    R, _ = modal_matrix(ex.J, ex.K)
    R = R * np.sign(np.sum(R * ex.printed["R"], axis=0))  # columns defined up to sign
    comparisons.append(_compare("app. B", "R (columns up to sign)", R, ex.printed["R"]))
    comparisons.append(_compare("app. B", "Rᵀ K R", R.T @ ex.K @ R, ex.printed["RtKR"]))
    target = TargetImpedance.from_damping_ratio(J=ex.J, K=ex.K, zeta=ex.zeta)
    comparisons.append(_compare("app. B", "C (eq. B.26)", target.C, ex.printed["C"]))
    lam = target.eigenvalues
    comparisons.append(
        _compare(
            "app. B",
            "eigenvalues",
            lam[_match(lam, ex.printed["eigenvalues"])].real,
            ex.printed["eigenvalues"],
        )
    )


def _chapter_7(comparisons: list, statements: list) -> None:
    ex = CHAPTER_7
    pr = ex.printed
    zeros = transmission_zeros(ex.A, ex.B, ex.C)
    j = _match(zeros.zeros, pr["zeros"])
    comparisons.append(_compare("ch. 7", "transmission zeros", zeros.zeros[j].real, pr["zeros"]))
    obs = design_ltr_observer(
        ex.A, ex.B, ex.C, ex.G, poles=[-30.0, -36.0], input_directions=[[1.0, 0.0], [0.0, 1.0]]
    )
    comparisons.append(
        _compare(
            "ch. 7", "w_i (finite modes)", _align_rows(obs.input_directions[:2], pr["w"]), pr["w"]
        )
    )
    comparisons.append(
        _compare(
            "ch. 7",
            "v_i (finite modes, up to scale)",
            _align_rows(obs.left_eigenvectors[:2], pr["v_finite"]),
            pr["v_finite"],
        )
    )
    comparisons.append(
        _compare("ch. 7", "v_i (eq. 7.41)", obs.left_eigenvectors[2:].real, pr["v_infinite"])
    )
    comparisons.append(_compare("ch. 7", "H (eq. 7.45)", obs.H, pr["H"]))
    sf = np.linalg.eigvals(ex.A - ex.B @ ex.G)
    comparisons.append(
        _compare(
            "ch. 7",
            "eig(A − BG) from the printed G",
            sf[_match(sf, pr["state_feedback_poles"])].real,
            pr["state_feedback_poles"],
            tolerance=2e-2,
            note="G is printed to 4 digits (ERRATA 6)",
        )
    )
    loop = transmission_zeros(ex.A, ex.B, ex.G)
    comparisons.append(
        _compare(
            "ch. 7",
            "zeros of G(sI − A)⁻¹B",
            loop.zeros[_match(loop.zeros, pr["loop_zeros"])].real,
            pr["loop_zeros"],
        )
    )
    trend = []
    for (m3, m4), (kz, kp) in ex.table_7_1.items():
        o = design_ltr_observer(
            ex.A, ex.B, ex.C, ex.G, poles=[m3, m4], input_directions=[[1.0, 0.0], [0.0, 1.0]]
        )
        z, p = o.compensator_zeros(), o.compensator_poles()
        label = f"Table 7-I μ₃,₄ = {m3:g}, {m4:g}"
        comparisons.append(_compare("ch. 7", f"{label}: zeros of K(s)", z[_match(z, kz)], kz))
        comparisons.append(
            _compare(
                "ch. 7",
                f"{label}: eigenvalues of K(s)",
                p[_match(p, kp)],
                kp,
                tolerance=2e-2,
                note="sensitive to the 4-digit G (ERRATA 6)",
            )
        )
        trend.append(np.sort(z.real))
    gap = [float(np.abs(t - np.sort(loop.zeros.real)).max()) for t in trend]
    statements.append(
        StatementCheck(
            example="ch. 7",
            statement="the zeros of K(s) approach those of G(sI − A)⁻¹B as μ₃, μ₄ move left "
            "(Table 7-I, corollary 1)",
            reproduced=all(np.diff(gap) < 0),
            evidence="max distance " + ", ".join(f"{g:.3f}" for g in gap),
        )
    )


def _align_rows(computed: NDArray, printed: NDArray) -> NDArray:
    return _align_columns(np.asarray(computed).T, np.asarray(printed).T).T


def reproduce_kazerooni() -> KazerooniReproduction:
    """Compute every printed value of seed 001 and check its robustness statements."""
    comparisons: list[ValueComparison] = []
    statements: list[StatementCheck] = []
    designs: dict[str, ImpedanceDesign] = {}
    _example_6_1(comparisons, statements, designs)
    _example_6_2(comparisons, statements, designs)
    _appendix_b(comparisons)
    _chapter_7(comparisons, statements)
    return KazerooniReproduction(comparisons=comparisons, statements=statements, designs=designs)


def _fmt(a: NDArray) -> str:
    a = np.atleast_1d(np.asarray(a))
    flat = a.ravel()
    if flat.size > 8:
        return f"{a.shape[0]}×{a.shape[1] if a.ndim > 1 else 1} matrix"
    return "[" + ", ".join(f"{x:.5g}" for x in flat) + "]"


def _summary_markdown(rep: KazerooniReproduction, figures: Sequence[Path]) -> str:
    lines = [
        "# Seed 001 (Kazerooni) reproduced",
        "",
        "Every value is computed by `compliant` from the seed's printed inputs; the printed",
        "column is the seed's text (misprints corrected per ERRATA, noted below).",
        f"Relative error: entrywise, floored at 1 % of the largest entry; default tolerance "
        f"{DEFAULT_TOLERANCE:.1%}.",
        "",
        "## Largest relative error per example",
        "",
        "| example | largest relative error |",
        "|---|---|",
    ]
    lines += [f"| {k} | {v:.2e} |" for k, v in rep.largest_errors().items()]
    lines += [
        "",
        "## Printed against computed",
        "",
        "| example | quantity | printed | computed | rel. error | tol. | ok | note |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for c in rep.comparisons:
        lines.append(
            f"| {c.example} | {c.quantity} | {_fmt(c.printed)} | {_fmt(c.computed)} | "
            f"{c.rel_error:.2e} | {c.tolerance:.1%} | {'yes' if c.passed else 'NO'} | {c.note} |"
        )
    lines += [
        "",
        "## Statements of the seed",
        "",
        f"Uncertainty bound for Example 6.1: e(ω) = {EXAMPLE_6_1_BOUND.e0} + |E_v(jω)|, "
        f"a bending mode at ω_v = {EXAMPLE_6_1_BOUND.omega_v:g} rad/s with "
        f"ζ = {EXAMPLE_6_1_BOUND.zeta:.4f} (e(ω_v) = {EXAMPLE_6_1_BOUND.e_peak:g}).",
        "",
        "| example | statement | reproduced | evidence |",
        "|---|---|---|---|",
    ]
    for s in rep.statements:
        lines.append(
            f"| {s.example} | {s.statement} | {'yes' if s.reproduced else 'NO'} | {s.evidence} |"
        )
    lines += ["", "## Figures", ""]
    lines += [f"- `{f.name}`" for f in figures]
    return "\n".join(lines) + "\n"


def write_kazerooni_report(out_dir: str | Path) -> list[Path]:
    """Write the figures and ``summary.md`` of the seed-001 reproduction into ``out_dir``.

    Returns
    -------
    list of Path
        The files written.
    """
    from compliant.plotting.kazerooni import kazerooni_figures

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rep = reproduce_kazerooni()
    figures = kazerooni_figures(rep, out, OMEGA, EXAMPLE_6_1_BOUND)
    summary = out / "summary.md"
    summary.write_text(_summary_markdown(rep, figures), encoding="utf-8")
    return [*figures, summary]
