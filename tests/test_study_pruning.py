"""Pruned evaluation against the exhaustive one: the same optimum, Table 2.1 and schedule.

The exhaustive run computes every set's certified margin (on a Dask cluster); the pruned run
only those the optimum depends on (``compliant.study.pruning``). Everything the study reports
must be the same bits; the sets it left out must say so.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from compliant.study import (
    DaskExecutor,
    LocalExecutor,
    StudySpec,
    controller_comparison,
    fit_gain_schedule,
    run_study,
)
from compliant.study.evaluate import WITNESS_LEVEL
from compliant.study.results import VERDICTS
from compliant.study.scoring import NOT_EVALUATED

SPEC = """\
[study]
name = "pruning"
axes = ["y", "z"]
amplification = 5.0

[robot]
model = "kuka_lwr4"

[configurations]
poses = ["home", "fig_2_13", "stiff"]

[[structures]]
type = "admittance"
gain = {{min = 1e-3, max = 0.3, points = 6}}
time_constant = {{min = 0.005, max = 0.2, points = 6}}

[[structures]]
type = "pi"
kp = {{min = 1e-4, max = 0.1, points = 5}}
ki = {{min = 1e-3, max = 10.0, points = 5}}

[[structures]]
type = "lead_lag"
gain = {{min = 1e-3, max = 0.3, points = 3}}
zero = {{min = 0.1, max = 200.0, points = 3}}
pole = {{min = 0.1, max = 200.0, points = 3}}

[refinement]
levels = 1
zoom = 5.0

[cost]
weights = {weights}
normalization = "{normalization}"
frequency = {{min = 1e-2, max = 1e2, points = 60}}

[margin]
evaluation = "{evaluation}"

[execution]
chunk_size = 40
"""

#: Columns that count sets rather than report the optimum: a pruned run counts the
#: complementary-stable and ranked sets among those it evaluated.
COUNTS = ("n_stable", "n_ranked", "n_evaluated")
MARGIN_VARIABLES = (
    "nominal_stable",
    "certified",
    "band_closed",
    "margin",
    "margin_lower",
    "margin_upper",
    "critical_frequency",
    "capped_by",
)


def _spec(evaluation: str, normalization: str = "across", weights: str = "[1.0, 1.0, 1.0]"):
    return StudySpec.from_text(
        SPEC.format(evaluation=evaluation, normalization=normalization, weights=weights)
    )


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("pruning")
    pruned = run_study(_spec("pruned"), root / "pruned", progress=None)
    exhaustive = run_study(
        _spec("exhaustive"), root / "exhaustive", executor=DaskExecutor(workers=2), progress=None
    )
    return pruned, exhaustive


def test_pruned_and_exhaustive_optimum_tables_are_identical(runs):
    pruned, exhaustive = runs
    a, b = pruned.results.optimum, exhaustive.results.optimum
    assert len(a) == 3 * 2 * 3 and (a.level >= 0).all()
    pd.testing.assert_frame_equal(a.drop(columns=list(COUNTS)), b.drop(columns=list(COUNTS)))
    # Not vacuous: the pruned run left margins out, the exhaustive one none.
    assert (a.n_evaluated < a.n_sets).any() and (b.n_evaluated == b.n_sets).all()
    assert (a.n_evaluated <= b.n_evaluated).all()


def test_table_2_1_and_the_gain_schedule_are_identical(runs):
    pruned, exhaustive = runs
    for configuration in ("home", "fig_2_13", "stiff"):
        pd.testing.assert_frame_equal(
            controller_comparison(pruned.results, configuration, "z").drop(columns="n_ranked"),
            controller_comparison(exhaustive.results, configuration, "z").drop(columns="n_ranked"),
        )
    a = fit_gain_schedule(pruned.results, axis="z")
    b = fit_gain_schedule(exhaustive.results, axis="z")
    assert repr(a) == repr(b)  # every field, NaN included


def test_every_set_says_what_was_decided(runs):
    pruned, exhaustive = runs
    skipped_code = VERDICTS.index(NOT_EVALUATED)
    witnessed_sets = 0
    for name, levels in pruned.results.datasets.items():
        for level, (p, e) in enumerate(zip(levels, exhaustive.results.datasets[name], strict=True)):
            evaluated = p.evaluated.values == 1
            refined = ~np.isnan(p.C_beta.values)
            assert not np.any((e.verdict.values == skipped_code) & refined)
            # Every set with a margin or a destabilizing pair has the exhaustive verdict.
            np.testing.assert_array_equal(p.verdict.values[evaluated], e.verdict.values[evaluated])
            # A pair found on the grid at WITNESS_LEVEL: no margin, an upper bound below 1,
            # and the exhaustive margin is below 1 too.
            witnessed = evaluated & (p.nominal_stable.values == 1) & np.isnan(p.margin.values)
            witnessed_sets += int(witnessed.sum())
            assert np.all(p.margin_upper.values[witnessed] == WITNESS_LEVEL)
            assert np.all(e.margin_upper.values[witnessed] < 1.0)
            # Where a margin was computed it is the exhaustive run's, to the bit.
            margined = evaluated & ~witnessed
            for var in MARGIN_VARIABLES:
                np.testing.assert_array_equal(p[var].values[margined], e[var].values[margined])
            # Where none was, the set says so, with no value that reads like a margin.
            skipped = refined & ~evaluated
            assert np.all(p.verdict.values[skipped] == skipped_code)
            assert np.all(np.isnan(p.margin.values[skipped]))
            assert np.all(p.nominal_stable.values[skipped] == -1)
            assert np.all(np.isnan(p.global_cost.values[skipped]))
            # The costs are computed for every set in both modes.
            np.testing.assert_array_equal(p.C_I.values, e.C_I.values)
            if level == 0 and name in ("admittance", "pi"):  # the maps: in full
                assert np.all(p.evaluated.sel(configuration="home", axis="z").values == 1)
    assert witnessed_sets > 0


def test_per_structure_normalization_and_a_zero_weight_give_the_same_optimum(tmp_path):
    kwargs = {"normalization": "structure", "weights": "[1.0, 0.0, 2.0]"}
    pruned = run_study(_spec("pruned", **kwargs), tmp_path / "p", progress=None)
    exhaustive = run_study(
        _spec("exhaustive", **kwargs), tmp_path / "e", executor=LocalExecutor(), progress=None
    )
    a, b = pruned.results.optimum, exhaustive.results.optimum
    pd.testing.assert_frame_equal(a.drop(columns=list(COUNTS)), b.drop(columns=list(COUNTS)))
    assert (a.n_evaluated < a.n_sets).any()
