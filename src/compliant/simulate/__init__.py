"""Time-domain interaction simulation: the controlled robot touching its surroundings.

A continuous plant, discrete controllers at their own sampling periods (zero-order hold,
computation delay, sensor filters), unilateral penalty contacts with located onsets and
releases, and an operator's hand (:mod:`~compliant.simulate.integrator`,
:mod:`~compliant.simulate.contacts`, :mod:`~compliant.simulate.operator`). Scenarios:

* seed 000, §2.6.2 — the KUKA LWR 4+ bilateral admittance loop with nonlinear elastic-joint
  dynamics (:mod:`~compliant.simulate.bilateral`, :mod:`~compliant.simulate.elastic_joint`):
  the impact tests of Fig. 2.15 and the pull-off of Fig. 2.16
  (:mod:`~compliant.simulate.impacts`);
* seed 000, §2.5.2 — a Monte Carlo of the impact runs over the operator and environment
  boxes against the robust-stability certificate (:mod:`~compliant.simulate.montecarlo`);
* seed 001, §6.3 — the tethered underwater vehicle under impedance control and under an
  integrating LQG/LTR positioning controller (:mod:`~compliant.simulate.vehicle`);
* seed 001, §6.4 — the one-axis table driven against a wall (:mod:`~compliant.simulate.table`).

Results are :class:`xarray.Dataset` time series with units (:mod:`~compliant.simulate.results`);
:mod:`~compliant.simulate.plotting` draws them and :func:`write_simulation_report` writes every
figure and a summary. ``docs/simulate.md`` states the method, the parameters and the outcomes.
"""

from compliant.simulate.bilateral import (
    AdmittanceLoop,
    BilateralRun,
    PrescribedForces,
    SafetyLimits,
    Surface,
    simulate_bilateral,
)
from compliant.simulate.contacts import ContactLaw, HuntCrossley, KelvinVoigt, contact_force
from compliant.simulate.discrete import DelayLine, DiscreteSystem, zero_order_hold
from compliant.simulate.elastic_joint import ElasticJointDynamics, JointOptions
from compliant.simulate.friction import Friction
from compliant.simulate.impacts import (
    GAINS,
    SEED_STATEMENTS,
    SURFACES,
    ImpactOutcome,
    ImpactStudy,
    PhaseMetrics,
    PullOff,
    best_per_surface,
    classify,
    firm_operator,
    hand_ablation,
    impact_study,
    impact_test,
    kuka_drive_friction,
    pull_off,
    pull_off_ablation,
)
from compliant.simulate.integrator import (
    EventRecord,
    HybridSystem,
    IntegratorSettings,
    Propagator,
    Trajectory,
    integrate,
)
from compliant.simulate.metrics import (
    EnvelopeFit,
    LimitCycle,
    envelope_fit,
    envelope_growth_rate,
    limit_cycle,
    residual_amplitude,
    settling_time,
)
from compliant.simulate.montecarlo import MonteCarloResult, MonteCarloRun, monte_carlo
from compliant.simulate.operator import Operator
from compliant.simulate.report import impact_table, write_simulation_report
from compliant.simulate.results import time_series
from compliant.simulate.signals import Profile
from compliant.simulate.table import (
    OneAxisTable,
    TableRun,
    WallScenario,
    contact_stability_bands,
    design_table_impedance,
    simulate_table,
    simulated_stability_limit,
    table_contact_radius,
    wall_scenario,
)
from compliant.simulate.vehicle import (
    CableTensionScenario,
    PositioningScenario,
    TensionRegion,
    TetheredVehicle,
    VehicleImpedanceController,
    VehiclePositioningController,
    VehicleRun,
    cable_tension_scenario,
    design_vehicle_impedance,
    design_vehicle_positioning,
    limit_cycle_ablation,
    positioning_scenario,
    sampled_contact_eigenvalue,
    simulate_tethered_vehicle,
)

__all__ = [
    "GAINS",
    "SEED_STATEMENTS",
    "SURFACES",
    "AdmittanceLoop",
    "BilateralRun",
    "CableTensionScenario",
    "ContactLaw",
    "DelayLine",
    "DiscreteSystem",
    "ElasticJointDynamics",
    "EnvelopeFit",
    "EventRecord",
    "Friction",
    "HuntCrossley",
    "HybridSystem",
    "ImpactOutcome",
    "ImpactStudy",
    "IntegratorSettings",
    "JointOptions",
    "KelvinVoigt",
    "LimitCycle",
    "MonteCarloResult",
    "MonteCarloRun",
    "OneAxisTable",
    "Operator",
    "PhaseMetrics",
    "PositioningScenario",
    "PrescribedForces",
    "Profile",
    "Propagator",
    "PullOff",
    "SafetyLimits",
    "Surface",
    "TableRun",
    "TensionRegion",
    "TetheredVehicle",
    "Trajectory",
    "VehicleImpedanceController",
    "VehiclePositioningController",
    "VehicleRun",
    "WallScenario",
    "best_per_surface",
    "cable_tension_scenario",
    "classify",
    "contact_force",
    "contact_stability_bands",
    "design_table_impedance",
    "design_vehicle_impedance",
    "design_vehicle_positioning",
    "envelope_fit",
    "envelope_growth_rate",
    "firm_operator",
    "hand_ablation",
    "impact_study",
    "impact_table",
    "impact_test",
    "integrate",
    "kuka_drive_friction",
    "limit_cycle",
    "limit_cycle_ablation",
    "monte_carlo",
    "positioning_scenario",
    "pull_off",
    "pull_off_ablation",
    "residual_amplitude",
    "sampled_contact_eigenvalue",
    "settling_time",
    "simulate_bilateral",
    "simulate_table",
    "simulate_tethered_vehicle",
    "simulated_stability_limit",
    "table_contact_radius",
    "time_series",
    "wall_scenario",
    "write_simulation_report",
    "zero_order_hold",
]
