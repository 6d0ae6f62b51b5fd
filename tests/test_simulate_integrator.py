"""The hybrid integrator: exact propagation of linear dynamics, located contact events."""

import numpy as np
import pytest
import scipy.linalg

from compliant.errors import ParameterError, SimulationError
from compliant.simulate import (
    HuntCrossley,
    IntegratorSettings,
    KelvinVoigt,
    Propagator,
    integrate,
)
from compliant.simulate.integrator import balancing

G = 9.81


class Ball:
    """A point mass falling onto a penalty surface at z = 0 (one contact)."""

    n_contacts = 1

    def __init__(self, law, mass=1.0):
        self.law, self.m = law, mass

    def sample(self, k, t, x):
        return np.zeros(0)

    def derivative(self, t, x, hold, active):
        F = self.law.force(float(-x[0]), float(-x[1]))[0] if active[0] else 0.0
        return np.array([x[1], -G + F / self.m])

    def jacobian(self, t, x, hold, active):
        if not active[0]:
            return np.array([[0.0, 1.0], [0.0, 0.0]])
        _, dk, dc = self.law.force(float(-x[0]), float(-x[1]))
        return np.array([[0.0, 1.0], [-dk / self.m, -dc / self.m]])

    def activations(self, t, x, hold):
        return np.array([self.law.activation(float(-x[0]), float(-x[1]))])

    def stop_reason(self, t, x):
        return ""


class Oscillator:
    """ẋ = A x + b u with u held by a sampled proportional controller (no contact)."""

    n_contacts = 0

    def __init__(self, A, b, gain):
        self.A, self.b, self.gain = A, b, gain

    def sample(self, k, t, x):
        return np.array([-self.gain * x[0]])

    def derivative(self, t, x, hold, active):
        return self.A @ x + self.b * hold[0]

    def jacobian(self, t, x, hold, active):
        return self.A

    def activations(self, t, x, hold):
        return np.zeros(0)

    def stop_reason(self, t, x):
        return ""


@pytest.mark.parametrize("h", [1e-5, 2.5e-4, 1e-2], ids=["h=1e-5", "h=2.5e-4", "h=1e-2"])
def test_propagator_matches_block_exponential(h):
    rng = np.random.default_rng(3)
    n = 12
    A = rng.standard_normal((n, n))
    A[: n // 2, n // 2 :] = np.eye(n // 2)
    A[n // 2 :, : n // 2] = -np.diag(rng.uniform(1e2, 6e6, n // 2))  # stiff springs
    W = np.zeros((2 * n, 2 * n))
    W[:n, :n], W[:n, n:] = A * h, np.eye(n) * h
    expected = scipy.linalg.expm(W)[:n, n:]
    P = Propagator(A, balancing(A))(h)
    assert np.abs(P - expected).max() <= 1e-13 * np.abs(expected).max()


def test_sampled_linear_loop_is_exact_whatever_the_step():
    """A linear plant under a zero-order hold: every step count gives the exact samples."""
    A = np.array([[0.0, 1.0], [-4e4, -2.0]])  # a stiff, lightly damped mode (200 rad/s)
    b = np.array([0.0, 1.0])
    T = 1e-3
    Ad, Bd = np.eye(2) + Propagator(A, np.ones(2))(T) @ A, Propagator(A, np.ones(2))(T) @ b
    x, ref = np.array([1e-3, 0.0]), [np.array([1e-3, 0.0])]
    for _ in range(200):
        x = Ad @ x + Bd * (-300.0 * x[0])
        ref.append(x)
    for substeps in (1, 3, 8):
        traj = integrate(
            Oscillator(A, b, 300.0),
            np.array([1e-3, 0.0]),
            0.2,
            IntegratorSettings(sample_time=T, substeps=substeps),
        )
        assert np.abs(traj.state - np.array(ref)).max() <= 1e-12 * np.abs(ref).max()


def test_bouncing_ball_conserves_energy_and_locates_the_impact():
    """Undamped spring contact: energy is conserved across impacts; onset at √(2h/g)."""
    k = 1e5
    traj = integrate(
        Ball(KelvinVoigt(stiffness=k)),
        np.array([0.1, 0.0]),
        1.0,
        IntegratorSettings(sample_time=1e-3, substeps=2),
    )
    z, v = traj.state[:, 0], traj.state[:, 1]
    energy = 0.5 * v**2 + G * z + np.where(z < 0, 0.5 * k * z**2, 0.0)
    assert np.abs(energy - energy[0]).max() < 1e-8 * energy[0]
    first = traj.events[0]
    assert first.onset and first.contact == 0
    assert first.time == pytest.approx(np.sqrt(2 * 0.1 / G), abs=1e-7)
    # in contact the ball oscillates about z_eq = −mg/k with ω = √(k/m): it leaves after
    # (π + 2 arcsin(|z_eq|/a))/ω, a the amplitude for the impact velocity √(2 g h)
    omega, z_eq, v0 = np.sqrt(k), G / k, np.sqrt(2 * G * 0.1)
    amplitude = np.hypot(z_eq, v0 / omega)
    release = traj.events[1]
    assert not release.onset
    duration = (np.pi + 2 * np.arcsin(z_eq / amplitude)) / omega
    assert release.time - first.time == pytest.approx(duration, abs=2e-7)
    assert len(traj.events) == 6  # three impacts in one second


def test_damped_kelvin_voigt_releases_before_the_surface():
    """With damping the force reaches zero (release) while the ball is still below z = 0."""
    law = KelvinVoigt(stiffness=1e5, damping=60.0)
    traj = integrate(
        Ball(law), np.array([0.05, 0.0]), 0.25, IntegratorSettings(sample_time=1e-3, substeps=2)
    )
    release = next(ev for ev in traj.events if not ev.onset)
    k = int(np.searchsorted(traj.time, release.time))
    assert traj.state[k - 1, 0] < 0  # still penetrating at the last sample before the release
    v_in = np.sqrt(2 * G * 0.05)
    rebound = traj.state[k:, 1].max()
    assert 0.3 * v_in < rebound < v_in  # energy lost in the damper


def test_hunt_crossley_contact_is_continuous_and_dissipates():
    law = HuntCrossley(stiffness=1e7, damping=1e6, exponent=1.5)
    traj = integrate(
        Ball(law), np.array([0.05, 0.0]), 0.25, IntegratorSettings(sample_time=1e-3, substeps=4)
    )
    assert traj.events[0].onset and not traj.events[1].onset
    v_in = np.sqrt(2 * G * 0.05)
    k = int(np.searchsorted(traj.time, traj.events[1].time))
    assert 0.2 * v_in < traj.state[k:, 1].max() < 0.99 * v_in


def test_halving_the_step_changes_the_bounce_by_little():
    law = KelvinVoigt(stiffness=1e5, damping=30.0)
    runs = [
        integrate(
            Ball(law), np.array([0.1, 0.0]), 1.0, IntegratorSettings(sample_time=1e-3, substeps=s)
        )
        for s in (2, 4)
    ]
    times = [np.array([ev.time for ev in r.events]) for r in runs]
    assert times[0].size == times[1].size
    assert np.abs(times[0] - times[1]).max() < 1e-6


def test_settings_are_validated():
    with pytest.raises(ParameterError, match="substeps"):
        IntegratorSettings(sample_time=1e-3, substeps=0)
    for bad in (-1.0, float("inf"), float("nan"), True):
        with pytest.raises(ParameterError, match="sample_time must be a finite positive"):
            IntegratorSettings(sample_time=bad)
    with pytest.raises(ParameterError, match="event_tolerance"):
        IntegratorSettings(sample_time=1e-3, event_tolerance=0.5)
    assert IntegratorSettings(sample_time=1e-3, substeps=3).relinearize_every == 3
    with pytest.raises(ParameterError, match="duration"):
        integrate(
            Ball(KelvinVoigt(stiffness=1.0)), np.zeros(2), 0.0, IntegratorSettings(sample_time=1e-3)
        )


def test_chattering_is_refused():
    """A contact that switches at every trial exceeds the event budget of a sample."""

    class Chatter(Ball):
        calls = 0

        def activations(self, t, x, hold):
            self.calls += 1
            return np.array([(-1.0) ** self.calls])

    with pytest.raises(SimulationError, match="chattering"):
        integrate(
            Chatter(KelvinVoigt(stiffness=1.0)),
            np.array([1.0, 0.0]),
            0.01,
            IntegratorSettings(sample_time=1e-3, substeps=1, max_events_per_sample=5),
        )


@pytest.mark.filterwarnings("ignore:invalid value encountered:RuntimeWarning")
def test_non_finite_state_is_refused():
    class Blow(Oscillator):
        def derivative(self, t, x, hold, active):
            return np.array([np.inf, 0.0])

    with pytest.raises(SimulationError, match="non-finite"):
        integrate(
            Blow(np.zeros((2, 2)), np.zeros(2), 0.0),
            np.zeros(2),
            0.01,
            IntegratorSettings(sample_time=1e-3),
        )
