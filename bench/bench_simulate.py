"""Real-time ratios of the time-domain simulations (simulated time / wall-clock time).

Targets: the KUKA LWR 4+ impact run (3 s simulated, 1 kHz loop, 2 steps per sample) at least
as fast as real time; the seed-001 scenarios (tethered vehicle, one-axis table) at least
100 times faster than real time. Each simulation is timed on its own (the controller designs
are made beforehand and not counted), best of ``REPEAT`` runs; the machine's load average is
printed with the ratios, since other work on the machine slows every run.

Run: ``.venv/bin/python bench/bench_simulate.py`` (or ``make bench``).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable

import numpy as np

from compliant.simulate import (
    Profile,
    TetheredVehicle,
    design_table_impedance,
    design_vehicle_impedance,
    design_vehicle_positioning,
    impact_test,
    simulate_table,
    simulate_tethered_vehicle,
)
from compliant.simulate.table import OneAxisTable
from compliant.simulate.units import FOOT, INCH
from compliant.simulate.vehicle import LBF_PER_FT, POUND_FORCE

REPEAT = 3


def best_of(run: Callable[[], object]) -> float:
    """Smallest wall-clock time of ``REPEAT`` calls (s)."""
    times = []
    for _ in range(REPEAT):
        t0 = time.perf_counter()
        run()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    impact_test(0.017, "rubber", duration=0.05)  # imports and first calls out of the timing
    cases: list[tuple[str, float, Callable[[], object], float]] = []
    for surface in ("spring", "rubber", "aluminium"):
        cases.append(
            (f"KUKA impact, 0.017 on {surface}", 3.0, lambda s=surface: impact_test(0.017, s), 1.0)
        )

    vehicle = TetheredVehicle.recon()
    psi = np.deg2rad(30.0)
    L = vehicle.cable_length
    impedance = design_vehicle_impedance(
        vehicle,
        heading=psi,
        stiffness_x=np.linspace(10.0, 20.0, 11) * LBF_PER_FT,
        stiffness_y=200.0 * LBF_PER_FT,
        stiffness_yaw=200.0 * POUND_FORCE * FOOT,
    )
    command = Profile(
        times=[0.0, 5.0, 30.0, 100.0, 110.0],
        values=[[v, 0.0, psi] for v in (L - 2 * FOOT, L - 2 * FOOT, L + 3 * FOOT, L + 3 * FOOT, L)],
    )
    stiffness = Profile(times=[60.0, 80.0], values=[10.0 * LBF_PER_FT, 20.0 * LBF_PER_FT])
    cases.append(
        (
            "vehicle, impedance control (Fig. 6-13)",
            140.0,
            lambda: simulate_tethered_vehicle(
                vehicle,
                impedance,
                command,
                duration=140.0,
                stiffness=stiffness,
                initial_position=(L - 2 * FOOT, 0.0, psi),
            ),
            100.0,
        )
    )
    positioning = design_vehicle_positioning(vehicle, heading=psi)
    approach = Profile(
        times=[0.0, 5.0, 20.0],
        values=[[L - 2 * FOOT, 0.0, psi], [L - 2 * FOOT, 0.0, psi], [L + 0.01, 0.0, psi]],
    )
    cases.append(
        (
            "vehicle, positioning control (Fig. 6-14)",
            100.0,
            lambda: simulate_tethered_vehicle(
                vehicle,
                positioning,
                approach,
                duration=100.0,
                initial_position=(L - 2 * FOOT, 0.0, psi),
            ),
            100.0,
        )
    )
    table = OneAxisTable.seed_table()
    design = design_table_impedance(table)
    ramp = Profile(times=[0.0, 4.0, 8.0], values=[-0.5 * INCH, 1.5 * INCH, -0.5 * INCH], period=8.0)
    cases.append(
        (
            "table against the wall (Fig. 6-16)",
            24.0,
            lambda: simulate_table(table, design, ramp, duration=24.0),
            100.0,
        )
    )

    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"load average {load:.2f} on {os.cpu_count()} CPUs; best of {REPEAT} runs")
    print(f"{'scenario':45s} {'simulated (s)':>13s} {'wall (s)':>9s} {'ratio':>8s} {'target':>7s}")
    for name, simulated, run, target in cases:
        wall = best_of(run)
        ratio = simulated / wall
        flag = "ok" if ratio >= target else "BELOW"
        print(f"{name:45s} {simulated:13.1f} {wall:9.3f} {ratio:8.1f} {target:6.0f}x {flag}")


if __name__ == "__main__":
    main()
