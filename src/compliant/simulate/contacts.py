"""Unilateral penalty contacts: a surface pushes and never pulls, a cable pulls and never pushes.

A contact law maps the penetration δ (for a cable: the stretch beyond its slack length) and
its rate δ̇ to the magnitude F ≥ 0 of the force it transmits:

* Kelvin–Voigt, F = k δ + c δ̇: a spring and a damper in parallel. The damper makes F jump to
  c δ̇ at impact and would pull while the bodies separate, so F is cut off at 0: the contact
  releases when k δ + c δ̇ reaches 0, before δ does.
* Hunt–Crossley (1975), F = k δⁿ + λ δⁿ δ̇ = δⁿ (k + λ δ̇): the damping grows with the
  penetration, so F is continuous at impact and release (n = 3/2 for a Hertzian contact,
  n = 1 for a linear surface). It releases when δ̇ reaches −k/λ.

While a contact is active the simulator applies the law *unclipped* (smooth, with its exact
derivatives) and the cut-off is an event: each law has a continuous activation a(δ, δ̇) that
is positive exactly where the clipped force is positive, and the integrator locates its zero
crossings (:mod:`compliant.simulate.integrator`).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from compliant.errors import ParameterError

__all__ = ["ContactLaw", "HuntCrossley", "KelvinVoigt", "contact_force"]


def _nonnegative(name: str, value: float, unit: str, *, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise ParameterError(f"{name} must be a number ({unit}), got {value!r}")
    v = float(value)
    if not np.isfinite(v) or v < 0 or (positive and v == 0):
        bound = "positive" if positive else "non-negative"
        raise ParameterError(f"{name} must be {bound} and finite ({unit}), got {value!r}")
    return v


class ContactLaw(ABC):
    """A penalty law F(δ, δ̇) ≥ 0 of a unilateral contact."""

    stiffness: float

    @abstractmethod
    def force(self, delta: ArrayLike, rate: ArrayLike) -> tuple[NDArray, NDArray, NDArray]:
        """The unclipped law and its partial derivatives at (δ, δ̇).

        Parameters
        ----------
        delta : array_like
            Penetration (or stretch) δ (m).
        rate : array_like
            δ̇ (m/s).

        Returns
        -------
        F, dF_ddelta, dF_drate : ndarray or float
            F (N), ∂F/∂δ (N/m) and ∂F/∂δ̇ (N·s/m), broadcast together (floats for float
            inputs: the simulators call the law once per step with scalars).
        """

    @abstractmethod
    def activation(self, delta: ArrayLike, rate: ArrayLike) -> NDArray:
        """Continuous in (δ, δ̇) and positive exactly where the clipped force is positive.

        Parameters
        ----------
        delta : array_like
            Penetration (or stretch) δ (m).
        rate : array_like
            δ̇ (m/s).

        Returns
        -------
        ndarray or float
            δ, or the (unclipped) force divided by the stiffness where that is smaller (a
            float for float inputs).
        """


@dataclass(frozen=True, kw_only=True)
class KelvinVoigt(ContactLaw):
    """Spring and damper in parallel, F = max(0, k δ + c δ̇) for δ > 0.

    Parameters
    ----------
    stiffness : float
        k (N/m), > 0.
    damping : float
        c (N·s/m), ≥ 0.

    Raises
    ------
    ParameterError
        If k ≤ 0, c < 0 or either is not finite.

    Examples
    --------
    >>> law = KelvinVoigt(stiffness=1e4, damping=10.0)
    >>> [float(v) for v in law.force(1e-3, 0.1)]
    [11.0, 10000.0, 10.0]
    >>> float(contact_force(law, 1e-3, -2.0))  # separating fast: the damper would pull
    0.0
    """

    stiffness: float
    damping: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "stiffness", _nonnegative("stiffness", self.stiffness, "N/m", positive=True)
        )
        object.__setattr__(self, "damping", _nonnegative("damping", self.damping, "N·s/m"))

    def force(self, delta: ArrayLike, rate: ArrayLike) -> tuple[NDArray, NDArray, NDArray]:
        if type(delta) is float and type(rate) is float:
            return self.stiffness * delta + self.damping * rate, self.stiffness, self.damping
        d, r = np.broadcast_arrays(np.asarray(delta, float), np.asarray(rate, float))
        return (
            self.stiffness * d + self.damping * r,
            np.full(d.shape, self.stiffness),
            np.full(d.shape, self.damping),
        )

    def activation(self, delta: ArrayLike, rate: ArrayLike) -> NDArray:
        if type(delta) is float and type(rate) is float:
            return delta + (self.damping / self.stiffness) * min(rate, 0.0)
        d, r = np.asarray(delta, float), np.asarray(rate, float)
        return d + (self.damping / self.stiffness) * np.minimum(r, 0.0)


@dataclass(frozen=True, kw_only=True)
class HuntCrossley(ContactLaw):
    """Hunt–Crossley law F = max(0, δ)ⁿ (k + λ δ̇), released when k + λ δ̇ ≤ 0.

    Parameters
    ----------
    stiffness : float
        k (N/mⁿ), > 0.
    damping : float
        λ (N·s/mⁿ⁺¹), ≥ 0.
    exponent : float
        n (dimensionless), ≥ 1 (3/2 for a Hertzian contact; 1 for a linear surface whose
        stiffness k is then in N/m).

    Raises
    ------
    ParameterError
        If a parameter is out of range or not finite.

    Examples
    --------
    >>> law = HuntCrossley(stiffness=1e6, damping=1e5, exponent=1.0)
    >>> float(law.force(1e-4, 0.5)[0])  # 1e-4 (1e6 + 1e5 * 0.5)
    105.0
    """

    stiffness: float
    damping: float = 0.0
    exponent: float = 1.5

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "stiffness", _nonnegative("stiffness", self.stiffness, "N/m^n", positive=True)
        )
        object.__setattr__(self, "damping", _nonnegative("damping", self.damping, "N·s/m^(n+1)"))
        n = _nonnegative("exponent", self.exponent, "dimensionless", positive=True)
        if n < 1:
            raise ParameterError(
                f"exponent must be >= 1 (the law's derivative must stay finite at δ = 0), got "
                f"{self.exponent!r}"
            )
        object.__setattr__(self, "exponent", n)

    def force(self, delta: ArrayLike, rate: ArrayLike) -> tuple[NDArray, NDArray, NDArray]:
        n = self.exponent
        if type(delta) is float and type(rate) is float:
            dp = max(delta, 0.0)
            factor = self.stiffness + self.damping * rate
            slope = n * dp ** (n - 1.0) if n > 1 else float(delta > 0)
            return dp**n * factor, slope * factor, dp**n * self.damping
        d, r = np.broadcast_arrays(np.asarray(delta, float), np.asarray(rate, float))
        dp = np.maximum(d, 0.0)
        power = dp**n
        slope = n * dp ** (n - 1.0) if n > 1 else np.where(d > 0, 1.0, 0.0)
        factor = self.stiffness + self.damping * r
        return power * factor, slope * factor, power * self.damping

    def activation(self, delta: ArrayLike, rate: ArrayLike) -> NDArray:
        ratio = self.damping / self.stiffness
        if type(delta) is float and type(rate) is float:
            return min(delta, max(delta, 0.0) ** self.exponent * (1.0 + ratio * rate))
        d, r = np.asarray(delta, float), np.asarray(rate, float)
        dp = np.maximum(d, 0.0)
        return np.minimum(d, dp**self.exponent * (1.0 + ratio * r))


def contact_force(law: ContactLaw, delta: ArrayLike, rate: ArrayLike) -> NDArray:
    """The clipped force: F(δ, δ̇) where the activation is positive, else 0 (N).

    Parameters
    ----------
    law : ContactLaw
        The penalty law.
    delta : array_like
        Penetration (or stretch) δ (m).
    rate : array_like
        δ̇ (m/s).

    Returns
    -------
    ndarray or float
        F ≥ 0 (N), a float for float inputs.
    """
    if type(delta) is float and type(rate) is float:
        return max(law.force(delta, rate)[0], 0.0) if law.activation(delta, rate) > 0 else 0.0
    F = law.force(delta, rate)[0]
    return np.where(law.activation(delta, rate) > 0, np.maximum(F, 0.0), 0.0)
