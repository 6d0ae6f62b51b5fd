"""Seed 001, §6.4: the one-axis table driven against a wall."""

import pytest

from compliant.errors import InputTypeError, ParameterError
from compliant.simulate import (
    OneAxisTable,
    Profile,
    design_table_impedance,
    simulate_table,
    wall_scenario,
)
from compliant.simulate.table import LBF_PER_IN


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
