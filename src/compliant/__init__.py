"""Design and verification of interaction controllers for robot manipulators.

Seed 001 (Kazerooni): target impedances, linearized manipulators, impedance control by
eigenstructure assignment, the stability-robustness test and loop transfer recovery.
Seed 000: elastic-joint robots, the bilateral force-amplification two-port, performance
indices and exact and μ-based complementary-stability margins.

The names below are loaded on first use (``compliant.TwoPort`` imports the two-port
modules, and python-control and pinocchio with them), so ``import compliant`` stays cheap.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from compliant import errors

__version__ = "0.1.0"

#: Public name -> module that defines it.
_EXPORTS: dict[str, str] = {
    "BendingModeBound": "compliant.design",
    "ImpedanceDesign": "compliant.design",
    "LTRObserver": "compliant.design",
    "RobustnessCheck": "compliant.design",
    "TransmissionZeros": "compliant.design",
    "design_impedance_controller": "compliant.design",
    "design_ltr_observer": "compliant.design",
    "force_free_inertia": "compliant.design",
    "transmission_zeros": "compliant.design",
    "LinearEnvironment": "compliant.environment",
    "ideal_contact_eigenvalues": "compliant.environment",
    "satisfies_theorem_2": "compliant.environment",
    "TargetImpedance": "compliant.impedance",
    "ManipulatorModel": "compliant.plant",
    "FrequencyResponse": "compliant.response",
    "ElasticJointRobot": "compliant.robots",
    "RobustStabilityMargin": "compliant.robust",
    "complementary_stability": "compliant.robust",
    "robust_stability_margin": "compliant.robust",
    "TwoPort": "compliant.twoport",
    "UncertainImpedance": "compliant.uncertainty",
}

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


def __getattr__(name: str) -> Any:
    """Load a public name from its module on first access (PEP 562)."""
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'compliant' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})


if TYPE_CHECKING:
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
    from compliant.environment import (
        LinearEnvironment,
        ideal_contact_eigenvalues,
        satisfies_theorem_2,
    )
    from compliant.impedance import TargetImpedance
    from compliant.plant import ManipulatorModel
    from compliant.response import FrequencyResponse
    from compliant.robots import ElasticJointRobot
    from compliant.robust import (
        RobustStabilityMargin,
        complementary_stability,
        robust_stability_margin,
    )
    from compliant.twoport import TwoPort
    from compliant.uncertainty import UncertainImpedance
