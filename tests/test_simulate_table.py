"""Seed 001, §6.4: the one-axis table driven against a wall."""

import itertools
from dataclasses import replace

import pytest

from compliant.errors import InputTypeError, ParameterError
from compliant.simulate import (
    KelvinVoigt,
    OneAxisTable,
    Profile,
    design_table_impedance,
    simulate_table,
    table_contact_radius,
    wall_scenario,
)
from compliant.simulate.table import (
    LBF_PER_IN,
    contact_stability_bands,
    simulated_stability_limit,
)


@pytest.fixture(scope="module")
def wall():
    return wall_scenario()


def test_contact_force_follows_the_stiffness(wall):
    """In contact F = K (command − wall), up to the sensor's compliance in series."""
    assert wall.series_error < 0.02
    K, k = 3.5 * LBF_PER_IN, wall.table.contact.stiffness
    assert wall.stiffness_error == pytest.approx(K / (K + k), abs=0.02)
    assert wall.in_contact.sum() > 500
    assert wall.contact_radius < 1.0
    assert k < wall.stability_limit < 5 * k
    assert len([e for e in wall.run.events if e.onset]) == 3  # one contact per command period
    d = wall.run.data
    assert d.force.attrs["units"] == "N"
    away = d.position.values < wall.table.wall - 1e-3
    assert away.sum() > 100 and float(d.force.values[away].max()) == 0.0


def test_halving_the_step_keeps_the_force(wall):
    fine = wall_scenario(substeps=4, relinearize_every=20)
    assert fine.peak_force == pytest.approx(wall.peak_force, rel=0.005)
    assert fine.series_error == pytest.approx(wall.series_error, abs=0.002)


def test_table_inputs_are_validated():
    table = OneAxisTable.seed_table()
    with pytest.raises(ParameterError, match="lead"):
        OneAxisTable(
            platform_mass=1.0,
            rotor_inertia=1e-5,
            lead=0.0,
            amplifier_bandwidth=1e3,
            torque_limit=1.0,
            friction=table.friction,
            contact=table.contact,
        )
    design = design_table_impedance(table)
    with pytest.raises(InputTypeError, match="one channel"):
        simulate_table(table, design, Profile(times=[0.0], values=[[0.0, 0.0]]), duration=1.0)


def test_stability_limit_of_the_simulated_plant_agrees_with_the_simulator(wall):
    """The z-plane limit with the 1 kHz amplifier lies inside the bracket the simulator's
    bisection finds (runs pressed on the wall, the envelope decaying or growing), and below
    the ideal-amplifier limit; the same at zero contact damping, where it is half as large."""
    table = wall.table
    design = wall.run.design
    limit = wall.stability_limit
    (low, ideal), *_ = contact_stability_bands(table, design, 0.01, amplifier=False)
    assert low < table.contact.stiffness and limit < 0.97 * ideal
    assert table_contact_radius(table, design, 0.01, 0.99 * limit) < 1.0
    assert table_contact_radius(table, design, 0.01, 1.01 * limit) > 1.0
    found = simulated_stability_limit(table, design, (0.95 * limit, 1.05 * limit))
    assert found.stable <= limit <= found.unstable
    assert found.unstable / found.stable - 1.0 < 0.006
    undamped = replace(table, contact=KelvinVoigt(stiffness=table.contact.stiffness, damping=0.0))
    ((_, limit0),) = contact_stability_bands(undamped, design, 0.01)
    assert 0.4 * limit < limit0 < 0.6 * limit
    found0 = simulated_stability_limit(undamped, design, (0.95 * limit0, 1.05 * limit0))
    assert found0.stable <= limit0 <= found0.unstable


def test_the_stable_band_shrinks_to_nothing_with_much_contact_damping(wall):
    """More contact damping raises the stiffness limit, until from some damping on no contact
    stiffness is stable (the force feedback acts on the damping force too)."""
    table, design = wall.table, wall.run.design
    tops = []
    for c in (0.0, 50.0, 100.0, 150.0):
        ((_, top),) = contact_stability_bands(table, design, 0.01, damping=c)
        tops.append(top)
    assert all(b > a for a, b in itertools.pairwise(tops))
    assert contact_stability_bands(table, design, 0.01, damping=200.0) == ()
    with pytest.raises(ParameterError, match="damping must be non-negative"):
        table_contact_radius(table, design, 0.01, 1e4, damping=-1.0)
