"""Design and verification of interaction controllers for robot manipulators.

Seed 001 (Kazerooni): target impedances, linearized manipulators, impedance control by
eigenstructure assignment, the stability-robustness test and loop transfer recovery.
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

__version__ = "0.1.0"

__all__ = [
    "BendingModeBound",
    "ImpedanceDesign",
    "LTRObserver",
    "LinearEnvironment",
    "ManipulatorModel",
    "RobustnessCheck",
    "TargetImpedance",
    "TransmissionZeros",
    "__version__",
    "design_impedance_controller",
    "design_ltr_observer",
    "errors",
    "force_free_inertia",
    "ideal_contact_eigenvalues",
    "satisfies_theorem_2",
    "transmission_zeros",
]
