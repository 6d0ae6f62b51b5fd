"""Monte Carlo of the KUKA impact runs against the robust-stability certificate (§2.5.2)."""

import numpy as np
import pytest

from compliant.errors import InputTypeError, ParameterError
from compliant.simulate.montecarlo import CLASSES, box_members, monte_carlo
from compliant.uncertainty import PARAMETER_NAMES, UncertainImpedance


def test_the_reported_destabilizing_pair_of_an_uncertified_gain_diverges():
    """β_o/c_v = 0.033 has margin < 1; the pair the margin reports makes the nonlinear,
    sampled robot diverge, while the same pair under the certified 0.017 settles."""
    result = monte_carlo(0.033, 0, vertices=False, workers=1)
    assert float(result.margin.margin) < 1.0
    (run,) = result.runs
    assert run.kind == "destabilizing"
    assert run.classification == "divergent"
    same = monte_carlo(0.017, 0, members=[("destabilizing", run.parameters)], workers=1)
    assert float(same.margin.margin) >= 1.0
    assert same.runs[0].classification == "settled"


def test_no_member_of_the_boxes_diverges_under_a_certified_gain():
    """0.017 is certified complementary stable: no vertex and no sample diverges."""
    result = monte_carlo(0.017, 4, seed=1, workers=2)
    assert float(result.margin.margin) >= 1.0 and bool(result.margin.certified)
    counts = result.counts()
    assert sum(counts["vertex"].values()) == 64
    assert sum(counts["sample"].values()) == 4
    assert sum(counts["destabilizing"].values()) == 0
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
    members = box_members(human, env, 2000, seed=3, destabilizing=pair)
    kinds = [k for k, _ in members]
    assert kinds.count("sample") == 2000 and kinds.count("vertex") == 64
    assert kinds[-1] == "destabilizing"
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
