"""Monte Carlo of the KUKA impact runs against the robust-stability certificate (§2.5.2)."""

import numpy as np
import pytest

from compliant.errors import InputTypeError, ParameterError
from compliant.simulate.montecarlo import CLASSES, box_members, monte_carlo
from compliant.uncertainty import PARAMETER_NAMES, UncertainImpedance


def test_the_reported_destabilizing_pair_of_an_uncertified_gain_is_unstable():
    """β_o/c_v = 0.033 has margin κ < 1. The pair the margin reports (a pole on the imaginary
    axis of the linear loop) keeps the nonlinear robot in an oscillation far above the bound,
    bounded by contact losses; its image on the box diverges (a safety stop). Under the
    certified 0.017 the same two pairs settle."""
    result = monte_carlo(0.033, 0, vertices=False, workers=2)
    assert float(result.margin.margin) < 1.0
    reported, image = result.runs
    assert (reported.kind, image.kind) == ("destabilizing", "destabilizing on the box")
    assert reported.classification == "sustained oscillation"
    assert "contact losses" in reported.evidence
    assert image.classification == "divergent" and image.stop_reason
    same = monte_carlo(0.017, 0, members=[(r.kind, r.parameters) for r in result.runs])
    assert float(same.margin.margin) >= 1.0
    assert [r.classification for r in same.runs] == ["settled", "settled"]


def test_no_member_of_the_boxes_diverges_under_a_certified_gain():
    """0.017 is certified complementary stable: no vertex and no sample diverges."""
    result = monte_carlo(0.017, 4, seed=1, workers=2)
    assert float(result.margin.margin) >= 1.0 and bool(result.margin.certified)
    counts = result.counts()
    assert sum(counts["vertex"].values()) == 64
    assert sum(counts["sample"].values()) == 4
    assert sum(counts["destabilizing"].values()) == 0
    assert sum(counts["destabilizing on the box"].values()) == 0
    assert all(row["divergent"] == 0 and row["undetermined"] == 0 for row in counts.values())
    assert "vertex" in result.summary() and "| vertex | 64 |" in result.markdown()


def test_the_counts_do_not_depend_on_the_worker_count():
    one = monte_carlo(0.033, 3, seed=5, vertices=False, workers=1)
    two = monte_carlo(0.033, 3, seed=5, vertices=False, workers=2)
    assert [r.parameters for r in one.runs] == [r.parameters for r in two.runs]
    assert [r.peak_force for r in one.runs] == [r.peak_force for r in two.runs]
    assert one.counts() == two.counts()


def test_members_are_uniform_samples_the_vertices_and_the_reported_pair():
    human, env = UncertainImpedance.human(), UncertainImpedance.stiff_environment()
    bounds = np.array([human.m, human.c, human.k, env.m, env.c, env.k])
    pair = dict(zip(PARAMETER_NAMES, bounds.mean(axis=1), strict=True))
    members = box_members(human, env, 2000, seed=3, destabilizing=pair, scale=0.5)
    kinds = [k for k, _ in members]
    assert kinds.count("sample") == 2000 and kinds.count("vertex") == 64
    assert kinds[-2:] == ["destabilizing", "destabilizing on the box"]
    # the image: the nominal plus twice the deviation (scale 0.5), clipped into the box
    off = {
        n: v
        for n, v in zip(
            PARAMETER_NAMES, bounds[:, 0] + 0.4 * (bounds[:, 1] - bounds[:, 0]), strict=True
        )
    }
    image = box_members(human, env, 0, seed=3, destabilizing=off, scale=0.5, vertices=False)[1][1]
    expected = bounds.mean(axis=1) - 0.2 * (bounds[:, 1] - bounds[:, 0])
    assert np.allclose([image[n] for n in PARAMETER_NAMES], expected, rtol=1e-12)
    samples = np.array([[p[n] for n in PARAMETER_NAMES] for k, p in members if k == "sample"])
    assert np.all(samples >= bounds[:, 0]) and np.all(samples <= bounds[:, 1])
    # uniform: the mean within 4 standard errors of the centre, the variance of (hi − lo)²/12
    width = bounds[:, 1] - bounds[:, 0]
    assert np.all(
        np.abs(samples.mean(axis=0) - bounds.mean(axis=1)) < 4 * width / np.sqrt(12 * 2000)
    )
    assert np.allclose(samples.var(axis=0), width**2 / 12, rtol=0.1)
    corners = {tuple(p[n] for n in PARAMETER_NAMES) for k, p in members if k == "vertex"}
    assert len(corners) == 64
    assert all(c[i] in bounds[i] for c in corners for i in range(6))
    again = box_members(human, env, 2000, seed=3)
    assert [p for _, p in again[:2000]] == [p for _, p in members[:2000]]
    assert (
        box_members(human, env, 2, seed=3, destabilizing={n: np.nan for n in PARAMETER_NAMES})[-1][
            0
        ]
        == "vertex"
    )


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"samples": -1}, ParameterError, "samples"),
        ({"samples": 2.5}, ParameterError, "samples"),
        ({"workers": 0}, ParameterError, "workers"),
        ({"gain": float("nan")}, ParameterError, "gain"),
        ({"operator_box": (0.1, 4.1)}, InputTypeError, "operator_box"),
    ],
)
def test_bad_arguments_are_typed_errors(kwargs, error, match):
    args = {"gain": 0.017, "samples": 0, "vertices": False} | kwargs
    with pytest.raises(error, match=match):
        monte_carlo(**args)


def test_classes_are_those_of_the_impact_runs():
    from compliant.simulate.impacts import _RANK

    assert set(CLASSES) == set(_RANK)
