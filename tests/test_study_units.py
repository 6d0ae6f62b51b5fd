"""Units of a study: chunking, evaluation against point-by-point calls, scoring, refinement."""

from __future__ import annotations

import numpy as np
import pytest

from compliant.controllers import PI, Admittance, LeadLag
from compliant.errors import NoSetPointError, UnstableNominalLoopError
from compliant.robots import KUKA_LWR4_POSES
from compliant.robust import robust_stability_margin
from compliant.study import (
    CAPPED_BY,
    ParameterGrid,
    StructureSpec,
    StudySpec,
    Unit,
    chunk_grid,
    evaluate_unit,
    level_zero_grids,
    optimum,
    refined_grid,
    score,
)
from compliant.twoport import TwoPort, amplification_cost, itae, transparency_cost

SPEC = """\
[study]
axes = ["z"]
[robot]
model = "kuka_lwr4"
[configurations]
poses = ["stiff"]
[[structures]]
type = "admittance"
gain = {min = 1e-3, max = 0.3, points = 6}
time_constant = {min = 0.005, max = 0.2, points = 6}
[[structures]]
type = "lead_lag"
gain = {min = 1e-3, max = 0.1, points = 3}
zero = {min = 1, max = 100, points = 3}
pole = {min = 1, max = 100, points = 3}
[[structures]]
type = "pi"
kp = {min = 1e-3, max = 0.03, points = 2}
ki = {min = 0.01, max = 1, points = 2}
[cost]
frequency = {min = 1e-2, max = 1e2, points = 60}
[execution]
chunk_size = 7
"""


@pytest.fixture(scope="module")
def spec():
    return StudySpec.from_text(SPEC)


@pytest.fixture(scope="module")
def robot(spec):
    return spec.robot.build()


def _unit(structure: str, **values) -> Unit:
    arrays = {k: np.asarray(v, dtype=float) for k, v in values.items()}
    return Unit(
        level=0, structure=structure, configuration=0, axis="z", chunk=0, start=0, parameters=arrays
    )


def test_chunks_cover_the_grid_once_in_c_order(spec):
    s = spec.structure("lead_lag")
    values = {k: g.values() for k, g in s.grids.items()}
    units = chunk_grid(spec, s, values, level=0, configuration=0, axis="z")
    assert [u.size for u in units] == [7, 7, 7, 6]
    assert [u.start for u in units] == [0, 7, 14, 21]
    flat = {k: np.concatenate([u.parameters[k] for u in units]) for k in values}
    mesh = np.meshgrid(*values.values(), indexing="ij")
    for k, m in zip(values, mesh, strict=True):
        np.testing.assert_array_equal(flat[k], m.ravel())
    assert len({u.key for u in units}) == 4 and units[3].key == "L0-lead_lag-c000-z-k0003"
    grids = level_zero_grids(spec, 2)
    assert len(grids) == 2 * 1 * 3


def _point_by_point(spec, robot, regulator, axis="z"):
    """One margin call for one parameter set; None for a nominally unstable loop."""
    tp = TwoPort.from_robot(robot, KUKA_LWR4_POSES["stiff"], regulator_o=regulator)
    try:
        m = robust_stability_margin(
            tp, spec.operator, spec.environment, omega=spec.margin_omega, axis=axis
        )
    except UnstableNominalLoopError:
        m = None
    return tp, m


def _assert_same_margin(out, i, m):
    if m is None:
        assert not out["nominal_stable"][i] and np.isnan(out["margin"][i])
        assert CAPPED_BY[out["capped_by"][i]] == "unstable nominal"
        return
    assert out["nominal_stable"][i] == m.nominal_stable
    assert out["certified"][i] == m.certified
    assert out["margin"][i] == pytest.approx(m.margin, rel=1e-5)
    assert out["margin_lower"][i] == pytest.approx(m.lower, rel=1e-5)
    assert CAPPED_BY[out["capped_by"][i]] == m.capped_by


def test_a_unit_matches_one_margin_and_cost_call_per_parameter_set(spec, robot):
    gains, taus = [0.001, 0.01, 0.03, 0.09, 0.2], [0.005, 0.05, 0.01, 0.2, 0.02]
    out = evaluate_unit(
        spec, KUKA_LWR4_POSES["stiff"], _unit("admittance", gain=gains, time_constant=taus)
    )
    assert out["nominal_stable"].dtype == bool and out["capped_by"].dtype == np.int8
    for i, (g, tau) in enumerate(zip(gains, taus, strict=True)):
        tp, m = _point_by_point(spec, robot, Admittance(gain=g, time_constant=tau))
        _assert_same_margin(out, i, m)
        Y = tp.axis_response(spec.cost_omega, "z")
        assert out["C_beta"][i] == pytest.approx(float(amplification_cost(Y, 5.0)), rel=1e-12)
        assert out["C_T"][i] == pytest.approx(float(transparency_cost(Y)), rel=1e-12)
        t, y, sp = tp.step_response_eo("z", tau=1.0, n_samples=1001)
        assert out["C_I"][i] == pytest.approx(float(itae(t, y, sp)), rel=1e-9)
    assert out["nominal_stable"].any() and not out["nominal_stable"].all()


def test_a_chunk_that_is_all_nominally_unstable_gets_no_margin(spec):
    out = evaluate_unit(
        spec,
        KUKA_LWR4_POSES["stiff"],
        _unit("admittance", gain=[0.3, 0.3], time_constant=[0.05, 0.2]),
    )
    assert not out["nominal_stable"].any() and not out["certified"].any()
    for name in ("margin", "margin_lower", "margin_upper"):  # no margin, not a margin of 0
        assert np.all(np.isnan(out[name]))
    assert [CAPPED_BY[c] for c in out["capped_by"]] == ["unstable nominal"] * 2
    assert np.all(np.isfinite(out["C_beta"])) and np.all(np.isfinite(out["C_T"]))


def test_a_lead_lag_unit_matches_point_by_point(spec, robot):
    params = {"gain": [0.001, 0.02, 0.1], "zero": [1.0, 10.0, 100.0], "pole": [10.0, 1.0, 100.0]}
    out = evaluate_unit(spec, KUKA_LWR4_POSES["stiff"], _unit("lead_lag", **params))
    for i in range(3):
        reg = LeadLag(**{k: v[i] for k, v in params.items()})
        _, m = _point_by_point(spec, robot, reg)
        _assert_same_margin(out, i, m)


def test_a_pi_unit_matches_point_by_point(spec, robot):
    """With integral action C_I is measured against the ramp asymptote (the study's default
    ``itae_reference``); the literal constant set point leaves it undefined (NaN)."""
    params = {"kp": [0.001, 0.03], "ki": [0.01, 1.0]}
    unit = _unit("pi", **params)
    out = evaluate_unit(spec, KUKA_LWR4_POSES["stiff"], unit)
    literal = StudySpec.from_text(SPEC.replace("[cost]", '[cost]\nitae_reference = "dc"'))
    assert literal.cost.itae_reference == "dc" and spec.cost.itae_reference == "asymptote"
    out_dc = evaluate_unit(literal, KUKA_LWR4_POSES["stiff"], unit)
    for i in range(2):
        tp, m = _point_by_point(spec, robot, PI(kp=params["kp"][i], ki=params["ki"][i]))
        _assert_same_margin(out, i, m)
        t, y, ramp = tp.step_response_eo("z", tau=1.0, n_samples=1001, reference="asymptote")
        assert out["C_I"][i] == pytest.approx(float(itae(t, y, ramp)), rel=1e-9)
        with pytest.raises(NoSetPointError):
            tp.step_response_eo("z", tau=1.0, n_samples=1001)
        assert np.isnan(out_dc["C_I"][i])


# -- scoring ----------------------------------------------------------------------------------


def _block(c_beta, c_t, c_i, stable):
    n = len(c_beta)
    ok = np.asarray(stable, dtype=bool)
    return {
        "nominal_stable": ok,
        "certified": ok,
        "band_closed": ok,
        "margin": np.where(ok, 1.05, 0.5),
        "margin_lower": np.where(ok, 1.04, 0.4),
        "margin_upper": np.where(ok, 1.05, 0.5),
        "C_beta": np.asarray(c_beta, float),
        "C_T": np.asarray(c_t, float),
        "C_I": np.asarray(c_i, float),
        "size": n,
    }


def test_scoring_normalizes_per_structure_or_across():
    a = _block([1.0, 2.0, 3.0], [0.0, 1.0, 2.0], [5.0, 5.0, 9.0], [True, True, False])
    b = _block([3.0, 5.0], [2.0, 2.0], [1.0, 9.0], [True, True])
    per = score({"a": [a], "b": [b]}, (1.0, 1.0, 1.0), "structure", "certified")
    # a: C_beta over {1, 2} → 0, 1; C_T over {0, 1} → 0, 1; C_I all 5 → 0 (eqs. 2.27–2.28)
    np.testing.assert_allclose(per["a"][0]["global_cost"], [0.0, 2.0, np.nan])
    np.testing.assert_allclose(per["b"][0]["global_cost"], [0.0, 2.0])
    across = score({"a": [a], "b": [b]}, (1.0, 1.0, 1.0), "across", "certified")
    # C_beta over {1, 2, 3, 5}: /4; C_T over {0, 1, 2, 2}: /2; C_I over {5, 5, 1, 9}: /8 (2.30–2.31)
    np.testing.assert_allclose(
        across["a"][0]["global_cost"], [0.0 + 0.0 + 0.5, 0.25 + 0.5 + 0.5, np.nan]
    )
    np.testing.assert_allclose(across["b"][0]["global_cost"], [0.5 + 1.0 + 0.0, 1.0 + 1.0 + 1.0])
    assert optimum(across["a"]) == (0, 0) and optimum(across["b"]) == (0, 0)
    weighted = score({"a": [a]}, (0.0, 0.0, 1.0), "structure", "certified")
    assert optimum(weighted["a"]) == (0, 0)  # a tie goes to the first set


def test_sets_that_are_not_certified_or_have_infinite_cost_do_not_count():
    a = _block([1.0, 2.0, 3.0], [0.0, 1.0, 2.0], [5.0, np.inf, 9.0], [True, True, True])
    a["certified"] = np.array([True, True, False])
    out = score({"a": [a]}, (1.0, 1.0, 1.0), "structure", "certified")
    np.testing.assert_array_equal(out["a"][0]["ranked"], [True, False, False])
    grid = score({"a": [a]}, (1.0, 1.0, 1.0), "structure", "grid")
    np.testing.assert_array_equal(grid["a"][0]["ranked"], [True, False, True])
    # Without weight on C_I, its infinite value does not keep a set out of the ranking.
    no_itae = score({"a": [a]}, (1.0, 1.0, 0.0), "structure", "grid")
    np.testing.assert_array_equal(no_itae["a"][0]["ranked"], [True, True, True])
    np.testing.assert_allclose(no_itae["a"][0]["global_cost"], [0.0, 1.0, 2.0])
    assert np.isnan(no_itae["a"][0]["C_I_norm"][1])
    none = score({"a": [_block([1.0], [1.0], [1.0], [False])]}, (1, 1, 1), "across", "certified")
    assert np.isnan(none["a"][0]["global_cost"]).all() and optimum(none["a"]) is None


def test_refinement_centres_each_structure_on_its_optimum(spec):
    s = spec.structure("admittance")
    values = {k: g.values() for k, g in s.grids.items()}
    mesh = [m.ravel() for m in np.meshgrid(*values.values(), indexing="ij")]
    params = dict(zip(values, mesh, strict=True))
    n = mesh[0].size
    cost = np.arange(n, dtype=float)[::-1].copy()  # least at the last set …
    stable = np.ones(n, dtype=bool)
    stable[-1] = False  # … which is unstable: the optimum is the one before
    block = _block(cost, cost, cost, stable)
    out = refined_grid(spec, 1, {"admittance": [(params, block)]})
    assert set(out) == {"admittance"}
    assert out["admittance"]["gain"][-1] == pytest.approx(0.3)
    np.testing.assert_array_equal(
        out["admittance"]["time_constant"],
        s.grids["time_constant"].zoomed(values["time_constant"][-2], spec.refinement.zoom),
    )
    nothing = _block(cost, cost, cost, np.zeros(n, dtype=bool))
    assert refined_grid(spec, 1, {"admittance": [(params, nothing)]}) == {}


def test_a_structure_builds_its_regulator_grid():
    s = StructureSpec(
        type="lead_lag",
        grids={
            "gain": ParameterGrid(min=0.01, max=0.02, points=2),
            "zero": ParameterGrid(min=1, max=1, points=1),
            "pole": ParameterGrid(min=2, max=2, points=1),
        },
    )
    reg = s.regulator({"gain": np.array([0.01, 0.02]), "zero": np.ones(2), "pole": np.full(2, 2.0)})
    assert isinstance(reg, LeadLag) and reg.batch_shape == (2,)
    np.testing.assert_allclose(reg.dc_gain(), [0.005, 0.01])


def test_a_urdf_robot_without_gains_gets_them_designed_at_each_configuration(tmp_path):
    """As ``compliant analyze`` does: the pole-placement rule at the unit's configuration."""
    from compliant.robots import design_joint_gains
    from tests.arm4 import four_dof_urdf

    (tmp_path / "arm.urdf").write_text(four_dof_urdf(), encoding="utf-8")
    text = """\
[study]
axes = ["z"]
[robot]
model = "urdf"
urdf = "arm.urdf"
stiffness = [2000, 2000, 2000, 2000]
damping = [2, 2, 2, 2]
rotor_inertia = [0.5, 0.5, 0.3, 0.1]
[robot.frames]
operator = "operator_sensor"
end_effector = "ee_sensor"
wrist_center = "wrist"
[configurations.joints]
bent = [0.3, 0.6, -0.9, 0.2]
other = [0.0, 0.9, -1.2, 0.4]
[[structures]]
type = "admittance"
gain = {min = 0.001, max = 0.01, points = 2}
time_constant = {min = 0.005, max = 0.05, points = 2}
"""
    path = tmp_path / "spec.toml"
    path.write_text(text, encoding="utf-8")
    spec = StudySpec.from_toml(path)
    assert spec.robot.gains is None
    configurations = [np.array([0.3, 0.6, -0.9, 0.2]), np.array([0.0, 0.9, -1.2, 0.4])]
    for q in configurations:
        designed = design_joint_gains(spec.robot.build(), q, negative_gains="passive").gains
        robot = spec.robot.build_at(q)
        np.testing.assert_array_equal(robot.gains.KP, designed.KP)
        out = evaluate_unit(spec, q, _unit("admittance", gain=[0.001], time_constant=[0.005]))
        tp = TwoPort.from_robot(robot, q, regulator_o=Admittance(gain=0.001, time_constant=0.005))
        m = robust_stability_margin(tp, spec.operator, spec.environment, axis="z")
        assert out["margin"][0] == pytest.approx(float(m.margin), rel=1e-9)
    gains_at = [spec.robot.build_at(q).gains.KP for q in configurations]
    assert not np.array_equal(*gains_at)  # designed per configuration
