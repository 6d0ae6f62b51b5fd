"""The operator: a mass–spring–damper hand holding the handle, inside the human box (§2.5.2).

With the hand's mass m rigidly attached to the handle, its damping c and stiffness k to the
operator's posture (the handle's position p₀ when the grasp starts) and the operator's own
force F*(t), the force the operator applies to the robot is

    F_o = F*(t) − m a_o − c v_o − k (p_o − p₀),

i.e. F_o = F* − Z_o V_o with Z_o = m s + c + k/s, the impedance of the seed's human box
(eqs. 2.6–2.8, read as force over velocity: docs/sources.md). The same impedance acts along x, y and
z (a hand grasps in every direction). The hand's weight is carried by the operator, not by
the robot.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from compliant.errors import InputTypeError, ParameterError
from compliant.simulate.signals import Profile
from compliant.uncertainty import UncertainImpedance

__all__ = ["Operator"]


@dataclass(frozen=True, kw_only=True)
class Operator:
    """An operator's hand on the handle and the force profile it produces.

    Parameters
    ----------
    mass : float
        m (kg), inside the box's mass range.
    damping : float
        c (N·s/m), inside the box's damping range.
    stiffness : float
        k (N/m), inside the box's stiffness range.
    force : Profile
        F*(t), the operator's own force on the handle in world axes (N), three channels.
    box : UncertainImpedance, optional
        The admissible operators; the human of §2.5.2 (m ∈ [0.1, 4.1] kg,
        c ∈ [0.01, 41] N·s/m, k ∈ [1, 401] N/m) by default.

    Raises
    ------
    ParameterError
        If a parameter lies outside the box.
    InputTypeError
        If ``force`` is not a three-channel :class:`~compliant.simulate.signals.Profile` or
        ``box`` is not an :class:`~compliant.uncertainty.UncertainImpedance`.

    Examples
    --------
    >>> push = Profile(times=[0.0, 0.1], values=[[0, 0, 0], [0, 0, -20.0]], shape="smooth")
    >>> hand = Operator(mass=2.1, damping=20.5, stiffness=201.0, force=push)
    >>> z = hand.impedance(10.0)  # 20.5 + j (21 − 20.1)
    >>> round(z.real, 6), round(z.imag, 6)
    (20.5, 0.9)
    """

    mass: float
    damping: float
    stiffness: float
    force: Profile
    box: UncertainImpedance | None = None

    def __post_init__(self) -> None:
        box = UncertainImpedance.human() if self.box is None else self.box
        if not isinstance(box, UncertainImpedance):
            raise InputTypeError(f"box must be an UncertainImpedance, got {type(box).__name__}")
        object.__setattr__(self, "box", box)
        for name, key, unit in (
            ("mass", "m", "kg"),
            ("damping", "c", "N·s/m"),
            ("stiffness", "k", "N/m"),
        ):
            value = getattr(self, name)
            lo, hi = getattr(box, key)
            if not (isinstance(value, int | float) and np.isfinite(value) and lo <= value <= hi):
                raise ParameterError(
                    f"{name} must lie in the operator box [{lo:g}, {hi:g}] {unit}, got {value!r}"
                )
            object.__setattr__(self, name, float(value))
        if not isinstance(self.force, Profile) or self.force.values.shape[1:] != (3,):
            raise InputTypeError("force must be a Profile with three channels (N, world axes)")

    def impedance(self, omega: float) -> complex:
        """Z_o(jω) = m jω + c + k/(jω) (N·s/m) at ω > 0 (rad/s).

        Parameters
        ----------
        omega : float
            Frequency (rad/s), > 0.
        """
        if not omega > 0:
            raise ParameterError(f"omega must be positive (rad/s), got {omega!r}")
        s = 1j * omega
        return self.mass * s + self.damping + self.stiffness / s
