"""Seed 000, §2.6.2: the nine impact tests of Fig. 2.15 and the pull-off of Fig. 2.16."""

from dataclasses import replace

import numpy as np
import pytest

from compliant.simulate import (
    GAINS,
    SURFACES,
    PhaseMetrics,
    classify,
    hand_ablation,
    impact_study,
    impact_table,
    impact_test,
    pull_off,
    pull_off_ablation,
)
from compliant.simulate.impacts import FIT_QUALITY, GROWTH
from compliant.simulate.report import hand_table


@pytest.fixture(scope="module")
def study():
    return impact_study()


def test_the_high_gain_is_unstable_on_every_surface(study):
    """β_o/c_v = 0.033 (robust margin < 1): no surface settles; where the envelope grows faster
    than GROWTH with a good fit the run is divergent, where it does not (the spring: a large
    oscillation growing at well under 0.5/s) it is a sustained oscillation."""
    assert float(study.margins[0.033].margin) < 1.0
    spring = study.outcomes[(0.033, "spring")]
    press = spring.contact_phase
    assert spring.classification == "sustained oscillation"
    assert press.residual_operator > press.mean_operator  # larger than the force it rides on
    assert 0.0 < press.growth_operator < GROWTH and 0.0 < press.growth_environment < GROWTH
    assert "F_o: r = 396 N > 4.74 N, σ = +0.18/s" in spring.evidence
    for s in ("rubber", "aluminium"):  # pressing settles; free motion with the hand does not
        o = study.outcomes[(0.033, s)]
        assert (o.contact_class, o.release_class) == ("settled", "divergent")
        free = o.release_phase
        assert free.growth_operator > GROWTH and free.fit_operator >= FIT_QUALITY
        assert o.evidence.startswith("after release: F_o: r = ")


def test_the_label_follows_the_measured_growth_and_its_fit():
    """The rule on stated quantities: growth counts only above GROWTH with R² ≥ FIT_QUALITY
    and a residual above the bound; the size of the residual alone never makes divergence."""
    base = PhaseMetrics(
        window=(0.9, 2.05),
        residual_environment=0.1,
        residual_operator=300.0,  # 15 times the 20 N scale
        growth_environment=float("nan"),
        growth_operator=0.3,
        fit_environment=float("nan"),
        fit_operator=0.99,
        mean_environment=100.0,
        mean_operator=20.0,
        contact_losses=0,
    )
    assert base.label(20.0, pressing=False) == "sustained oscillation"
    grows = replace(base, growth_operator=0.6)
    assert grows.label(20.0, pressing=False) == "divergent"
    assert replace(grows, fit_operator=0.7).label(20.0, pressing=False) == "sustained oscillation"
    small = replace(grows, residual_operator=0.9)  # below 5 % of 20 N
    assert small.label(20.0, pressing=False) == "settled"
    assert replace(small, contact_losses=1).label(20.0, pressing=True) == "sustained oscillation"
    assert "F_o: r = 300 N > 1 N, σ = +0.60/s (R² 0.99)" in grows.evidence(20.0, pressing=False)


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


def test_pull_off_with_link_friction(pull):
    result = pull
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


def test_another_hand_changes_the_high_gain_outcome(study):
    """With the box's 2.1 kg hand instead of 3 kg the rubber run at 0.033 no longer diverges
    after the release: its outcome depends on the hand."""
    rubber = replace(study, outcomes={k: v for k, v in study.outcomes.items() if k[1] == "rubber"})
    hands = hand_ablation(rubber, gain=0.033, mass=2.1)
    heavy, light = hands.outcomes[(3.0, "rubber")], hands.outcomes[(2.1, "rubber")]
    assert heavy is study.outcomes[(0.033, "rubber")]
    assert heavy.classification == "divergent" and light.classification != "divergent"
    assert light.release_phase.residual_operator < 0.2 * heavy.release_phase.residual_operator
    assert hands.changed() == ("rubber",)
    assert "depend on the hand" in hands.cause() and "divergent with 3 kg" in hands.cause()
    row = hand_table(hands).splitlines()[-1]
    assert row.startswith("| rubber | divergent | after release: F_o: r = 314 N")


@pytest.fixture(scope="module")
def pull():
    return pull_off()


def test_softer_joint_control_does_not_lengthen_the_stiction(pull):
    """The short lift-off delay is not the stiff joint control's doing: with K_P × 0.1 the
    delay stays within 50 ms (the seed's is 0.15 s) although the softer joints change the
    pull (more force kept at the tool)."""
    ablation = pull_off_ablation(pull, gain_scale=0.1)
    soft = ablation.softened
    assert ablation.nominal is pull
    assert abs(soft.stiction_time) < 0.05
    assert soft.extra_tool_force > pull.extra_tool_force + 1.0
    assert not ablation.supported and "is not supported" in ablation.cause()
    longer = replace(ablation, softened=replace(soft, stiction_time=0.15))
    assert longer.supported and "is supported" in longer.cause()
