"""Real-time ratios of the time-domain simulations (simulated time / wall-clock time).

Targets: the KUKA LWR 4+ impact run (3 s simulated, 1 kHz loop, 2 steps per sample) at least
50 times faster than real time; the seed-001 scenarios (tethered vehicle, one-axis table) at
least 100 times. Each simulation is timed on its own (the controller designs are made
beforehand and not counted), best of ``REPEAT`` runs; the machine's load average is printed
with the ratios, since other work on the machine slows every run.

Then the accuracy of the impact run's Jacobian refresh (every
:data:`~compliant.simulate.impacts.RELINEARIZE_SAMPLES` samples) against refreshing every
sample and against halving the step, and the wall-clock time of a Monte Carlo of 1,000 KUKA
impact runs (:func:`~compliant.simulate.montecarlo.monte_carlo`, 1,000 uniform samples of
the boxes at β_o/c_v = 0.017, vertices left out; target: under 5 minutes on 2 workers).

Run: ``.venv/bin/python bench/bench_simulate.py`` (or ``make bench``).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable

import numpy as np

from compliant.robots import KUKA_LWR4_POSES, kuka_lwr4
from compliant.simulate import (
    SURFACES,
    AdmittanceLoop,
    Profile,
    Surface,
    TetheredVehicle,
    design_table_impedance,
    design_vehicle_impedance,
    design_vehicle_positioning,
    firm_operator,
    impact_test,
    simulate_bilateral,
    simulate_table,
    simulate_tethered_vehicle,
)
from compliant.simulate.impacts import GAP, RELINEARIZE_SAMPLES, TIME_CONSTANT
from compliant.simulate.montecarlo import monte_carlo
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
            (f"KUKA impact, 0.017 on {surface}", 3.0, lambda s=surface: impact_test(0.017, s), 50.0)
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
    refresh_accuracy()
    monte_carlo_time()


def refresh_accuracy() -> None:
    """Largest contact-force change of the impact runs when the Jacobian is refreshed every
    sample, and when the step is halved, relative to the peak contact force."""
    robot = kuka_lwr4()
    q0 = KUKA_LWR4_POSES["stiff"]
    tool = robot.frame_position(q0, robot.frames.end_effector)
    print(f"Jacobian refresh every {RELINEARIZE_SAMPLES} samples, max |dF_c| / peak F_c:")
    for gain, surface in ((0.017, "rubber"), (0.0115, "aluminium"), (0.017, "spring")):
        base = impact_test(gain, surface).data.contact_force.values
        every = simulate_bilateral(
            robot,
            q0,
            AdmittanceLoop.amplification(gain, TIME_CONSTANT),
            duration=3.0,
            operator=firm_operator(),
            surface=Surface(law=SURFACES[surface][0], height=float(tool[2]) - GAP),
            substeps=2,
            relinearize_every=2,
        ).data.contact_force.values
        halved = impact_test(gain, surface, substeps=4).data.contact_force.values
        peak = np.abs(base).max()
        d_every, d_halved = (np.abs(other - base).max() / peak for other in (every, halved))
        print(
            f"  {gain:g} on {surface:9s}: refresh every sample {d_every:.2e}, "
            f"halved step {d_halved:.2e}"
        )


def monte_carlo_time() -> None:
    """Wall-clock time of 1,000 KUKA impact runs of the Monte Carlo (s)."""
    t0 = time.perf_counter()
    result = monte_carlo(0.017, 1000, vertices=False, workers=2)
    wall = time.perf_counter() - t0
    flag = "ok" if wall < 300.0 else "ABOVE"
    print(f"Monte Carlo, 1000 KUKA impact runs on 2 workers: {wall:.1f} s (target 300 s) {flag}")
    print(result.summary())


if __name__ == "__main__":
    main()
