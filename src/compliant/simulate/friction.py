"""Smooth joint and slide friction: Coulomb, viscous and an optional Stribeck peak.

τ_f(v) = [F_c + (F_s − F_c) exp(−(v/v_s)²)] tanh(v/v_ε) + b v

The tanh regularizes the sign of v over the velocity v_ε: below it the friction acts as a
steep viscous law of slope ≈ F_s/v_ε, a standard stand-in for sticking (the body creeps at
|v| ≪ v_ε instead of stopping). The slope is a stiff but smooth term that the exponential
integrator takes into its Jacobian; with it relinearized every step (``relinearize_every=1``)
v_ε can be small.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from compliant.errors import ParameterError, ShapeError

__all__ = ["Friction"]


def _vector(name: str, value: ArrayLike, unit: str, *, positive: bool = False) -> NDArray:
    v = np.atleast_1d(np.asarray(value, dtype=float))
    if v.ndim != 1:
        raise ShapeError(f"{name} must be a scalar or a 1-D array ({unit}), got shape {v.shape}")
    if not np.all(np.isfinite(v)) or np.any(v < 0) or (positive and np.any(v == 0)):
        bound = "positive" if positive else "non-negative"
        raise ParameterError(f"{name} must be finite and {bound} ({unit}), got {v.tolist()}")
    v.setflags(write=False)
    return v


@dataclass(frozen=True, kw_only=True)
class Friction:
    """Coulomb + viscous friction with an optional Stribeck peak, per coordinate.

    Parameters
    ----------
    coulomb : array_like
        Coulomb level F_c per coordinate (N·m for a joint, N for a slide), ≥ 0.
    viscous : array_like
        Viscous coefficient b (N·m·s/rad or N·s/m), ≥ 0.
    static : array_like, optional
        Breakaway (Stribeck peak) level F_s ≥ F_c; ``None`` for no Stribeck peak (F_s = F_c).
    stribeck_velocity : float
        v_s of the Stribeck decay (rad/s or m/s), > 0.
    smoothing_velocity : float
        v_ε of the tanh sign regularization (rad/s or m/s), > 0.

    Raises
    ------
    ParameterError
        If a level is negative or not finite, a velocity not positive, or F_s < F_c.
    ShapeError
        If the per-coordinate arrays do not broadcast together.

    Examples
    --------
    >>> f = Friction(coulomb=2.0, viscous=0.5)
    >>> [round(float(v), 4) for v in f.torque([0.0, 1.0])]
    [0.0, 2.5]
    """

    coulomb: NDArray
    viscous: NDArray
    static: NDArray | None = None
    stribeck_velocity: float = 0.01
    smoothing_velocity: float = 1e-3

    def __post_init__(self) -> None:
        coulomb = _vector("coulomb", self.coulomb, "N·m or N")
        viscous = _vector("viscous", self.viscous, "N·m·s/rad or N·s/m")
        static = coulomb if self.static is None else _vector("static", self.static, "N·m or N")
        try:
            shape = np.broadcast_shapes(coulomb.shape, viscous.shape, static.shape)
        except ValueError:
            raise ShapeError(
                f"coulomb {coulomb.shape}, viscous {viscous.shape} and static {static.shape} "
                "do not broadcast"
            ) from None
        if np.any(static < coulomb):
            raise ParameterError(
                f"static (breakaway) friction must be >= the Coulomb level, got static "
                f"{static.tolist()} and coulomb {coulomb.tolist()}"
            )
        for name, value in (
            ("stribeck_velocity", self.stribeck_velocity),
            ("smoothing_velocity", self.smoothing_velocity),
        ):
            if not (isinstance(value, int | float) and np.isfinite(value) and value > 0):
                raise ParameterError(f"{name} must be positive (rad/s or m/s), got {value!r}")
        for name, value in (("coulomb", coulomb), ("viscous", viscous), ("static", static)):
            full = np.broadcast_to(value, shape).copy()
            full.setflags(write=False)
            object.__setattr__(self, name, full)

    @property
    def size(self) -> int:
        """Number of coordinates the friction acts on (1 for scalar parameters)."""
        return self.coulomb.size

    def torque(self, velocity: ArrayLike) -> NDArray:
        """Friction τ_f(v) opposing the motion (N·m or N), shape of ``velocity``.

        Parameters
        ----------
        velocity : array_like
            v (rad/s or m/s), broadcast against the parameters.
        """
        return self.torque_and_slope(velocity)[0]

    def torque_and_slope(self, velocity: ArrayLike) -> tuple[NDArray, NDArray]:
        """τ_f(v) and dτ_f/dv (N·m·s/rad or N·s/m).

        Parameters
        ----------
        velocity : array_like
            v (rad/s or m/s), broadcast against the parameters (a float for a one-coordinate
            friction gives floats).
        """
        if type(velocity) is float and self.size == 1:
            return self._scalar(velocity)
        v = np.asarray(velocity, dtype=float)
        peak = np.exp(-((v / self.stribeck_velocity) ** 2))
        level = self.coulomb + (self.static - self.coulomb) * peak
        d_level = (self.static - self.coulomb) * peak * (-2.0 * v / self.stribeck_velocity**2)
        sign = np.tanh(v / self.smoothing_velocity)
        d_sign = (1.0 - sign**2) / self.smoothing_velocity
        return level * sign + self.viscous * v, d_level * sign + level * d_sign + self.viscous

    def _scalar(self, v: float) -> tuple[float, float]:
        """torque_and_slope for one coordinate and a float velocity (a hot path)."""
        fc, fs, b = float(self.coulomb[0]), float(self.static[0]), float(self.viscous[0])
        vs, ve = self.stribeck_velocity, self.smoothing_velocity
        peak = math.exp(-((v / vs) ** 2))
        level = fc + (fs - fc) * peak
        sign = math.tanh(v / ve)
        d_level = (fs - fc) * peak * (-2.0 * v / vs**2)
        return level * sign + b * v, d_level * sign + level * (1.0 - sign**2) / ve + b
