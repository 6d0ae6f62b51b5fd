"""Reproduction of seed 001's worked examples: every printed value against the library.

:func:`reproduce_kazerooni` computes, from the seed's inputs only, each quantity the seed
prints for Examples 6.1 and 6.2, appendix B and chapter 7, and checks the seed's
qualitative robustness statements against the uncertainty bound :data:`EXAMPLE_6_1_BOUND`
(documented in ``docs/kazerooni.md``). :func:`write_kazerooni_report` adds the figures and
``summary.md``.

Comparisons are of two kinds. *Input checks* are closed-form transforms of the printed
inputs (M⁻¹ blocks, actuator poles -α λ_a, G_t(0) = K⁻¹, properties of the given G of
chapter 7): they check that the inputs were transcribed and read correctly, not the method.
*Results* are the quantities the seed's design method produces (Λ, V, U, G, G_d, H, ...).

Every comparison is signed. A free scale is used only where the seed's definitions leave
one: the columns of V (and the link columns of U) are built from latent vectors q_i, which
eq. 3.5 defines up to a non-zero factor, and the columns of R in appendix B are defined up
to sign; the scale (sign included) is fitted per column and stated in the quantity's name.

Examples
--------
>>> rep = reproduce_kazerooni()
>>> u = next(c for c in rep.comparisons if c.example == "6.1 case 1" and c.quantity.startswith("U"))
>>> u.passed, u.input_check
(True, False)
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

import numpy as np
import scipy.optimize
from numpy.typing import ArrayLike, NDArray

from compliant.compare import align_columns, align_rows, match_values, relative_error
from compliant.design.impedance_design import (
    ImpedanceDesign,
    design_impedance_controller,
    force_free_inertia,
)
from compliant.design.ltr import LTRObserver, design_ltr_observer, transmission_zeros
from compliant.design.robustness import BendingModeBound
from compliant.design.zeros import entry_zeros
from compliant.impedance import TargetImpedance, modal_matrix
from compliant.plant import ManipulatorModel
from compliant.progress import Stages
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
    "Table71Diagnosis",
    "ValueComparison",
    "build_case",
    "diagnose_table_7_1",
    "relative_error",
    "reproduce_kazerooni",
    "write_kazerooni_report",
]

#: Relative tolerance against printed values: the printed inputs have 4–5 digits, so recomputed
#: outputs differ from the printed ones by up to about 0.2 %.
DEFAULT_TOLERANCE = 5e-3

#: e(ω) for Example 6.1, given in words only: 0.4 at low frequency, 2 at the 35 Hz bending mode.
EXAMPLE_6_1_BOUND = BendingModeBound(e0=0.4, omega_v=220.0, e_peak=2.0)

#: Frequency grid of the robustness tests and figures (rad/s).
OMEGA = np.logspace(-2, 4, 1500)
#: Bands used to compare robustness "at low frequencies" and "at high frequencies".
LOW_BAND = (0.1, 10.0)
HIGH_BAND = (220.0, 2200.0)
#: Half a unit of the last printed digit of the chapter-7 G (4 decimals).
G_ROUNDING = 5e-5


@dataclass(frozen=True, kw_only=True)
class ValueComparison:
    """One printed seed value next to the computed one.

    ``rel_error`` is max_k |c_k − p_k| / max(|p_k|, 0.01 max|p|): entrywise relative
    error of the signed difference, with entries below 1 % of the largest compared relative
    to that 1 %. ``input_check`` marks a closed-form transform of the printed inputs (a check
    of the inputs, not a reproduced result of the method).
    """

    example: str
    quantity: str
    printed: NDArray
    computed: NDArray
    rel_error: float
    tolerance: float = DEFAULT_TOLERANCE
    note: str = ""
    input_check: bool = False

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
class Table71Diagnosis:
    """Why Table 7-I's eigenvalues of K(s) differ from those of the printed G.

    With the example's H, H_p C_v = I (H_p the position rows of H, C_v the velocity columns
    of C), so A − BG − HC is block lower triangular and the eigenvalues of K(s) (eq. 7.4) are
    exactly {−1, −0.25} ∪ eig(diag(μ₃, μ₄) − Q), Q = B_v G_v (B_v the velocity rows of B,
    G_v the velocity columns of G). The two fast eigenvalues have trace μ₃ + μ₄ − Q₁₁ − Q₂₂
    and product μ₃μ₄ − μ₃Q₂₂ − μ₄Q₁₁ + det Q: linear in (Q₁₁, Q₂₂, det Q). The three rows
    of the table give six numbers for these three unknowns.

    Attributes
    ----------
    triangularity : float
        Largest |entry| of the upper-right block of A − BG − HC over the table's rows,
        relative to the matrix's norm (0 up to round-off: the structure holds).
    q_printed : ndarray, shape (3,)
        (Q₁₁, Q₂₂, Q₁₂Q₂₁) of the printed G.
    q_table : ndarray, shape (3,)
        The same, fitted by least squares (relative residuals) to the six printed values
        (trace and product of the fast pair in each row).
    fit_residual : float
        Largest relative residual of that fit.
    rounding_bound : ndarray, shape (3,)
        Largest change of (Q₁₁, Q₂₂, Q₁₂Q₂₁) when each entry of G_v moves by half a unit of
        its 4th decimal (first order).
    imag_error, real_error : ndarray
        Relative errors of the imaginary and real parts of the complex pairs (rows 2 and 3)
        computed with the printed G.
    rounding_effect : float
        Largest relative change of those imaginary parts over the 16 corners of the rounding
        box of G_v (the fast pair does not depend on the position columns of G).
    b_v : ndarray, shape (2, 2)
        A velocity block of B within half a unit (±0.5) of the printed integers which, with
        the printed G_v, gives ``q_table`` (bounded least squares from the printed B_v).
    b_v_residual : float
        Largest relative residual of ``b_v`` against ``q_table``.
    """

    triangularity: float
    q_printed: NDArray
    q_table: NDArray
    fit_residual: float
    rounding_bound: NDArray
    imag_error: NDArray
    real_error: NDArray
    rounding_effect: float
    b_v: NDArray
    b_v_residual: float

    @property
    def excess(self) -> NDArray:
        """|q_table − q_printed| in units of ``rounding_bound``."""
        return np.abs(self.q_table - self.q_printed) / self.rounding_bound


@dataclass(frozen=True, kw_only=True)
class KazerooniReproduction:
    """All comparisons and statement checks of seed 001."""

    comparisons: list[ValueComparison]
    statements: list[StatementCheck]
    designs: dict[str, ImpedanceDesign]
    observers: dict[tuple[float, float], LTRObserver]
    table_7_1: Table71Diagnosis

    @property
    def results(self) -> list[ValueComparison]:
        """Comparisons of reproduced results (the method's outputs)."""
        return [c for c in self.comparisons if not c.input_check]

    @property
    def input_checks(self) -> list[ValueComparison]:
        """Comparisons of closed-form transforms of the printed inputs."""
        return [c for c in self.comparisons if c.input_check]

    def largest_errors(self, *, input_checks: bool = False) -> dict[str, float]:
        """Largest relative error per example, over the results (or the input checks)."""
        out: dict[str, float] = {}
        for c in self.input_checks if input_checks else self.results:
            out[c.example] = max(out.get(c.example, 0.0), c.rel_error)
        return out


def _compare(
    example: str, quantity: str, computed: ArrayLike, printed: ArrayLike, **kw: object
) -> ValueComparison:
    c, p = np.real_if_close(np.asarray(computed), tol=1e6), np.asarray(printed)
    return ValueComparison(
        example=example,
        quantity=quantity,
        printed=p,
        computed=c,
        rel_error=relative_error(c, p),
        **kw,
    )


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
        j = match_values(lam, pr["Lambda"])
        out.append(_compare(label, "Λ (target eigenvalues)", lam[j], pr["Lambda"]))
        if "V" in pr:
            V = design.target.joint_space_eigenvectors(design.plant.Jc)[:, j]
            out.append(
                _compare(label, "V (up to column scale)", align_columns(V, pr["V"]), pr["V"])
            )
        if "U" in pr:
            n = design.plant.n
            # Link columns: the scale of q_i, fitted on the V rows only (U₁₁ = V), so rows
            # 2n+1..3n are compared, not fitted. Actuator columns: no free scale (U₂₂ = I).
            link = align_columns(design.U[:, j], pr["U"][:, : 2 * n], rows=slice(0, 2 * n))
            actuator = np.real_if_close(design.U[:, 2 * n :], tol=1e6)
            out.append(
                _compare(
                    label,
                    "U (link columns scaled on their V rows; actuator columns unscaled)",
                    np.hstack([link, actuator]),
                    pr["U"],
                )
            )
    if "actuator_poles" in pr:
        out.append(
            _compare(
                label,
                "actuator poles α(−λ_a)",
                design.actuator_poles.real,
                pr["actuator_poles"],
                input_check=True,
            )
        )
    if "G" in pr:
        out.append(_compare(label, "G (eq. 5.26)", design.G, pr["G"]))
    if "Gd" in pr and np.abs(pr["Gd"]).max() > 0:
        out.append(_compare(label, "G_d (eq. 5.37)", design.Gd, pr["Gd"]))
    if "Gt_dc" in pr:
        dc = np.diag(np.linalg.inv(design.target.K))
        out.append(_compare(label, "G_t(0) = K⁻¹ diagonal", dc, pr["Gt_dc"], input_check=True))
    return out


def _band_min(omega: NDArray, values: NDArray, band: tuple[float, float]) -> float:
    sel = (omega >= band[0]) & (omega <= band[1])
    return float(values[sel].min())


def _example_6_1(comparisons: list, statements: list, designs: dict) -> None:
    w = OMEGA
    e = EXAMPLE_6_1_BOUND
    M_phys, Jc_phys = example_6_1_inertia_and_jacobian()
    c1 = EXAMPLE_6_1["case 1"]
    comparisons.append(_compare("6.1", "M(Θ₀) from link data", M_phys, c1.M, input_check=True))
    comparisons.append(_compare("6.1", "Jc from link data", Jc_phys, c1.Jc, input_check=True))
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
            input_check=True,
        )
    )
    p2 = designs["6.1 case 2"].plant
    comparisons.append(
        _compare(
            "6.1 case 2",
            "J = Jc⁻ᵀ M Jc⁻¹ (eq. 5.41)",
            force_free_inertia(p2),
            EXAMPLE_6_1["case 2"].printed["J"],
            input_check=True,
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

    designs["6.1 case 1, α = 10"] = build_case(c1, alpha=10.0)  # Fig. 6-3
    by_alpha = {5.0: designs["6.1 case 1"], 10.0: designs["6.1 case 1, α = 10"]}
    checks = {a: d.check_robustness(e, w) for a, d in by_alpha.items()}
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
            input_check=True,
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
    for i in range(2):
        for j in range(2):
            key = f"JcGcl_zeros_{i + 1}{j + 1}"
            z = entry_zeros(cl.A, cl.B, cl.C, i, j).real
            printed = case.printed[key]
            j_match = match_values(z, printed)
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
            lam[match_values(lam, ex.printed["eigenvalues"])].real,
            ex.printed["eigenvalues"],
        )
    )


def _chapter_7(comparisons: list, statements: list, observers: dict) -> None:
    ex = CHAPTER_7
    pr = ex.printed
    zeros = transmission_zeros(ex.A, ex.B, ex.C)
    j = match_values(zeros.zeros, pr["zeros"])
    comparisons.append(_compare("ch. 7", "transmission zeros", zeros.zeros[j].real, pr["zeros"]))
    obs = design_ltr_observer(
        ex.A, ex.B, ex.C, ex.G, poles=[-30.0, -36.0], input_directions=[[1.0, 0.0], [0.0, 1.0]]
    )
    # [z_iᵀ, −w_iᵀ] is a null vector of the system matrix (eq. 7.12): one scale per finite
    # mode, shared by v_i = z_i and w_i, fitted on both together.
    m = pr["w"].shape[1]
    pair = align_rows(
        np.hstack([obs.left_eigenvectors[:2], obs.input_directions[:2]]),
        np.hstack([pr["v_finite"], pr["w"]]),
    )
    comparisons.append(
        _compare("ch. 7", "w_i (finite modes, scale shared with v_i)", pair[:, -m:], pr["w"])
    )
    comparisons.append(
        _compare("ch. 7", "v_i (finite modes, scale shared with w_i)", pair[:, :-m], pr["v_finite"])
    )
    comparisons.append(
        _compare("ch. 7", "v_i (eq. 7.41)", obs.left_eigenvectors[2:].real, pr["v_infinite"])
    )
    comparisons.append(_compare("ch. 7", "H (eq. 7.45)", obs.H, pr["H"]))
    # The state feedback G is an input of the example: its poles and loop zeros check the
    # printed G against the numbers stated with it.
    sf = np.linalg.eigvals(ex.A - ex.B @ ex.G)
    comparisons.append(
        _compare(
            "ch. 7",
            "eig(A − BG) from the printed G",
            sf[match_values(sf, pr["state_feedback_poles"])].real,
            pr["state_feedback_poles"],
            note="poles printed to 2 decimals",
            input_check=True,
        )
    )
    loop = transmission_zeros(ex.A, ex.B, ex.G)
    comparisons.append(
        _compare(
            "ch. 7",
            "zeros of G(sI − A)⁻¹B",
            loop.zeros[match_values(loop.zeros, pr["loop_zeros"])].real,
            pr["loop_zeros"],
            input_check=True,
        )
    )
    trend = []
    for (m3, m4), (kz, kp) in ex.table_7_1.items():
        o = design_ltr_observer(
            ex.A, ex.B, ex.C, ex.G, poles=[m3, m4], input_directions=[[1.0, 0.0], [0.0, 1.0]]
        )
        observers[(m3, m4)] = o
        z, p = o.compensator_zeros(), o.compensator_poles()
        label = f"Table 7-I μ₃,₄ = {m3:g}, {m4:g}"
        comparisons.append(_compare("ch. 7", f"{label}: zeros of K(s)", z[match_values(z, kz)], kz))
        comparisons.append(
            _compare(
                "ch. 7",
                f"{label}: eigenvalues of K(s)",
                p[match_values(p, kp)],
                kp,
                tolerance=1e-2,
                note="computed by the seed with another velocity feedback B_v G_v than "
                "the printed one (section Table 7-I below)",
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


def _fast_pair_moments(mu: tuple[float, float], Q: NDArray) -> tuple[float, float]:
    """Trace and product of eig(diag(μ₃, μ₄) − Q)."""
    return mu[0] + mu[1] - Q[0, 0] - Q[1, 1], float(np.linalg.det(np.diag(mu) - Q))


def diagnose_table_7_1() -> Table71Diagnosis:
    """Locate the cause of Table 7-I's eigenvalue discrepancy (see :class:`Table71Diagnosis`).

    Returns
    -------
    Table71Diagnosis
        The velocity-feedback block implied by the table against the printed G's, with the
        effect of rounding the printed G.
    """
    ex = CHAPTER_7
    n = ex.A.shape[0] // 2
    Bv, Gv = ex.B[n:], ex.G[:, n:]
    rows = list(ex.table_7_1.items())
    tri = []
    for mu, _ in rows:
        o = design_ltr_observer(ex.A, ex.B, ex.C, ex.G, poles=list(mu), input_directions=np.eye(2))
        F = ex.A - ex.B @ ex.G - o.H @ ex.C
        tri.append(np.abs(F[:n, n:]).max() / np.linalg.norm(F))
    # trace = μ₃ + μ₄ − Q₁₁ − Q₂₂ ; product = μ₃μ₄ − μ₄Q₁₁ − μ₃Q₂₂ + det Q.
    lhs, rhs = [], []
    for (m3, m4), (_, kp) in rows:
        fast = kp[np.argsort(np.abs(kp))][2:]
        tr, pr = float(fast.sum().real), float(np.prod(fast).real)
        lhs += [np.array([-1.0, -1.0, 0.0]) / abs(tr), np.array([-m4, -m3, 1.0]) / abs(pr)]
        rhs += [(tr - m3 - m4) / abs(tr), (pr - m3 * m4) / abs(pr)]
    x, *_ = np.linalg.lstsq(np.array(lhs), np.array(rhs), rcond=None)
    residual = float(np.abs(np.array(lhs) @ x - np.array(rhs)).max())
    Q = Bv @ Gv
    q_printed = np.array([Q[0, 0], Q[1, 1], Q[0, 1] * Q[1, 0]])
    q_table = np.array([x[0], x[1], x[0] * x[1] - x[2]])
    dq = np.abs(Bv).sum(axis=1) * G_ROUNDING  # bound on each row of Q
    bound = np.array([dq[0], dq[1], abs(Q[0, 1]) * dq[1] + abs(Q[1, 0]) * dq[0]])
    complex_rows = [(mu, kp) for mu, (_, kp) in rows if np.abs(kp.imag).max() > 0]

    def fast_pairs(G_v: NDArray) -> NDArray:
        return np.array([np.linalg.eigvals(np.diag(mu) - Bv @ G_v) for mu, _ in complex_rows])

    def imag_parts(G_v: NDArray) -> NDArray:
        return np.abs(fast_pairs(G_v).imag).max(axis=1)

    base = imag_parts(Gv)
    printed_imag = np.array([np.abs(kp.imag).max() for _, kp in complex_rows])
    printed_real = np.array([kp[np.argmax(np.abs(kp.imag))].real for _, kp in complex_rows])
    corners = np.array(np.meshgrid(*[[-1.0, 1.0]] * Gv.size)).reshape(Gv.size, -1).T
    effect = max(
        float(np.abs(imag_parts(Gv + G_ROUNDING * c.reshape(Gv.shape)) / base - 1).max())
        for c in corners
    )

    def q_residual(b: NDArray) -> NDArray:
        Qb = b.reshape(Bv.shape) @ Gv
        return (np.array([Qb[0, 0], Qb[1, 1], Qb[0, 1] * Qb[1, 0]]) - q_table) / np.abs(q_table)

    b0 = Bv.ravel()
    fit = scipy.optimize.least_squares(q_residual, b0, bounds=(b0 - 0.5, b0 + 0.5))
    return Table71Diagnosis(
        triangularity=float(max(tri)),
        q_printed=q_printed,
        q_table=q_table,
        fit_residual=residual,
        rounding_bound=bound,
        imag_error=base / printed_imag - 1,
        real_error=fast_pairs(Gv).real.mean(axis=1) / printed_real - 1,
        rounding_effect=effect,
        b_v=fit.x.reshape(Bv.shape),
        b_v_residual=float(np.abs(fit.fun).max()),
    )


def reproduce_kazerooni() -> KazerooniReproduction:
    """Compute every printed value of seed 001 and check its robustness statements."""
    comparisons: list[ValueComparison] = []
    statements: list[StatementCheck] = []
    designs: dict[str, ImpedanceDesign] = {}
    observers: dict[tuple[float, float], LTRObserver] = {}
    _example_6_1(comparisons, statements, designs)
    _example_6_2(comparisons, statements, designs)
    _appendix_b(comparisons)
    _chapter_7(comparisons, statements, observers)
    return KazerooniReproduction(
        comparisons=comparisons,
        statements=statements,
        designs=designs,
        observers=observers,
        table_7_1=diagnose_table_7_1(),
    )


def _fmt(a: NDArray) -> str:
    a = np.atleast_1d(np.asarray(a))
    flat = a.ravel()
    if flat.size > 8:
        return f"{a.shape[0]}×{a.shape[1] if a.ndim > 1 else 1} matrix"
    return "[" + ", ".join(f"{x:.5g}" for x in flat) + "]"


def _comparison_table(rows: Sequence[ValueComparison]) -> list[str]:
    lines = [
        "| example | quantity | printed | computed | rel. error | tol. | ok | note |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for c in rows:
        lines.append(
            f"| {c.example} | {c.quantity} | {_fmt(c.printed)} | {_fmt(c.computed)} | "
            f"{c.rel_error:.2e} | {c.tolerance:.1%} | {'yes' if c.passed else 'NO'} | {c.note} |"
        )
    return lines


def _table_7_1_lines(d: Table71Diagnosis) -> list[str]:
    names = ("Q₁₁", "Q₂₂", "Q₁₂Q₂₁")
    lines = [
        "## Table 7-I: the eigenvalues of K(s)",
        "",
        "With the printed G, the imaginary parts of the complex eigenvalues of K(s) differ "
        "from the table by "
        + ", ".join(f"{e:+.2%}" for e in d.imag_error)
        + " (rows μ₃ = −30 and −90), their real parts by "
        + ", ".join(f"{e:+.0e}" for e in d.real_error)
        + ". Rounding "
        f"the printed G to ±{G_ROUNDING:g} (half a unit of its 4th decimal) moves them by at "
        f"most {d.rounding_effect:.2%}: the 4-digit G does not explain the difference.",
        "",
        "Because H_p C_v = I in this example (upper-right block of A − BG − HC: "
        f"{d.triangularity:.0e} of its norm), the eigenvalues of K(s) are exactly −1, −0.25 "
        "and eig(diag(μ₃, μ₄) − Q), Q = B_v G_v the velocity block of BG. Each row's fast "
        "pair gives the trace and product of that matrix; the three rows determine "
        f"(Q₁₁, Q₂₂, det Q) with a largest residual of {d.fit_residual:.1e} (6 numbers, 3 "
        "unknowns): the table is consistent with one velocity feedback, not the printed one.",
        "",
        "| | printed B_v G_v | from Table 7-I | difference / rounding bound of G |",
        "|---|---|---|---|",
    ]
    lines += [
        f"| {n} | {p:.4f} | {t:.4f} | {x:.0f} |"
        for n, p, t, x in zip(names, d.q_printed, d.q_table, d.excess, strict=True)
    ]
    b = d.b_v
    lines += [
        "",
        "The printed B has integer entries. A velocity block of B within ±0.5 of them, "
        f"B_v = [[{b[0, 0]:.2f}, {b[0, 1]:.2f}], [{b[1, 0]:.2f}, {b[1, 1]:.2f}]], gives the "
        f"table's block with the printed G (residual {d.b_v_residual:.0e}). The printed "
        "numbers locate the cause (the table used another B_v G_v) but do not decide which "
        "printed input differs from the one used: B printed to integers is sufficient, "
        "another G (docs/kazerooni.md) is possible too; rounding of G alone is not. The "
        "table's eigenvalues of K(s) are therefore compared with a 1 % tolerance.",
        "",
    ]
    return lines


def _summary_markdown(rep: KazerooniReproduction, figures: Sequence[Path]) -> str:
    lines = [
        "# Seed 001 (Kazerooni) reproduced",
        "",
        "Every value is computed by `compliant` from the seed's printed inputs; the printed",
        "column is the seed's text, with its misprints corrected (each noted below).",
        f"Relative error: of the signed difference, entrywise, floored at 1 % of the largest "
        f"entry; default tolerance {DEFAULT_TOLERANCE:.1%}. A free scale is fitted only where "
        "the seed's definitions leave one (named in the quantity): the columns of V and the "
        "link columns of U are built from latent vectors, defined up to a factor (the link "
        "columns of U take the scale fitted on their V rows, so their last rows are compared, "
        "not fitted); the actuator columns of U have no free scale (U₂₂ = I); the columns of "
        "R in appendix B are defined up to sign.",
        "",
        "Misprints corrected (rows and columns counted from 1): Example 6.1 case 1, U row 3, "
        "column 5 prints −1.2890 for −1.2990 (−40 × 3.2475e-2); case 2, V row 4, column 2 "
        "prints 18.3259 for 18.8259 (as in U); case 3's stiffness in X is printed 0.01538 but "
        "the case uses 0.615; Example 6.2, S prints 11.521 for −11.521 and U row 2, column 6 "
        "prints 5.3584D-00 for 5.3584e-3; chapter 7, H row 4, column 2 prints 0.9 for 9 and "
        "Table 7-I prints μ₂ = −25 for −0.25.",
        "",
        "## Largest relative error per example (reproduced results)",
        "",
        "| example | largest relative error | in |",
        "|---|---|---|",
    ]
    for example, err in rep.largest_errors().items():
        worst = max((c for c in rep.results if c.example == example), key=lambda c: c.rel_error)
        lines.append(f"| {example} | {err:.2e} | {worst.quantity} |")
    lines += [
        "",
        "## Reproduced results",
        "",
        "Quantities produced by the seed's design method.",
        "",
        *_comparison_table(rep.results),
        "",
        "## Input checks",
        "",
        "Closed-form transforms of the printed inputs (inverse inertia blocks, actuator poles",
        "−α λ_a, G_t(0) = K⁻¹, J from eq. 5.41, the given state feedback of chapter 7). They",
        "check that the inputs were read correctly; they are not results of the method.",
        "",
        *_comparison_table(rep.input_checks),
        "",
        *_table_7_1_lines(rep.table_7_1),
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


def write_kazerooni_report(out_dir: str | Path, progress: TextIO | None = None) -> list[Path]:
    """Write the figures and ``summary.md`` of the seed-001 reproduction into ``out_dir``.

    ``progress``: a text stream for the stages as they run (none by default).

    Returns
    -------
    list of Path
        The files written.
    """
    from compliant.plotting.kazerooni import kazerooni_figures

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    stages = Stages("kazerooni", 3, progress)
    with stages.stage("designs, comparisons and statements"):
        rep = reproduce_kazerooni()
    with stages.stage("figures"):
        figures = kazerooni_figures(rep, out, OMEGA, EXAMPLE_6_1_BOUND)
    summary = out / "summary.md"
    with stages.stage("summary"):
        summary.write_text(_summary_markdown(rep, figures), encoding="utf-8")
    return [*figures, summary]
