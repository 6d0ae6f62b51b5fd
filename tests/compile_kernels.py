"""Compile (or load from numba's cache) the compiled kernels the tests use, in one process.

Run by ``tests/conftest.py`` at the start of a session, beside the first tests: from a cold
cache the simulation loop takes minutes to compile, and tests that start processes of their
own would each compile it again before the cache is written.
"""

import numpy as np

from compliant.robots import kuka_lwr4
from compliant.simulate import JointOptions, chain, impact_test
from compliant.simulate.elastic_joint import ElasticJointDynamics

if __name__ == "__main__":
    impact_test(0.017, "rubber", duration=0.05)
    dyn = ElasticJointDynamics(kuka_lwr4(), JointOptions(), hand_mass=3.0)
    rot, trans, axis, mass, com, inertia, gravity = chain.SerialChain.from_model(dyn.model).arrays()
    q, v = np.zeros(7), np.zeros(7)
    R, p, z = chain.kinematics(rot, trans, axis, q)
    chain.mass_matrix(R, p, z, mass, com, inertia)
    chain.rnea(R, p, z, mass, com, inertia, -gravity, v, np.zeros(7))
    chain.forward_dynamics(R, p, z, mass, com, inertia, gravity, v, np.zeros(7))
