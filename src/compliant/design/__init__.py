"""Controller synthesis of seed 001: eigenstructure assignment, robustness test, LTR observer."""

from compliant.design.impedance_design import (
    ImpedanceDesign,
    design_impedance_controller,
    force_free_inertia,
)
from compliant.design.ltr import (
    LTRObserver,
    TransmissionZeros,
    design_ltr_observer,
    loop_transfer_function,
    transmission_zeros,
)
from compliant.design.robustness import (
    BendingModeBound,
    RobustnessCheck,
    check_robustness,
    return_difference_singular_values,
)

__all__ = [
    "BendingModeBound",
    "ImpedanceDesign",
    "LTRObserver",
    "RobustnessCheck",
    "TransmissionZeros",
    "check_robustness",
    "design_impedance_controller",
    "design_ltr_observer",
    "force_free_inertia",
    "loop_transfer_function",
    "return_difference_singular_values",
    "transmission_zeros",
]
