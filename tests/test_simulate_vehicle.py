"""Seed 001, §6.3: the tethered vehicle under impedance control and under positioning control."""

from dataclasses import replace

import numpy as np
import pytest

from compliant.errors import ParameterError, ShapeError
from compliant.simulate import (
    Profile,
    TetheredVehicle,
    cable_tension_scenario,
    design_vehicle_impedance,
    limit_cycle_ablation,
    positioning_scenario,
    simulate_tethered_vehicle,
)
from compliant.simulate.report import limit_cycle_table
from compliant.simulate.units import FOOT, POUND_FORCE
from compliant.simulate.vehicle import LBF_PER_FT, SETTLED_BOUND


@pytest.fixture(scope="module")
def tension():
    return cable_tension_scenario()


@pytest.fixture(scope="module")
def positioning():
    return positioning_scenario()


def test_steady_tensions_follow_the_target_stiffness(tension):
    """Regions 2 and 3: K × 3 ft = 30 lbf then 60 lbf within 2 %; regions 1 and 4: none."""
    by_name = {r.name: r for r in tension.regions}
    assert by_name["region 2"].expected == pytest.approx(30.0 * POUND_FORCE)
    assert by_name["region 3"].expected == pytest.approx(60.0 * POUND_FORCE)
    for name in ("region 2", "region 3"):
        assert by_name[name].relative_error < 0.02
    for name in ("region 1", "region 4"):
        assert abs(by_name[name].measured) < 0.02 * 30.0 * POUND_FORCE
    assert tension.contact_eigenvalue.real < 0
    # without G_d the static stiffness misses the 10 lbf/ft target (eq. D.23 only in the limit)
    assert tension.static_stiffness_without_feedforward / LBF_PER_FT < 9.8
    t = tension.run.data.time.values
    assert tension.run.data.stiffness_x.values[t >= 80].min() == pytest.approx(20 * LBF_PER_FT)


def test_halving_the_step_keeps_the_tensions(tension):
    fine = cable_tension_scenario(substeps=2, relinearize_every=10)
    for coarse, halved in zip(tension.regions, fine.regions, strict=True):
        assert halved.measured == pytest.approx(coarse.measured, rel=1e-4, abs=1e-6)
    assert fine.impact_peak == pytest.approx(tension.impact_peak, rel=0.01)


def test_positioning_controller_limit_cycles_on_the_cable(positioning):
    """The 2 Hz integrating controller does not settle on the cable (Fig. 6-14)."""
    assert positioning.contact_eigenvalue.real > 0  # the sampled taut loop is unstable
    c = positioning.sway_cycle
    assert c.cycles >= 4
    assert 4.0 < c.period < 9.0
    assert 0.05 < c.amplitude < 0.5  # metres of sway about the anchor line
    assert positioning.surge_amplitude > 0.01
    lo, hi = positioning.tension_range
    assert lo == 0.0 and hi > 1000.0  # the cable slackens and snaps taut every cycle
    # 3 ft beyond the cable: the integrators saturate the thrusters and the vehicle rests on
    # the cable with the largest X force the saturated surge and sway thrusts give at 30°
    surge, sway = TetheredVehicle.recon().thrust_limit[:2]
    capacity = np.cos(np.deg2rad(30)) * surge + np.sin(np.deg2rad(30)) * sway
    assert positioning.beyond_tension == pytest.approx(capacity, rel=0.01)


def test_halving_the_step_keeps_the_limit_cycle(positioning):
    fine = positioning_scenario(substeps=2, relinearize_every=10)
    assert fine.sway_cycle.amplitude == pytest.approx(positioning.sway_cycle.amplitude, rel=0.01)
    assert fine.sway_cycle.period == pytest.approx(positioning.sway_cycle.period, rel=0.01)


def test_vehicle_inputs_are_validated():
    vehicle = TetheredVehicle.recon()
    ctl = design_vehicle_impedance(
        vehicle, heading=0.0, stiffness_x=[10 * LBF_PER_FT], stiffness_y=1e3, stiffness_yaw=1e3
    )
    with pytest.raises(ShapeError, match="three channels"):
        simulate_tethered_vehicle(vehicle, ctl, Profile(times=[0.0], values=[0.0]), duration=1.0)
    with pytest.raises(ParameterError, match="increasing"):
        design_vehicle_impedance(
            vehicle, heading=0.0, stiffness_x=[2.0, 1.0], stiffness_y=1.0, stiffness_yaw=1.0
        )
    for heading in (float("nan"), float("inf"), "0"):
        with pytest.raises(ParameterError, match="heading must be a finite angle"):
            design_vehicle_impedance(
                vehicle, heading=heading, stiffness_x=[1.0], stiffness_y=1.0, stiffness_yaw=1.0
            )
    run = simulate_tethered_vehicle(
        vehicle,
        ctl,
        Profile(times=[0.0], values=[[FOOT, 0.0, 0.0]]),
        duration=2.0,
    )
    assert run.data.position.attrs["units"] == "m, m, rad"
    assert float(np.abs(run.data.tension).max()) == 0.0  # at rest, cable slack


@pytest.fixture(scope="module")
def ablation():
    return limit_cycle_ablation(duration=70.0)


def test_the_limit_cycle_needs_the_saturation_not_the_unstable_sampled_loop(ablation):
    """At 200 Hz the sampled taut loop is stable and the same sway cycle appears; without
    thrust saturation the cycle is gone (a short cable bounce at 100 Hz, settled at 200 Hz)."""
    nominal, fast, free, free_fast = ablation.runs
    assert not nominal.taut_loop_stable and fast.taut_loop_stable
    assert 5.0 < nominal.sway.period < 8.0 and nominal.sway.amplitude > 0.1
    assert fast.repeats(nominal)
    assert not free.repeats(nominal) and not free_fast.repeats(nominal)
    assert free.surge_residual > 10 * SETTLED_BOUND and free.surge.period < 0.3
    assert free_fast.settled
    assert not ablation.unstable_taut_loop_needed and ablation.saturation_needed
    cause = ablation.cause()
    assert "needs the thrust saturation." in cause
    assert "unstable sampled loop with the taut cable — not needed" in cause


def test_the_sway_cycle_rule_compares_period_and_amplitude(ablation):
    nominal = ablation.runs[0]
    slower = replace(nominal, sway=replace(nominal.sway, period=1.2 * nominal.sway.period))
    smaller = replace(nominal, sway=replace(nominal.sway, amplitude=0.7 * nominal.sway.amplitude))
    assert nominal.repeats(nominal)
    assert not slower.repeats(nominal) and not smaller.repeats(nominal)
    table = limit_cycle_table(ablation)
    assert "| 200 Hz sampling | 200 | on | -0.086 +41.2j (stable) | sway cycle" in table
    assert "| as simulated | 100 | on | 0.765 +40.7j (unstable) |" in table
