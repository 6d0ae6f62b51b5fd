"""Design and verification of interaction controllers for robot manipulators.

Seed 001 (Kazerooni): target impedances, linearized manipulators, impedance control by
eigenstructure assignment, the stability-robustness test and loop transfer recovery.
Seed 000: elastic-joint robots, the bilateral force-amplification two-port, performance
indices and exact and μ-based complementary-stability margins.
"""

from compliant import errors
from compliant.design import (
    BendingModeBound,
    ImpedanceDesign,
    LTRObserver,
    RobustnessCheck,
    TransmissionZeros,
    design_impedance_controller,
    design_ltr_observer,
    force_free_inertia,
    transmission_zeros,
)
from compliant.environment import LinearEnvironment, ideal_contact_eigenvalues, satisfies_theorem_2
from compliant.impedance import TargetImpedance
from compliant.plant import ManipulatorModel
from compliant.response import FrequencyResponse
from compliant.robots import ElasticJointRobot
from compliant.robust import RobustStabilityMargin, complementary_stability, robust_stability_margin
from compliant.twoport import TwoPort
from compliant.uncertainty import UncertainImpedance

__version__ = "0.1.0"

__all__ = [
    "BendingModeBound",
    "ElasticJointRobot",
    "FrequencyResponse",
    "ImpedanceDesign",
    "LTRObserver",
    "LinearEnvironment",
    "ManipulatorModel",
    "RobustStabilityMargin",
    "RobustnessCheck",
    "TargetImpedance",
    "TransmissionZeros",
    "TwoPort",
    "UncertainImpedance",
    "__version__",
    "complementary_stability",
    "design_impedance_controller",
    "design_ltr_observer",
    "errors",
    "force_free_inertia",
    "ideal_contact_eigenvalues",
    "robust_stability_margin",
    "satisfies_theorem_2",
    "transmission_zeros",
]
