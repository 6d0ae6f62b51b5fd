"""Hybrid simulation loop: a continuous plant, a sampled controller and unilateral contacts.

The controller runs at t_k = k T. At each t_k it reads the plant state, updates its own
discrete states and returns the *held* values (zero-order hold) that the plant sees until
t_{k+1}. Between samples the plant ẋ = f(t, x, hold, active) is integrated on a uniform grid
of ``substeps`` steps of size h = T / substeps by the exponential Euler method with a frozen
Jacobian,

    x_{n+1} = x_n + P_h f(x_n, t_n + h/2),   P_h = ∫₀ʰ e^{sA} ds,

A = ∂f/∂x at the last relinearization point (the start of the sample, or of the sample's
remainder after a contact event). The step is exact for a linear time-invariant plant with
constant inputs, whatever the stiffness (a joint spring, an aluminium surface, a steel
cable: no step-size limit from stability, no numerical damping of their oscillations). For a
nonlinear plant it is a consistent W-method whose local error is (h²/2)(J(x_n) − A) f, small
because A is refreshed every sample; inputs that vary in time are taken at the step's
midpoint, which makes the step second order in them. Accuracy is not assumed: the scenario
tests halve h and compare the reported figures.

Each contact (or cable) has a continuous *activation* a_i(x) whose sign says whether it
transmits force (:mod:`compliant.simulate.contacts`). The mode (which contacts are active) is
frozen during a step. When a step ends with some a_i on the other side, the crossing time is
located by the Illinois variant of regula falsi on a_i(x_n + P_τ f_n), each trial an exact
propagation to τ; the step is cut at the first crossing (on its far side, so the new mode is
consistent with the state), the mode flipped, the plant relinearized and the remainder of the
sample integrated on a new uniform grid.

P_h is computed by scaling and squaring of the block exponential exp([[A, I], [0, 0]] h) in
its two N×N blocks (E_{2h} = E_h², P_{2h} = (I + E_h) P_h) after diagonal balancing, with a
Taylor series of the scaled matrix: two N×N products per squaring instead of one 2N×2N.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from compliant.errors import ParameterError, SimulationError

__all__ = [
    "EventRecord",
    "HybridSystem",
    "IntegratorSettings",
    "Propagator",
    "Trajectory",
    "integrate",
]

#: After scaling, ‖hA‖₁ ≤ THETA; the degree-12 Taylor series of φ₁ then truncates below
#: THETA¹³/14! ≈ 1.4e-15 relative.
THETA = 0.5
#: Taylor coefficients 1/(j + 1)! of φ₁(z) = (e^z − 1)/z, j = 0 … 12.
_TAYLOR = np.array([1.0 / math.factorial(j + 1) for j in range(13)])
#: Regula falsi trials per located event at most.
MAX_ITERATIONS = 60


class Propagator:
    """P_h = ∫₀ʰ e^{sA} ds of one frozen Jacobian, for the step sizes it is asked for.

    Parameters
    ----------
    A : ndarray, shape (N, N)
        Jacobian ∂f/∂x (1/s).
    scale : ndarray, shape (N,)
        Diagonal balancing D (A is propagated as D⁻¹ A D), from :func:`balancing`.
    """

    def __init__(self, A: NDArray, scale: NDArray) -> None:
        self._B = (A * scale[None, :]) / scale[:, None]
        self._scale = scale
        self._norm = float(np.abs(self._B).sum(axis=0).max())
        self._eye = np.eye(A.shape[0])
        self.evaluations = 0

    def __call__(self, h: float) -> NDArray:
        """P_h (s), shape (N, N), for a step h > 0 (s)."""
        self.evaluations += 1
        norm = self._norm * h
        s = max(0, math.ceil(math.log2(norm / THETA))) if norm > THETA else 0
        B = self._B * (h * 2.0**-s)
        powers = np.empty((4, *B.shape))
        powers[0] = self._eye
        powers[1] = B
        np.matmul(B, B, out=powers[2])
        np.matmul(powers[2], B, out=powers[3])
        B4 = powers[2] @ powers[2]
        # R = Σ_{j ≤ 12} B^j / (j + 1)! by Paterson–Stockmeyer: three blocks of B⁰…B³.
        flat = powers.reshape(4, -1)
        R = (_TAYLOR[8:12] @ flat).reshape(B.shape) + _TAYLOR[12] * B4
        R = (_TAYLOR[4:8] @ flat).reshape(B.shape) + B4 @ R
        R = (_TAYLOR[0:4] @ flat).reshape(B.shape) + B4 @ R
        E = self._eye + B @ R
        for _ in range(s):
            R = 0.5 * (R + E @ R)
            E = E @ E
        return (R / self._scale[None, :]) * self._scale[:, None] * h


def balancing(A: NDArray) -> NDArray:
    """Diagonal scaling D that balances A (LAPACK gebal without permutation), shape (N,)."""
    _, (scale, _) = scipy.linalg.matrix_balance(A, permute=False, separate=True)
    return np.asarray(scale, dtype=float)


class HybridSystem(Protocol):
    """A plant with unilateral contacts and its sampled controller, as :func:`integrate` uses it.

    ``hold`` is the vector of values the controller holds between samples; ``active`` the
    boolean mode of the contacts. The plant is free to ignore either.
    """

    @property
    def n_contacts(self) -> int:
        """Number of unilateral contacts (and cables)."""

    def sample(self, k: int, t: float, x: NDArray) -> NDArray:
        """Run the controller at sample k (time t, state x); return the new held values."""

    def derivative(self, t: float, x: NDArray, hold: NDArray, active: NDArray) -> NDArray:
        """ẋ = f(t, x, hold) with the contacts in ``active`` transmitting force."""

    def jacobian(self, t: float, x: NDArray, hold: NDArray, active: NDArray) -> NDArray:
        """A = ∂f/∂x at (t, x) for the held values ``hold`` and contacts ``active`` (terms
        that are small and slowly varying may be left out)."""

    def activations(self, t: float, x: NDArray, hold: NDArray) -> NDArray:
        """Activation a_i(x) of each contact, shape (n_contacts,); active where > 0.

        ``hold`` is the controller's held output (a contact law may depend on it).
        """

    def stop_reason(self, t: float, x: NDArray) -> str:
        """A non-empty reason to end the run early (a safety limit at state ``x``), else ""."""


@dataclass(frozen=True, kw_only=True)
class IntegratorSettings:
    """Step and event settings of :func:`integrate`.

    Parameters
    ----------
    sample_time : float
        Controller period T (s), > 0.
    substeps : int
        Integration steps per sample (h = T / substeps), ≥ 1.
    relinearize_every : int
        Steps between Jacobian updates, ≥ 1; ``substeps`` (the default when 0) relinearizes
        once per sample. Contact events always relinearize.
    event_tolerance : float
        Width of the final bracket of a located contact event, relative to h, in (0, 0.1).
    max_events_per_sample : int
        More contact events than this within one sample raise
        :class:`~compliant.errors.SimulationError` (chattering), ≥ 1.

    Raises
    ------
    ParameterError
        If a setting is out of its range.
    """

    sample_time: float
    substeps: int = 4
    relinearize_every: int = 0
    event_tolerance: float = 1e-4
    max_events_per_sample: int = 64

    def __post_init__(self) -> None:
        if not (
            isinstance(self.sample_time, int | float)
            and not isinstance(self.sample_time, bool)
            and np.isfinite(self.sample_time)
            and self.sample_time > 0
        ):
            raise ParameterError(
                f"sample_time must be a finite positive time (s), got {self.sample_time!r}"
            )
        for name, low in (("substeps", 1), ("relinearize_every", 0), ("max_events_per_sample", 1)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise ParameterError(f"{name} must be an integer >= {low}, got {value!r}")
        if not 0 < self.event_tolerance < 0.1:
            raise ParameterError(
                f"event_tolerance must lie in (0, 0.1) (fraction of a step), got "
                f"{self.event_tolerance!r}"
            )
        if self.relinearize_every == 0:
            object.__setattr__(self, "relinearize_every", self.substeps)

    @property
    def step(self) -> float:
        """h = T / substeps (s)."""
        return self.sample_time / self.substeps


@dataclass(frozen=True)
class EventRecord:
    """A located contact switch.

    Attributes
    ----------
    time : float
        Time of the switch (s).
    contact : int
        Index of the contact.
    onset : bool
        True when the contact started to transmit force, False at release.
    """

    time: float
    contact: int
    onset: bool


@dataclass(frozen=True, kw_only=True)
class Trajectory:
    """Samples of a run of :func:`integrate`.

    Attributes
    ----------
    time : ndarray, shape (n_samples,)
        Sample times t_k = k T (s), up to the end or the early stop.
    state : ndarray, shape (n_samples, N)
        Plant state at t_k.
    hold : ndarray, shape (n_samples, n_hold)
        Held controller values applied on [t_k, t_{k+1}).
    active : ndarray of bool, shape (n_samples, n_contacts)
        Contact mode at t_k.
    events : tuple of EventRecord
        Every located contact switch.
    stop_reason : str
        Why the run ended before its duration ("" if it did not).
    propagators : int
        Number of P_h evaluations (the dominant cost).
    derivatives : int
        Number of f evaluations.
    """

    time: NDArray
    state: NDArray
    hold: NDArray
    active: NDArray
    events: tuple[EventRecord, ...]
    stop_reason: str
    propagators: int
    derivatives: int


def _locate(
    system: HybridSystem,
    propagator: Propagator,
    t: float,
    x: NDArray,
    f: NDArray,
    hold: NDArray,
    h: float,
    a0: NDArray,
    x1: NDArray,
    a1: NDArray,
    flipped: NDArray,
    tolerance: float,
) -> tuple[float, NDArray]:
    """Earliest crossing of the flipped activations in (0, h]: (τ, x(τ)) on its far side.

    Illinois regula falsi on a_i(x + P_τ f) for each flipped contact i, bracketed by [0, h] or
    by the earliest crossing found so far; at most :data:`MAX_ITERATIONS` trials each.
    """
    best_tau, best_x = h, x1
    for i in np.flatnonzero(flipped):
        lo, hi, g_lo, g_hi, x_hi = 0.0, best_tau, float(a0[i]), float(a1[i]), best_x
        if hi < h:  # bracketed by an earlier crossing: contact i must cross before it
            g_hi = float(system.activations(t + hi, x_hi, hold)[i])
        if (g_hi > 0) == (g_lo > 0):
            continue
        side = 0
        for _ in range(MAX_ITERATIONS):
            if hi - lo <= tolerance * h:
                break
            tau = (lo * g_hi - hi * g_lo) / (g_hi - g_lo)
            tau = min(max(tau, lo + 0.01 * (hi - lo)), hi - 0.01 * (hi - lo))
            x_tau = x + propagator(tau) @ f
            g = float(system.activations(t + tau, x_tau, hold)[i])
            if (g > 0) == (g_lo > 0):
                lo, g_lo = tau, g
                if side == -1:
                    g_hi *= 0.5
                side = -1
            else:
                hi, g_hi, x_hi = tau, g, x_tau
                if side == 1:
                    g_lo *= 0.5
                side = 1
        best_tau, best_x = hi, x_hi
    return best_tau, best_x


def integrate(
    system: HybridSystem,
    x0: NDArray,
    duration: float,
    settings: IntegratorSettings,
) -> Trajectory:
    """Simulate ``system`` from ``x0`` for ``duration`` seconds (see the module docstring).

    Parameters
    ----------
    system : HybridSystem
        Plant, contacts and controller; its controller state is advanced in place.
    x0 : ndarray, shape (N,)
        Initial plant state.
    duration : float
        Simulated time (s), > 0; rounded to a whole number of samples (at least one).
    settings : IntegratorSettings
        Sample time, steps and event settings.

    Returns
    -------
    Trajectory
        The state and held values at every sample, the located events and the cost counters.

    Raises
    ------
    ParameterError
        If ``duration`` is not positive.
    SimulationError
        If the state becomes non-finite, or a contact switches more than
        ``settings.max_events_per_sample`` times within one sample.
    """
    if not (isinstance(duration, int | float) and np.isfinite(duration) and duration > 0):
        raise ParameterError(f"duration must be positive (s), got {duration!r}")
    T, h0 = settings.sample_time, settings.step
    n_samples = max(1, round(duration / T))
    x = np.array(x0, dtype=float)
    times, states, holds, modes = [], [], [], []
    events: list[EventRecord] = []
    hold = np.asarray(system.sample(0, 0.0, x), dtype=float)
    active = system.activations(0.0, x, hold) > 0
    scale = balancing(system.jacobian(0.0, x, hold, active))
    used_propagators, derivatives, stop = 0, 0, ""
    propagator: Propagator | None = None
    since, P, P_step = settings.relinearize_every, np.empty(0), 0.0

    def record(time: float) -> None:
        times.append(time)
        states.append(x.copy())
        holds.append(hold.copy())
        modes.append(active.copy())

    for k in range(n_samples):
        t = k * T
        if k:
            hold = np.asarray(system.sample(k, t, x), dtype=float)
        record(t)
        stop = system.stop_reason(t, x)
        if stop:
            break
        t_end, remaining_steps, h, events_here = t + T, settings.substeps, h0, 0
        while remaining_steps > 0:
            if since >= settings.relinearize_every or propagator is None:
                if propagator is not None:
                    used_propagators += propagator.evaluations
                propagator = Propagator(system.jacobian(t, x, hold, active), scale)
                since, P_step = 0, 0.0
            if h != P_step:
                P, P_step = propagator(h), h
            f = system.derivative(t + 0.5 * h, x, hold, active)
            derivatives += 1
            x1 = x + P @ f
            a1 = system.activations(t + h, x1, hold)
            flipped = (a1 > 0) != active
            tau = h
            if flipped.any():
                a0 = system.activations(t, x, hold)
                tau, x1 = _locate(
                    system,
                    propagator,
                    t,
                    x,
                    f,
                    hold,
                    h,
                    a0,
                    x1,
                    a1,
                    flipped,
                    settings.event_tolerance,
                )
                new_active = system.activations(t + tau, x1, hold) > 0
                changed = np.flatnonzero(new_active != active)
                events.extend(EventRecord(t + tau, int(i), bool(new_active[i])) for i in changed)
                events_here += 1
                if events_here > settings.max_events_per_sample:
                    raise SimulationError(
                        f"contact {int(changed[0]) if changed.size else int(flipped.argmax())} "
                        f"switched more than {settings.max_events_per_sample} times in the "
                        f"sample starting at t = {k * T:.6g} s (chattering): add contact "
                        "damping or shorten the step"
                    )
                active, since = new_active, settings.relinearize_every
            x, t = x1, t + tau
            if not np.all(np.isfinite(x)):
                raise SimulationError(
                    f"the state became non-finite at t = {t:.6g} s: the plant or its "
                    "controller diverged beyond floating-point range"
                )
            if tau < h:  # the rest of the sample on a new uniform grid
                remaining_steps = max(1, math.ceil((t_end - t) / h0 - 1e-9))
                h = (t_end - t) / remaining_steps
            else:
                remaining_steps -= 1
                since += 1
    else:
        record(n_samples * T)
    if propagator is not None:
        used_propagators += propagator.evaluations
    return Trajectory(
        time=np.array(times),
        state=np.array(states),
        hold=np.array(holds),
        active=np.array(modes, dtype=bool).reshape(len(times), -1),
        events=tuple(events),
        stop_reason=stop,
        propagators=used_propagators,
        derivatives=derivatives,
    )
