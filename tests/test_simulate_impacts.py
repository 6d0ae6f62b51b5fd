"""Seed 000, §2.6.2: the nine impact tests of Fig. 2.15 and the pull-off of Fig. 2.16."""

import numpy as np
import pytest

from compliant.simulate import (
    GAINS,
    SURFACES,
    classify,
    impact_study,
    impact_table,
    impact_test,
    pull_off,
)


@pytest.fixture(scope="module")
def study():
    return impact_study()


def test_the_high_gain_is_unstable_on_every_surface(study):
    """β_o/c_v = 0.033 (robust margin < 1): divergent on all three surfaces."""
    assert float(study.margins[0.033].margin) < 1.0
    for s in SURFACES:
        assert study.outcomes[(0.033, s)].classification == "divergent"
    spring = study.outcomes[(0.033, "spring")]
    assert spring.contact_class == "divergent"  # the operator force diverges while pressing
    assert spring.contact_phase.residual_operator > spring.contact_phase.mean_operator
    for s in ("rubber", "aluminium"):  # pressing settles; free motion with the hand does not
        o = study.outcomes[(0.033, s)]
        assert (o.contact_class, o.release_class) == ("settled", "divergent")


def test_the_optimal_and_low_gains_settle_with_amplification_five(study):
    for g in (0.0115, 0.017):
        assert float(study.margins[g].margin) >= 1.0
        for s in SURFACES:
            o = study.outcomes[(g, s)]
            assert o.classification == "settled", (g, s)
            assert o.mean_ratio == pytest.approx(5.0, rel=2e-3)
            assert 0.0 < o.settling_time < 0.5


def test_best_responses_and_speed_match_the_seed_where_it_is_specific(study):
    """0.0115 is best on aluminium; 0.017 is faster than 0.0115 on the spring."""
    assert study.best["aluminium"] == 0.0115
    assert study.best["spring"] == 0.017
    slow, fast = study.outcomes[(0.0115, "spring")], study.outcomes[(0.017, "spring")]
    assert fast.settling_time < slow.settling_time
    table = impact_table(study)
    assert table.count("\n") == 2 + len(GAINS) * len(SURFACES) - 1
    assert "divergent force on the operator" in table


def test_halving_the_step_keeps_the_reported_figures(study):
    for g, s in ((0.017, "rubber"), (0.0115, "aluminium")):
        coarse = study.outcomes[(g, s)]
        fine = classify(impact_test(g, s, substeps=4), g, s)
        assert fine.classification == coarse.classification
        assert fine.settling_time == pytest.approx(coarse.settling_time, abs=0.015)
        assert fine.peak_force == pytest.approx(coarse.peak_force, rel=0.01)
        assert fine.mean_ratio == pytest.approx(coarse.mean_ratio, rel=1e-3)


def test_pull_off_with_link_friction():
    result = pull_off()
    w, wo = result.with_friction.data, result.without_friction.data
    t = w.time.values
    pressed = (t > 0.6) & (t < 0.95)
    # friction at the link outputs holds part of the pressing force before the pull
    assert np.abs(w.contact_force.values[pressed] - wo.contact_force.values[pressed]).max() > 0.5
    assert result.extra_tool_force > 1.0
    assert abs(result.stiction_time) < 0.05
    assert np.isfinite(result.operator_force_difference)


def test_a_run_shorter_than_its_windows_gets_no_verdict(capsys):
    """0.5 s covers neither the pressing window nor the release: undetermined, not divergent;
    the command line, asked for a verdict, says why and exits non-zero."""
    from compliant.cli import main
    from compliant.simulate.impacts import RELEASE_WINDOW

    short = classify(impact_test(0.017, "rubber", duration=0.5), 0.017, "rubber")
    assert short.classification == "undetermined" and not short.run.stop_reason
    assert short.contact_phase is None and short.release_phase is None
    assert main(["simulate", "impact", "--duration", "0.5"]) == 2
    err = capsys.readouterr().err
    assert "undetermined (run too short" in err and f"--duration >= {RELEASE_WINDOW[1]:g}" in err


def test_an_unknown_surface_is_a_typed_error():
    from compliant.errors import ParameterError

    with pytest.raises(ParameterError, match=r"unknown surface 'steel'; expected one of"):
        impact_test(0.017, "steel")
