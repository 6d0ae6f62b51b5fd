"""Seed 000 two-port study: numbers of the report, what it claims, and the CLI output."""

import itertools
import re

import numpy as np
import pytest

import compliant.plotting.amplification as amplification_plots
import compliant.reproduce.amplification as amplification
from compliant.cli import main
from compliant.controllers import Admittance
from compliant.reproduce.amplification import (
    GAIN_GRID,
    MARGIN_CLASSES,
    MU_COMPARISON_OMEGA,
    MU_OMEGA,
    REFERENCE_REGULATOR,
    TIME_CONSTANT_GRID,
    amplification_study,
    cost_minima,
    margin_classes,
    margin_text,
    mu_comparison,
    verified_complementary_stable,
)
from compliant.reproduce.classical import REGIONS, TESTS, classical_comparison
from compliant.robust import RobustStabilityMargin, robust_stability_margin
from compliant.twoport import TwoPort
from compliant.uncertainty import UncertainImpedance


@pytest.fixture(scope="module")
def study():
    return amplification_study()


def test_study_numbers(study):
    Yz = study.responses["z"]
    assert abs(Yz[0, 1, 0]) == pytest.approx(float(REFERENCE_REGULATOR.gain), rel=1e-4)
    assert study.reduced.stable and study.reduced.max_relative_error < 1e-6
    for name in ("C_beta", "C_T", "C_I"):
        c = study.costs[name]
        assert c.shape == (GAIN_GRID.size, TIME_CONSTANT_GRID.size)
        assert np.all(np.isfinite(c)) and np.all(c >= 0)
    # Classical servo behaviour (§2.5.2): amplification improves with the DC gain, ITAE
    # worsens with the time constant at the reference gain.
    i = np.argmin(abs(GAIN_GRID - 0.017))
    assert study.costs["C_beta"][-1, 0] < study.costs["C_beta"][0, 0]
    assert study.costs["C_I"][i, -1] > study.costs["C_I"][i, 0]
    assert len(study.sensitivity) == 10
    m = study.margins
    assert not m.grid_limited
    # The certified search closed at every nominally stable point of the map.
    nominal = np.asarray(m.nominal_stable)
    assert np.all(np.asarray(m.certified)[nominal])
    stable = verified_complementary_stable(m)
    assert 0.2 < stable.mean() < 0.95  # the map has both regions
    # Stable at low gain, not at the highest gain (fast time constant).
    assert stable[0, 0] and not stable[-1, 0]


def test_cost_minima_are_over_complementary_stable_points(study):
    stable = verified_complementary_stable(study.margins)
    lower = np.asarray(study.margins.lower)
    for name, c in study.cost_minima.items():
        assert c.complementary_stable and c.certified
        assert c.lower >= 1.0 and c.margin >= c.lower
        i, j = c.index
        assert stable[i, j]
        assert lower[i, j] == c.lower
        # The smallest cost over the stable points, exactly (same floats).
        assert c.value == study.costs[name][stable].min()
        assert c.n_admissible == int(stable.sum())
    # The filter matters: the unfiltered C_β minimum lies where the margin is below 1
    # (0.74 for this grid), so reporting it would claim a design that is not robust.
    k = np.unravel_index(np.argmin(study.costs["C_beta"]), study.costs["C_beta"].shape)
    assert np.asarray(study.margins.margin)[k] < 1.0
    assert study.cost_minima["C_beta"].value > study.cost_minima["C_beta"].unconstrained_value


def test_cost_minima_refuse_a_map_without_stable_points(study):
    unstable = RobustStabilityMargin(
        method="exact",
        margin=np.zeros((GAIN_GRID.size, TIME_CONSTANT_GRID.size)),
        lower=np.zeros((GAIN_GRID.size, TIME_CONSTANT_GRID.size)),
        upper=np.zeros((GAIN_GRID.size, TIME_CONSTANT_GRID.size)),
        critical_frequency=np.zeros((GAIN_GRID.size, TIME_CONSTANT_GRID.size)),
        destabilizing={},
        omega=np.array([1.0]),
        per_frequency=np.zeros((GAIN_GRID.size, TIME_CONSTANT_GRID.size, 1)),
        mu_upper=None,
        mu_lower=None,
        nominal_stable=np.ones((GAIN_GRID.size, TIME_CONSTANT_GRID.size), dtype=bool),
        nominal_stability_method="poles",
        capped_by=np.full((GAIN_GRID.size, TIME_CONSTANT_GRID.size), ""),
        certified=np.ones((GAIN_GRID.size, TIME_CONSTANT_GRID.size), dtype=bool),
    )
    with pytest.raises(ValueError, match="no grid point is complementary stable"):
        cost_minima(study.costs, unstable)


def _margins(margin, lower, nominal, capped_by, certified=True, grid_limited=False):
    n = len(margin)
    return RobustStabilityMargin(
        method="exact",
        margin=np.asarray(margin, dtype=float),
        lower=np.asarray(lower, dtype=float),
        upper=np.asarray(margin, dtype=float),
        critical_frequency=np.full(n, np.nan),
        destabilizing={},
        omega=np.array([1.0]),
        per_frequency=np.full((n, 1), np.nan),
        mu_upper=None,
        mu_lower=None,
        nominal_stable=np.asarray(nominal, dtype=bool),
        nominal_stability_method="poles",
        capped_by=np.asarray(capped_by),
        grid_limited=grid_limited,
        certified=np.broadcast_to(certified, (n,)),
        band_closed=np.broadcast_to(certified, (n,)),
    )


def test_margin_classes_separate_unstable_from_small_margin():
    m = _margins(
        margin=[0.0, 0.7, 1.05, 1.02, 1.05, 1.004],
        lower=[0.0, 0.7, 0.945, 1.02 * (1 - 1e-6), 1.05 * 0.999, 0.994],
        nominal=[False, True, True, True, True, True],
        capped_by=["unstable nominal", "", "mass", "", "mass", ""],
    )
    assert [MARGIN_CLASSES[k] for k in margin_classes(m)] == [
        "nominally unstable",
        "margin < 1",
        "undecided",  # at the cap, but certified only down to 0.945
        "complementary stable",
        "at the mass cap",
        "undecided",  # margin ≥ 1 with a lower bound below 1
    ]
    # A grid-limited result is never counted complementary stable.
    limited = _margins([1.05], [1.049], [True], ["mass"], grid_limited=True)
    assert not verified_complementary_stable(limited).any()
    assert margin_classes(limited).tolist() == [2]


def test_margin_map_classes_are_consistent(study):
    m = study.margins
    classes = margin_classes(m)
    margin, lower = np.asarray(m.margin), np.asarray(m.lower)
    nominal = np.asarray(m.nominal_stable)
    assert np.array_equal(classes == 0, ~nominal)
    assert np.all(margin[classes == 1] < 1.0)
    assert np.all(lower[classes >= 3] >= 1.0)
    capped = classes == 4
    assert np.all(np.asarray(m.capped_by)[capped] == "mass")
    # At the cap the margin is 1.05 (human mass 2.1 ± 2.0 kg) and, at most capped points,
    # certified 0.1 % below it.
    np.testing.assert_allclose(margin[capped], 1.05, rtol=1e-12)
    assert np.mean(lower[capped] >= 1.05 * (1 - 1e-3) * (1 - 1e-9)) > 0.9


def test_margin_text_says_what_a_capped_margin_means():
    assert margin_text(1.05, 1.04895, "mass", True) == (
        "at least 1.05 (limited by the human mass range; certified ≥ 1.049)"
    )
    assert margin_text(0.7768, 0.7767996, "", True) == "0.7768 (certified ≥ 0.7768)"
    assert "NOT closed" in margin_text(0.9, 0.8, "", False)


def test_mu_against_exact_on_the_full_band(study):
    mu, ex = study.mu_example, study.exact_example
    np.testing.assert_array_equal(mu.omega, MU_COMPARISON_OMEGA)
    assert MU_COMPARISON_OMEGA.size == 160
    assert MU_COMPARISON_OMEGA[0] == pytest.approx(1e-4, rel=1e-12)
    assert MU_COMPARISON_OMEGA[-1] == pytest.approx(1e5, rel=1e-12)
    # The exact margin is certified over all frequencies, not read off a grid.
    assert not ex.grid_limited and bool(ex.certified)
    assert ex.margin == pytest.approx(0.435, abs=5e-4)
    assert ex.critical_frequency == pytest.approx(149.55, abs=0.05)
    assert ex.lower >= ex.margin * (1 - 1e-6) * (1 - 1e-9)
    assert not ex.complementary_stable
    # The comparison grid covers the critical frequency; the seed-style grid does not.
    assert MU_COMPARISON_OMEGA[0] < ex.critical_frequency < MU_COMPARISON_OMEGA[-1]
    assert ex.critical_frequency > MU_OMEGA[-1]
    cmp = mu_comparison(study)
    assert cmp["bracketed"] and cmp["pointwise"]
    assert cmp["n_finite"] >= 1
    assert cmp["omega_min"] <= ex.critical_frequency * 1.2
    assert cmp["omega_max"] >= ex.critical_frequency / 1.2
    assert cmp["n_finite"] + cmp["n_above_cap"] + cmp["n_pruned"] == MU_COMPARISON_OMEGA.size
    # The μ interval is far below 1 too: no method calls this design stable.
    assert mu.upper < 0.5
    # The seed-style grid alone is grid-limited and optimistic (≈ 1.02).
    coarse = study.grid_only_example
    assert coarse.grid_limited and not np.any(coarse.certified)
    assert coarse.margin > 1.0 > ex.margin


def test_mu_comparison_refuses_different_grids(study):
    import dataclasses

    other = dataclasses.replace(study, exact_example=study.margins)
    with pytest.raises(ValueError, match="same frequencies"):
        mu_comparison(other)


def test_seed_literal_form_is_a_position_with_a_doubled_mechanical_path(study):
    sc = study.seed_comparison
    # Below 0.1 rad/s the literal entries are Y/(jω): a position for a velocity.
    assert sc.literal_ratio_magnitude_error < 1e-3
    assert sc.literal_ratio_phase_error < 1.0
    # Its velocity form agrees there, and departs at high frequency.
    assert sc.velocity_low_band < 1e-2
    assert sc.velocity_at[100.0] > 1.0
    assert 1.0 < sc.ten_percent_omega < 10.0
    assert sc.velocity_max >= max(sc.velocity_at.values())


def _figure_texts(monkeypatch):
    """Record the axis labels and legend entries of every figure saved."""
    texts: dict[str, list[str]] = {}
    save = amplification_plots.save_figure

    def recording(fig, path):
        labels = []
        for ax in fig.axes:
            labels += [ax.get_ylabel(), ax.get_xlabel(), ax.get_title()]
            legend = ax.get_legend()
            if legend is not None:
                labels += [t.get_text() for t in legend.get_texts()]
        texts[path.name] = labels
        return save(fig, path)

    monkeypatch.setattr(amplification_plots, "save_figure", recording)
    return texts


def test_cli_writes_the_amplification_report(study, tmp_path, monkeypatch):
    # The study is the fixture's: the CLI path is exercised without a second 2,500-point map.
    monkeypatch.setattr(amplification, "amplification_study", lambda: study)
    texts = _figure_texts(monkeypatch)
    assert main(["reproduce", "amplification", "--out", str(tmp_path)]) == 0
    out = tmp_path / "amplification"
    names = sorted(p.name for p in out.iterdir())
    assert names == sorted(
        [
            "robot_pose.png",
            "twoport_entries.png",
            "transmitted_impedance.png",
            "cost_amplification.png",
            "cost_transparency.png",
            "cost_itae.png",
            "stability_margin.png",
            "classical_tests.png",
            "mu_bounds.png",
            "summary.md",
        ]
    )
    classical_labels = " | ".join(texts["classical_tests.png"])
    for region in REGIONS:
        assert region + " (" in classical_labels
    # Colour bars name quantity and unit; the margin map tells the classes apart.
    assert "amplification cost C_β (–)" in texts["cost_amplification.png"]
    assert "transparency cost C_T (m/(N·s))" in texts["cost_transparency.png"]
    assert "ITAE cost C_I (m·s/N)" in texts["cost_itae.png"]
    margin_labels = " | ".join(texts["stability_margin.png"])
    assert "nominally unstable (" in margin_labels
    assert "nominally stable, κ* < 1" in margin_labels
    assert "limited by the human mass range" in margin_labels
    assert "160 frequencies in [0.0001, 100000] rad/s (both" in " ".join(texts["mu_bounds.png"])

    text = (out / "summary.md").read_text(encoding="utf-8")
    assert "## Sensitivity to the assumed joint parameters" in text
    assert "reduced model stable" in text
    assert "## Complementary stability, z axis" in text
    assert "## Classical two-port tests against complementary stability" in text
    assert f"| Llewellyn | {study.classical.counts['Llewellyn']} of 2500 |" in text
    # The μ comparison states its grid and puts the certified exact margin next to it.
    assert "Grid of the comparison: 160 log-spaced frequencies in [0.0001, 100000] rad/s" in text
    assert "certified exact margin 0.4350" in text
    assert "not complementary stable" in text
    assert "the certified exact margin lies in this interval: yes" in text
    # No margin line presents a grid-limited ≈ 1.02 as a verdict.
    for line in text.splitlines():
        if "margin" in line or "μ" in line:
            if re.search(r"\b1\.02\d*\b", line):
                assert "grid-limited, not a verdict" in line, line
    # The seed's literal form is compared in the same units.
    assert "largest relative difference 100" not in text
    assert "ERRATA item" not in text
    assert "velocity form jω·Y_seed" in text
    # The mass cap in words, and the map's classes apart.
    assert "a margin of 1.05 means at least 1.05: limited by the human mass range" in text
    assert "- nominally unstable: " in text
    assert "- nominally stable, margin < 1" in text
    # Cost minima are taken over the complementary-stable points only.
    assert "Minima over the" in text and "that are complementary stable" in text
    for name, c in study.cost_minima.items():
        row = next(line for line in text.splitlines() if line.startswith(f"| {name} |"))
        assert f"{c.value:.4g}" in row
        assert "certified ≥" in row


# -- classical tests against the margin (§2.1) ------------------------------------------------


def test_the_classical_tests_are_nested_inside_the_certified_margin(study):
    comparison = study.classical
    accepted = [comparison.accepted[name] for name in TESTS]
    for tighter, looser in itertools.pairwise(accepted):
        assert not np.any(tighter & ~looser)  # passive ⇒ Llewellyn ⇒ Z-width ⇒ margin
    assert comparison.contradictions == [] and comparison.nested
    counts = [comparison.counts[name] for name in TESTS]
    assert counts == sorted(counts)
    # The seed's claim in numbers: the classical tests accept fewer regulators (§2.1).
    assert counts[2] < counts[3] and counts[3] == int(np.sum(study.margins.complementary_stable))
    # The regions are the most conservative accepting test.
    for code in range(len(TESTS)):
        earlier = np.zeros_like(accepted[0])
        for k in range(code):
            earlier |= accepted[k]
        np.testing.assert_array_equal(comparison.regions == code, accepted[code] & ~earlier)
    # Least costs, from the maps directly.
    for name in TESTS:
        for cost, (value, index) in comparison.best[name].items():
            values = np.abs(study.costs[cost])[comparison.accepted[name]]
            if values.size == 0:
                assert index is None and np.isnan(value)
            else:
                assert value == np.min(values[np.isfinite(values)])


def test_a_classical_acceptance_the_margin_rejects_is_listed_with_its_destabilizing_pair(study):
    """A test that (wrongly) accepts every regulator: each one the margin rejects is listed,
    with the operator and environment the margin found."""
    from dataclasses import replace

    from compliant.robust.classical import classical_tests

    grid = Admittance(gain=np.array([0.005, 0.05]), time_constant=0.005)
    tp = TwoPort.from_robot(study.robot, study.q, regulator_o=grid)
    wall = UncertainImpedance.stiff_environment()
    tests = classical_tests(tp, wall, axis="z")
    margins = robust_stability_margin(tp, UncertainImpedance.human(), wall, axis="z")
    assert list(np.asarray(margins.complementary_stable)) == [True, False]
    lenient = replace(tests, passive=np.array([True, True]))
    out = classical_comparison(lenient, margins, {"C_T": np.array([1.0, 2.0])})
    assert [c["index"] for c in out.contradictions] == [(1,)] and not out.nested
    listed = out.contradictions[0]
    assert listed["test"] == "passivity" and listed["margin"] < 1
    assert listed["verdict"] == "not complementary stable"
    for name in ("m_o", "c_o", "k_o", "m_e", "c_e", "k_e"):
        assert listed[name] == float(np.asarray(margins.destabilizing[name])[1])
