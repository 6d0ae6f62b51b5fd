"""Random regulator grids of the study's structures on the KUKA LWR 4+, the boxes and the
analysis grid: shared by the tests of the compiled searches."""

import numpy as np

from compliant.controllers import PI, Admittance, LeadLag
from compliant.robust.problem import analysis_grid, extended_grid
from compliant.uncertainty import UncertainImpedance

HUMAN = UncertainImpedance.human()
WALL = UncertainImpedance.stiff_environment()
#: The seed's 200 frequencies, extended as the margin extends them.
GRID = extended_grid(analysis_grid(np.logspace(-2, 2, 200)))
CAP = min(HUMAN.mass_limit, WALL.mass_limit)


def random_regulator(structure: str, n: int, seed: int):
    """n regulators of the structure, log-uniform over the study's ranges."""
    rng = np.random.default_rng(seed)
    if structure == "admittance":
        return Admittance(
            gain=10 ** rng.uniform(-3, np.log10(0.3), n),
            time_constant=10 ** rng.uniform(np.log10(0.002), np.log10(0.2), n),
        )
    if structure == "pi":
        return PI(kp=10 ** rng.uniform(-4, -1, n), ki=10 ** rng.uniform(-3, 1, n))
    return LeadLag(
        gain=10 ** rng.uniform(-3, np.log10(0.3), n),
        zero=10 ** rng.uniform(-1, 2.3, n),
        pole=10 ** rng.uniform(-1, 2.3, n),
    )
