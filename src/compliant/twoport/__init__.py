"""Bilateral two-port of an elastic-joint robot and its performance indices (seed 000)."""

from compliant.twoport.indices import (
    DEFAULT_OMEGA,
    amplification_cost,
    amplification_factor,
    global_cost,
    impedance_response,
    itae,
    normalize_costs,
    step_itae,
    transmitted_impedance,
    transmitted_impedance_max,
    transmitted_impedance_min,
    transparency_cost,
    z_width,
)
from compliant.twoport.model import (
    AXES,
    AxisFactors,
    AxisTwoPort,
    OuterLoop,
    ReducedModel,
    TwoPort,
    TwoPortBasis,
)

__all__ = [
    "AXES",
    "DEFAULT_OMEGA",
    "AxisFactors",
    "AxisTwoPort",
    "OuterLoop",
    "ReducedModel",
    "TwoPort",
    "TwoPortBasis",
    "amplification_cost",
    "amplification_factor",
    "global_cost",
    "impedance_response",
    "itae",
    "normalize_costs",
    "step_itae",
    "transmitted_impedance",
    "transmitted_impedance_max",
    "transmitted_impedance_min",
    "transparency_cost",
    "z_width",
]
