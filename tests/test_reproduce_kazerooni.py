"""Seed 001 reproduced: every printed value within tolerance, statements checked, CLI output."""

import dataclasses

import numpy as np
import pytest

from compliant.cli import main
from compliant.compare import relative_error
from compliant.reproduce.kazerooni import (
    DEFAULT_TOLERANCE,
    EXAMPLE_6_1_BOUND,
    G_ROUNDING,
    _eigen_comparisons,
    build_case,
    reproduce_kazerooni,
)
from compliant.reproduce.kazerooni_data import CHAPTER_7, EXAMPLE_6_1, EXAMPLE_6_2

U_QUANTITY = "U (link columns scaled on their V rows; actuator columns unscaled)"


@pytest.fixture(scope="module")
def reproduction():
    return reproduce_kazerooni()


def test_every_printed_value_is_reproduced(reproduction):
    failed = [(c.example, c.quantity) for c in reproduction.comparisons if not c.passed]
    # One printed number is not reproduced (docs/kazerooni.md): the 3-digit gain of Example
    # 6.2's Jc G_cl entry (2,1), 2.1 % off (1.9 % even with the printed G and G_d).
    assert failed == [("6.2 case 1", "slope of Jc G_cl entry (2,1) at s = 0")]
    assert len(reproduction.comparisons) >= 40
    # Only Table 7-I's eigenvalues of K(s), computed by the seed with another velocity
    # feedback than the printed one (test_table_7_1_cause), get a looser tolerance.
    loose = {c.quantity for c in reproduction.comparisons if c.tolerance > DEFAULT_TOLERANCE}
    assert len(loose) == 3
    assert all(q.startswith("Table 7-I") and q.endswith("eigenvalues of K(s)") for q in loose)
    assert all(c.tolerance == 1e-2 for c in reproduction.comparisons if c.quantity in loose)


def test_input_checks_are_listed_apart(reproduction):
    checks = {(c.example, c.quantity) for c in reproduction.input_checks}
    assert checks == {
        ("6.1", "M(Θ₀) from link data"),
        ("6.1", "Jc from link data"),
        ("6.1 case 1", "actuator poles α(−λ_a)"),
        ("6.1 case 1", "G_t(0) = K⁻¹ diagonal"),
        ("6.1 case 1", "A block M⁻¹ (eq. 4.18)"),
        ("6.1 case 2", "J = Jc⁻ᵀ M Jc⁻¹ (eq. 5.41)"),
        ("6.2 case 1", "actuator poles α(−λ_a)"),
        ("6.2 case 1", "G_t(0) = K⁻¹ diagonal"),
        ("6.2 case 1", "A block M⁻¹Ts diagonal (eq. 4.18)"),
        ("ch. 7", "eig(A − BG) from the printed G"),
        ("ch. 7", "zeros of G(sI − A)⁻¹B"),
    }
    assert all(c.passed for c in reproduction.input_checks)
    # The per-example summary covers results only: the input checks of "6.1" are not there.
    assert "6.1" not in reproduction.largest_errors()
    assert reproduction.largest_errors(input_checks=True)["6.1"] < 1e-4


def _u_comparison(case, printed_u):
    case = dataclasses.replace(case, printed={**case.printed, "U": printed_u})
    (c,) = [
        c for c in _eigen_comparisons(case.name, build_case(case), case) if c.quantity == U_QUANTITY
    ]
    return c


@pytest.mark.parametrize(
    "case", [EXAMPLE_6_1["case 1"], EXAMPLE_6_2["case 1"]], ids=lambda c: c.name
)
def test_u_actuator_columns_have_no_free_scale(case):
    U = case.printed["U"]
    assert _u_comparison(case, U).rel_error < 2e-3
    # A 2 % rescaling of an actuator column (U₂₂ ≠ I) is an error of 2 %, not fitted away.
    scaled = U.copy()
    scaled[:, 4] *= 1.02
    assert _u_comparison(case, scaled).rel_error == pytest.approx(0.02, rel=0.1)
    # So is a 2 % rescaling of the last rows of a link column: its scale is fitted on its
    # V rows (U₁₁ = V) only.
    scaled = U.copy()
    scaled[4:, 0] *= 1.02
    assert _u_comparison(case, scaled).rel_error > 1.5e-2
    # And a column of the opposite sign is an error of 2 for the actuator columns.
    flipped = U.copy()
    flipped[:, 5] *= -1
    assert _u_comparison(case, flipped).rel_error > 1.9


def test_u_misprint_is_detected():
    case = EXAMPLE_6_1["case 1"]
    U = case.printed["U"]
    assert U[2, 4] == -1.2990  # printed -1.2890; row 3 = s_i x row 1 (eq. 5.24), s_i = -40
    assert U[2, 4] == pytest.approx(-40 * U[0, 4], rel=1e-4)
    misprinted = U.copy()
    misprinted[2, 4] = -1.2890
    c = _u_comparison(case, misprinted)
    assert not c.passed and c.rel_error == pytest.approx(0.01 / 1.2990, rel=0.02)


def test_relative_error_is_signed():
    assert relative_error([1.0, -2.0], [1.0, 2.0]) == pytest.approx(2.0)
    assert relative_error([1.0, 2.001], [1.0, 2.0]) == pytest.approx(5e-4)


def test_table_7_1_cause(reproduction):
    d = reproduction.table_7_1
    # A - BG - HC is block lower triangular: the fast pair is eig(diag(μ₃, μ₄) - B_v G_v).
    assert d.triangularity < 1e-14
    # The imaginary parts computed with the printed G are 1.0-1.4 % low ...
    assert np.all((d.imag_error < -0.009) & (d.imag_error > -0.015))
    assert np.all(np.abs(d.real_error) < 2e-4)
    # ... and rounding G's 4th decimal cannot account for it.
    assert d.rounding_effect < 0.5 * np.abs(d.imag_error).min()
    # The six printed numbers are consistent with one B_v G_v (3 unknowns) ...
    assert d.fit_residual < 1e-4
    # ... which is not the printed one: > 10 times what rounding of G can change.
    assert np.all(d.excess > 10)
    # B printed to integers suffices: a B_v within ±0.5 of them gives that block.
    assert np.all(np.abs(d.b_v - CHAPTER_7.B[2:]) <= 0.5 + 1e-9)
    assert d.b_v_residual < 1e-4
    assert G_ROUNDING == 5e-5


def test_examples_covered(reproduction):
    examples = {c.example for c in reproduction.comparisons}
    assert {
        "6.1 case 1",
        "6.1 case 2",
        "6.1 case 3",
        "6.1 case 4",
        "6.2 case 1",
        "app. B",
        "ch. 7",
    } <= examples
    quantities = {(c.example, c.quantity) for c in reproduction.comparisons}
    for q in (
        "Λ (target eigenvalues)",
        "V (up to column scale)",
        U_QUANTITY,
        "G (eq. 5.26)",
        "G_d (eq. 5.37)",
    ):
        assert ("6.1 case 1", q) in quantities and ("6.2 case 1", q) in quantities
    assert ("6.1 case 3", "G_d (eq. 5.37)") in quantities


def test_statements_and_their_outcome(reproduction):
    outcome = {s.statement: s.reproduced for s in reproduction.statements}
    # The one statement the computation does not reproduce literally (docs/kazerooni.md).
    not_reproduced = [s for s, ok in outcome.items() if not ok]
    assert not_reproduced == ["with J from eq. 5.41, G_d approaches zero for large α"]
    assert outcome["α = 5 meets the robustness test (5.43) (Fig. 6-3)"]
    assert outcome["α = 10 violates the robustness test (5.43) (Fig. 6-3)"]
    assert len(outcome) == 11


def test_bound_matches_the_seed_words():
    e = EXAMPLE_6_1_BOUND
    assert e(np.array([1e-3]))[0] == pytest.approx(0.4, rel=1e-4)
    assert e(np.array([220.0]))[0] == pytest.approx(2.0, rel=1e-12)
    # Below 1 up to about 10 Hz (and beyond, to 115 rad/s): the model is "nearly valid" there.
    assert e(np.array([2 * np.pi * 10]))[0] < 1.0


def test_cli_writes_figures_and_summary(tmp_path, capsys):
    assert main(["reproduce", "kazerooni", "--out", str(tmp_path)]) == 0
    out = tmp_path / "kazerooni"
    pngs = sorted(p.name for p in out.glob("*.png"))
    assert pngs == sorted(
        f"fig_{k}.png"
        for k in ("6_2", "6_3", "6_4", "6_5", "6_6", "6_7", "6_9", "6_10", "6_11", "7_6")
    )
    assert all((out / p).stat().st_size > 10_000 for p in pngs)
    summary = (out / "summary.md").read_text(encoding="utf-8")
    assert "| 6.1 case 1 | G (eq. 5.26) |" in summary
    assert summary.count("| NO |") == 2  # the G_d → 0 statement and the (2,1) slope
    results, checks = summary.split("## Reproduced results")[1].split("## Input checks")
    assert "| G_t(0) = K⁻¹ diagonal |" in checks and "| G_t(0)" not in results
    assert "| actuator poles" in checks and "| actuator poles" not in results
    assert "## Table 7-I: the eigenvalues of K(s)" in summary
    assert "ERRATA" not in summary
    assert "summary.md" in capsys.readouterr().out


def test_cli_rejects_unknown_reproduction():
    with pytest.raises(SystemExit):
        main(["reproduce", "nonexistent"])
