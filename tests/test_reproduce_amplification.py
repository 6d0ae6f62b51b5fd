"""Seed 000 two-port study: numbers of the report and the CLI output."""

import numpy as np
import pytest

from compliant.cli import main
from compliant.reproduce.amplification import (
    GAIN_GRID,
    REFERENCE_REGULATOR,
    TIME_CONSTANT_GRID,
    amplification_study,
)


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
    stable = np.asarray(study.margins.complementary_stable)
    assert 0.2 < stable.mean() < 0.95  # the map has both regions
    # Stable at low gain, not at the highest gain (fast time constant).
    assert stable[0, 0] and not stable[-1, 0]
    mu, ex = study.mu_example, study.exact_example
    assert mu.lower <= ex.margin * (1 + 1e-5) <= mu.upper * (1 + 1e-5)


def test_cli_writes_the_amplification_report(tmp_path):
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
            "mu_bounds.png",
            "summary.md",
        ]
    )
    text = (out / "summary.md").read_text(encoding="utf-8")
    assert "## Sensitivity to the assumed joint parameters" in text
    assert "reduced model stable" in text
    assert "## Complementary stability, z axis" in text
    assert "at every frequency: yes" in text
