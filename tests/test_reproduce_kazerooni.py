"""Seed 001 reproduced: every printed value within tolerance, statements checked, CLI output."""

import numpy as np
import pytest

from compliant.cli import main
from compliant.reproduce.kazerooni import (
    DEFAULT_TOLERANCE,
    EXAMPLE_6_1_BOUND,
    reproduce_kazerooni,
)


@pytest.fixture(scope="module")
def reproduction():
    return reproduce_kazerooni()


def test_every_printed_value_is_reproduced(reproduction):
    failed = [(c.example, c.quantity) for c in reproduction.comparisons if not c.passed]
    # One printed number is not reproduced (docs/kazerooni.md): the 3-digit gain of Example
    # 6.2's Jc G_cl entry (2,1), 2.1 % off (1.9 % even with the printed G and G_d).
    assert failed == [("6.2 case 1", "slope of Jc G_cl entry (2,1) at s = 0")]
    assert len(reproduction.comparisons) >= 40
    # Only the chapter-7 poles, sensitive to the 4-digit G (ERRATA 6), get a looser tolerance.
    loose = {c.quantity for c in reproduction.comparisons if c.tolerance > DEFAULT_TOLERANCE}
    assert all(c.startswith(("Table 7-I", "eig(A − BG)")) for c in loose)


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
        "U (up to column scale)",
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
    assert "summary.md" in capsys.readouterr().out


def test_cli_rejects_unknown_reproduction():
    with pytest.raises(SystemExit):
        main(["reproduce", "nonexistent"])
