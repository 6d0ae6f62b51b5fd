"""The one-axis positioning table driven against a wall (seed 001, §6.4, Figs. 6-15b, 6-16).

A DC motor turns a lead screw that drives a platform; a force sensor on the platform meets
a solid wall. The motor is torque-controlled by a current amplifier (a first-order lag);
the platform slides with friction (:class:`~compliant.simulate.friction.Friction`):

    (J_m + m p²) θ̈ = τ − p (f(p θ̇) + F_w),   τ̇ = λ_a (sat(u) − τ),

θ the motor angle, p = lead/2π (m/rad), x = p θ the platform position, f the slide
friction, F_w ≥ 0 the wall's push (a Kelvin–Voigt law on the sensor's penetration, the
sensor's compliance in series with the wall).

The impedance controller runs every 0.01 s (the seed's sampling time) with the law of
§5.3.3 for fast actuators (app. C; the amplifier is a thousand times faster than the
target): u = −G (Θ − Θ_ref, Θ̇) + G_d D, D the measured force on the platform. The target has
K = 3.5 lbf/in, inertia J = K/ω_b² for the 4 Hz bandwidth ω_b and a damping ratio; the
force-free inertia (5.41) of this table is 36 times larger, so the controller needs the
force sensor. Held at a rigid wall the target gives D = K (x_cmd − x_w) (eq. 2.2, static);
the sensor's compliance k in series makes it K k/(K + k) (x_cmd − x_w).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import xarray as xr
from numpy.typing import NDArray

from compliant.design import ImpedanceDesign, design_impedance_controller
from compliant.errors import InputTypeError, ParameterError
from compliant.impedance import TargetImpedance
from compliant.plant import ManipulatorModel
from compliant.simulate.contacts import ContactLaw, KelvinVoigt, contact_force
from compliant.simulate.discrete import zero_order_hold
from compliant.simulate.friction import Friction
from compliant.simulate.integrator import EventRecord, IntegratorSettings, integrate
from compliant.simulate.metrics import envelope_fit
from compliant.simulate.results import time_series
from compliant.simulate.signals import Profile
from compliant.simulate.units import INCH, POUND_FORCE, POUND_MASS

__all__ = [
    "OneAxisTable",
    "SimulatedStabilityLimit",
    "TableRun",
    "WallScenario",
    "contact_stability_bands",
    "design_table_impedance",
    "simulate_table",
    "simulated_stability_limit",
    "table_contact_radius",
    "wall_scenario",
]

#: Stiffness unit of §6.4 (lbf/in) in N/m.
LBF_PER_IN = POUND_FORCE / INCH


def _positive(name: str, value: float, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating):
        raise ParameterError(f"{name} must be a number ({unit}), got {value!r}")
    if not (np.isfinite(value) and value > 0):
        raise ParameterError(f"{name} must be positive and finite ({unit}), got {value!r}")
    return float(value)


@dataclass(frozen=True, kw_only=True)
class OneAxisTable:
    """One axis of the planar positioning table of Fig. 6-15 (seed 001, §6.4).

    Parameters
    ----------
    platform_mass : float
        m, platform with the force sensor (kg), > 0.
    rotor_inertia : float
        J_m, motor rotor and screw (kg·m²), > 0.
    lead : float
        Screw lead, platform travel per motor revolution (m), > 0.
    amplifier_bandwidth : float
        λ_a of the current loop (rad/s), > 0.
    torque_limit : float
        Motor torque saturation (N·m), > 0.
    friction : Friction
        Slide friction at the platform (N, N·s/m), one coordinate.
    contact : ContactLaw
        Sensor-to-wall law (N/m, N·s/m).
    wall : float
        Wall position x_w where the sensor touches it (m).

    Raises
    ------
    ParameterError
        If a parameter is not positive and finite, or the friction has more than one
        coordinate.
    InputTypeError
        If ``friction`` or ``contact`` is of the wrong kind.
    """

    platform_mass: float
    rotor_inertia: float
    lead: float
    amplifier_bandwidth: float
    torque_limit: float
    friction: Friction
    contact: ContactLaw
    wall: float = 0.0

    def __post_init__(self) -> None:
        for name, unit in (
            ("platform_mass", "kg"),
            ("rotor_inertia", "kg·m²"),
            ("lead", "m"),
            ("amplifier_bandwidth", "rad/s"),
            ("torque_limit", "N·m"),
        ):
            object.__setattr__(self, name, _positive(name, getattr(self, name), unit))
        if not isinstance(self.friction, Friction):
            raise InputTypeError(f"friction must be a Friction, got {type(self.friction).__name__}")
        if self.friction.size != 1:
            raise ParameterError(f"friction must have one coordinate, got {self.friction.size}")
        if not isinstance(self.contact, ContactLaw):
            raise InputTypeError(f"contact must be a ContactLaw, got {type(self.contact).__name__}")
        if not np.isfinite(self.wall):
            raise ParameterError(f"wall must be finite (m), got {self.wall!r}")

    @classmethod
    def seed_table(cls) -> OneAxisTable:
        """The table of §6.4 with the parameters chosen here (the seed gives none).

        * Platform with its force sensor 10 lb (4.54 kg); motor rotor and screw
          2·10⁻⁵ kg·m² (a small DC servomotor); lead screw 0.2 in/rev, p = 8.09·10⁻⁴ m/rad:
          the motor dominates, the platform's reflected mass is 35.1 kg.
        * Current amplifier with a 1 kHz bandwidth (λ_a = 6283 rad/s), 0.5 N·m peak torque
          (about 1.4 kN of thrust at the platform).
        * Slide and screw friction at the platform: 1 lbf Coulomb, 20 N·s/m viscous,
          a 1.5 lbf breakaway (Stribeck) peak below 2 mm/s, sign smoothed over 0.5 mm/s.
        * The sensor meets the wall through its own compliance: 10⁴ N/m (57 lbf/in) with
          50 N·s/m. A stiffer contact makes the sampled loop unstable with this target at
          0.01 s (:func:`table_contact_radius`): the target inertia K/ω_b² = 0.97 kg in
          contact with k is a mode at √(k/J), 100 rad/s here, and the 0.01 s sampling
          (Nyquist 314 rad/s) cannot keep it.
        """
        return cls(
            platform_mass=10.0 * POUND_MASS,
            rotor_inertia=2e-5,
            lead=0.2 * INCH,
            amplifier_bandwidth=2.0 * np.pi * 1000.0,
            torque_limit=0.5,
            friction=Friction(
                coulomb=1.0 * POUND_FORCE,
                viscous=20.0,
                static=1.5 * POUND_FORCE,
                stribeck_velocity=2e-3,
                smoothing_velocity=5e-4,
            ),
            contact=KelvinVoigt(stiffness=1e4, damping=50.0),
        )

    @property
    def pitch(self) -> float:
        """p = lead/2π (m/rad)."""
        return self.lead / (2.0 * np.pi)

    @property
    def inertia(self) -> float:
        """J_m + m p², the inertia at the motor (kg·m²)."""
        return self.rotor_inertia + self.platform_mass * self.pitch**2

    def linear_model(self) -> ManipulatorModel:
        """The seed's model with fast actuators (eq. C.1): M = J_m + m p², J_c = p."""
        return ManipulatorModel(M=[[self.inertia]], Jc=[[self.pitch]])


def design_table_impedance(
    table: OneAxisTable,
    *,
    stiffness: float = 3.5 * LBF_PER_IN,
    bandwidth: float = 2.0 * np.pi * 4.0,
    damping_ratio: float = 1.1,
) -> ImpedanceDesign:
    """Impedance controller of §6.4: K, bandwidth √(K/J) and damping ratio given.

    Parameters
    ----------
    table : OneAxisTable
    stiffness : float
        K (N/m), > 0; 3.5 lbf/in by default.
    bandwidth : float
        ω_b = √(K/J) (rad/s), > 0; 4 Hz by default.
    damping_ratio : float
        ζ (dimensionless), > 0 and ≠ 1 (a critically damped target is defective, app. B).

    Returns
    -------
    ImpedanceDesign
        G and G_d by eigenstructure assignment with fast actuators (app. C).
    """
    K = _positive("stiffness", stiffness, "N/m")
    w = _positive("bandwidth", bandwidth, "rad/s")
    target = TargetImpedance.from_damping_ratio(J=[[K / w**2]], K=[[K]], zeta=damping_ratio)
    return design_impedance_controller(table.linear_model(), target)


def table_contact_radius(
    table: OneAxisTable,
    design: ImpedanceDesign,
    sample_time: float,
    stiffness: float,
    *,
    damping: float | None = None,
    amplifier: bool = True,
) -> float:
    """Spectral radius of the sampled loop with the sensor held on a wall of ``stiffness``.

    The plant that :func:`simulate_table` integrates, linearized while the platform slides
    against the wall: the contact law as a spring k and damper c, the slide friction as its
    viscous slope b (its Coulomb level is constant while sliding and drops out), and the
    current amplifier τ̇ = λ_a (u − τ) (unless ``amplifier`` is False: τ = u, the ideal
    amplifier of the fast-actuator design, app. C). The plant is discretized with a
    zero-order hold and closed with the sampled impedance law u = −G (θ, θ̇) + G_d D and the
    force D = −p (k p θ + c p θ̇) it measures. Below 1 the contact is stable.

    Parameters
    ----------
    table : OneAxisTable
    design : ImpedanceDesign
    sample_time : float
        T (s), > 0.
    stiffness : float
        k of the contact (N/m), > 0.
    damping : float, optional
        c of the contact (N·s/m), ≥ 0; the table's contact damping by default.
    amplifier : bool
        Include the amplifier's lag (the simulated plant) or take it as ideal.

    Returns
    -------
    float
        max |z| of the closed loop.
    """
    p, M = table.pitch, table.inertia
    c = _contact_damping(table, damping)
    k = _positive("stiffness", stiffness, "N/m")
    b = float(table.friction.viscous[0])
    lam = table.amplifier_bandwidth
    if amplifier:
        A = np.array(
            [[0.0, 1.0, 0.0], [-k * p * p / M, -(c + b) * p * p / M, 1.0 / M], [0, 0, -lam]]
        )
        B = np.array([[0.0], [0.0], [lam]])
        G = np.hstack([design.G, [[0.0]]])
        load = np.array([[-k * p, -c * p, 0.0]])
    else:
        A = np.array([[0.0, 1.0], [-k * p * p / M, -(c + b) * p * p / M]])
        B = np.array([[0.0], [1.0 / M]])
        G = design.G
        load = np.array([[-k * p, -c * p]])
    Ad, Bd = zero_order_hold(A, B, _positive("sample_time", sample_time, "s"))
    return float(np.abs(np.linalg.eigvals(Ad - Bd @ (G - design.Gd @ load))).max())


def _contact_damping(table: OneAxisTable, damping: float | None) -> float:
    if damping is None:
        return float(table.contact.force(0.0, 1.0)[2])
    if isinstance(damping, bool) or not isinstance(damping, int | float | np.floating):
        raise ParameterError(f"damping must be a number (N·s/m), got {damping!r}")
    if not (np.isfinite(damping) and damping >= 0):
        raise ParameterError(f"damping must be non-negative and finite (N·s/m), got {damping!r}")
    return float(damping)


def contact_stability_bands(
    table: OneAxisTable,
    design: ImpedanceDesign,
    sample_time: float,
    *,
    damping: float | None = None,
    amplifier: bool = True,
    stiffness_range: tuple[float, float] = (1.0, 1e7),
) -> tuple[tuple[float, float], ...]:
    """The contact stiffnesses for which :func:`table_contact_radius` is below 1.

    The radius is evaluated on 20 points per decade of ``stiffness_range``; each change of
    side is then located by bisection in log k to 10⁻⁴ (0.01 % in stiffness).

    Parameters
    ----------
    table : OneAxisTable
    design : ImpedanceDesign
    sample_time : float
        T (s), > 0.
    damping : float, optional
        c of the contact (N·s/m), ≥ 0; the table's by default.
    amplifier : bool
        Include the amplifier's lag.
    stiffness_range : tuple of float
        (lowest, highest) k searched (N/m), 0 < lowest < highest.

    Returns
    -------
    tuple of (float, float)
        The stable intervals (k_low, k_high) (N/m), increasing; an interval reaching an end
        of ``stiffness_range`` is cut there; empty if no stiffness in the range is stable.
    """
    lo, hi = (_positive("stiffness_range", float(v), "N/m") for v in stiffness_range)
    if not lo < hi:
        raise ParameterError(f"stiffness_range must be increasing (N/m), got {stiffness_range}")

    def stable(log_k: float) -> bool:
        radius = table_contact_radius(
            table, design, sample_time, math.exp(log_k), damping=damping, amplifier=amplifier
        )
        return radius < 1.0

    grid = np.linspace(math.log(lo), math.log(hi), max(2, round(20 * math.log10(hi / lo)) + 1))
    inside = [stable(float(v)) for v in grid]

    def edge(a: float, b: float) -> float:
        side = stable(a)
        while b - a > 1e-4:
            mid = 0.5 * (a + b)
            if stable(mid) == side:
                a = mid
            else:
                b = mid
        return math.exp(0.5 * (a + b))

    bands, start = [], lo if inside[0] else None
    for i in range(1, grid.size):
        if inside[i] != inside[i - 1]:
            k = edge(float(grid[i - 1]), float(grid[i]))
            if inside[i]:
                start = k
            else:
                bands.append((float(start), k))
    if inside[-1]:
        bands.append((float(start), hi))
    return tuple(bands)


@dataclass(frozen=True, kw_only=True)
class SimulatedStabilityLimit:
    """Loss of stability of the simulated table pressed on the wall, found by bisection.

    Attributes
    ----------
    stable, unstable : float
        The largest contact stiffness whose run decayed and the smallest whose run grew (N/m)
        at the end of the bisection.
    runs : tuple of (float, float, float)
        Every run: (contact stiffness (N/m), envelope growth rate σ of the contact force
        (1/s), its fit's R²), in the order run.
    """

    stable: float
    unstable: float
    runs: tuple[tuple[float, float, float], ...]


def simulated_stability_limit(
    table: OneAxisTable,
    design: ImpedanceDesign,
    bracket: tuple[float, float],
    *,
    sample_time: float = 0.01,
    tolerance: float = 0.005,
    duration: float = 3.0,
) -> SimulatedStabilityLimit:
    """Bisect the contact stiffness at which :func:`simulate_table` loses stability.

    Each run starts on the wall at rest; the command moves 1 in beyond the wall over 0.2 s
    (a smooth step) and holds. The run is stable if the envelope of the contact force decays
    over [1 s, ``duration``] (growth rate σ < 0, :func:`~compliant.simulate.metrics.envelope_fit`;
    no oscillation peaks count as decayed). The slide friction is kept with its viscous part
    only: its smoothed Coulomb sign acts at rest as a damper of slope F_c/v_ε, which would hold
    a platform pressed at rest that the sliding plant (:func:`table_contact_radius`) cannot.

    Parameters
    ----------
    table : OneAxisTable
    design : ImpedanceDesign
    bracket : tuple of float
        (stable, unstable) contact stiffnesses (N/m) to start from; both are run and checked.
    sample_time : float
        Controller period (s), > 0.
    tolerance : float
        Relative width of the final bracket, > 0.
    duration : float
        Length of each run (s), > 1.

    Returns
    -------
    SimulatedStabilityLimit

    Raises
    ------
    ParameterError
        If the bracket's ends are not stable and unstable in the simulation.
    """
    lo, hi = (_positive("bracket", float(v), "N/m") for v in bracket)
    _positive("tolerance", tolerance, "1")
    if not duration > 1.0:
        raise ParameterError(f"duration must exceed 1 s, got {duration!r}")
    c = _contact_damping(table, None)
    sliding = Friction(coulomb=0.0, viscous=float(table.friction.viscous[0]))
    command = Profile(times=[0.0, 0.2], values=[table.wall, table.wall + INCH], shape="smooth")
    runs: list[tuple[float, float, float]] = []

    def decays(k: float) -> bool:
        pressed = replace(table, contact=KelvinVoigt(stiffness=k, damping=c), friction=sliding)
        run = simulate_table(pressed, design, command, duration=duration, sample_time=sample_time)
        fit = envelope_fit(run.data.time.values, run.data.force.values, (1.0, duration))
        runs.append((k, fit.rate, fit.r_squared))
        return not fit.rate >= 0.0  # NaN (no peaks) decayed

    if not decays(lo) or decays(hi):
        raise ParameterError(
            f"bracket must hold a stable and an unstable stiffness (N/m), got {bracket}: "
            f"runs {runs}"
        )
    while hi / lo - 1.0 > tolerance:
        mid = math.sqrt(lo * hi)
        if decays(mid):
            lo = mid
        else:
            hi = mid
    return SimulatedStabilityLimit(stable=lo, unstable=hi, runs=tuple(runs))


class _TablePlant:
    """Motor, screw, platform, wall contact and the sampled impedance law (a HybridSystem)."""

    n_contacts = 1

    def __init__(self, table: OneAxisTable, design: ImpedanceDesign, command: Profile) -> None:
        self.table = table
        self.p = table.pitch
        self.M = table.inertia
        self.G = design.G[0]
        self.Gd = float(design.Gd[0, 0])
        self.command = command

    def _contact(self, x: NDArray) -> tuple[float, float]:
        """Penetration of the sensor into the wall (m) and its rate (m/s)."""
        return self.p * x[0] - self.table.wall, self.p * x[1]

    def activations(self, t: float, x: NDArray, hold: NDArray) -> NDArray:
        d, r = self._contact(x)
        return np.array([self.table.contact.activation(float(d), float(r))])

    def derivative(self, t: float, x: NDArray, hold: NDArray, active: NDArray) -> NDArray:
        p = self.p
        friction = float(self.table.friction.torque_and_slope(float(p * x[1]))[0])
        d, r = self._contact(x)
        wall = float(self.table.contact.force(float(d), float(r))[0]) if active[0] else 0.0
        u = min(max(float(hold[0]), -self.table.torque_limit), self.table.torque_limit)
        return np.array(
            [
                x[1],
                (x[2] - p * (friction + wall)) / self.M,
                self.table.amplifier_bandwidth * (u - x[2]),
            ]
        )

    def jacobian(self, t: float, x: NDArray, hold: NDArray, active: NDArray) -> NDArray:
        p = self.p
        slope = float(self.table.friction.torque_and_slope(float(p * x[1]))[1])
        dk = dc = 0.0
        if active[0]:
            d, r = self._contact(x)
            _, dk, dc = (float(v) for v in self.table.contact.force(float(d), float(r)))
        lam = self.table.amplifier_bandwidth
        return np.array(
            [
                [0.0, 1.0, 0.0],
                [-p * p * dk / self.M, -p * p * (slope + dc) / self.M, 1.0 / self.M],
                [0.0, 0.0, -lam],
            ]
        )

    def force(self, x: NDArray) -> float:
        """The wall's push on the platform, as the sensor measures it (N, ≥ 0)."""
        d, r = self._contact(x)
        return float(contact_force(self.table.contact, float(d), float(r)))

    def sample(self, k: int, t: float, x: NDArray) -> NDArray:
        reference = float(self.command(t)) / self.p
        load = -self.force(x)  # D, the force on the platform along +x
        return np.array([-(self.G[0] * (x[0] - reference) + self.G[1] * x[1]) + self.Gd * load])

    def stop_reason(self, t: float, x: NDArray) -> str:
        return ""


@dataclass(frozen=True, kw_only=True)
class TableRun:
    """A simulated run of the table.

    Attributes
    ----------
    data : xarray.Dataset
        ``position`` and ``command`` of the platform (m), ``velocity`` (m/s), ``force``
        (the wall's push, N), ``stiffness_force`` K (x_cmd − x_w)⁺ (N), ``torque`` (N·m).
    events : tuple of EventRecord
        Contact onsets and releases.
    design : ImpedanceDesign
    """

    data: xr.Dataset
    events: tuple[EventRecord, ...]
    design: ImpedanceDesign


def simulate_table(
    table: OneAxisTable,
    design: ImpedanceDesign,
    command: Profile,
    *,
    duration: float,
    sample_time: float = 0.01,
    substeps: int = 2,
    relinearize_every: int = 10,
) -> TableRun:
    """Simulate the table from rest at the command's initial position.

    Parameters
    ----------
    table : OneAxisTable
    design : ImpedanceDesign
        From :func:`design_table_impedance`.
    command : Profile
        Platform position command x_cmd(t) (m), one channel.
    duration : float
        Simulated time (s), > 0.
    sample_time : float
        Controller period (s), > 0; the seed's 0.01 s by default.
    substeps : int
        Integration steps per sample, ≥ 1.
    relinearize_every : int
        Steps between Jacobian updates, ≥ 1.

    Returns
    -------
    TableRun
    """
    if not isinstance(command, Profile) or command.values.ndim != 1:
        raise InputTypeError("command must be a Profile with one channel (m)")
    plant = _TablePlant(table, design, command)
    x0 = np.array([float(command(0.0)) / table.pitch, 0.0, 0.0])
    settings = IntegratorSettings(
        sample_time=sample_time, substeps=substeps, relinearize_every=relinearize_every
    )
    traj = integrate(plant, x0, duration, settings)
    t, X = traj.time, traj.state
    x_cmd = command(t)
    K = float(design.target.K[0, 0])
    force = np.array([plant.force(x) for x in X])
    data = time_series(
        t,
        {
            "position": ((), table.pitch * X[:, 0], "m", "platform position"),
            "velocity": ((), table.pitch * X[:, 1], "m/s", "platform velocity"),
            "command": ((), x_cmd, "m", "position command"),
            "force": ((), force, "N", "contact force (wall on sensor)"),
            "stiffness_force": (
                (),
                np.maximum(K * (x_cmd - table.wall), 0.0),
                "N",
                "K (x_cmd - x_w), where > 0",
            ),
            "torque": ((), X[:, 2], "N·m", "motor torque"),
        },
        attrs={"sample_time_s": sample_time, "substeps": substeps, "wall_m": table.wall},
    )
    return TableRun(data=data, events=traj.events, design=design)


@dataclass(frozen=True, kw_only=True)
class WallScenario:
    """Fig. 6-16: the periodic ramp command beyond the wall and the contact force.

    Attributes
    ----------
    table : OneAxisTable
    run : TableRun
    in_contact : ndarray of bool
        Samples where K (x_cmd − x_w) exceeds 0.5 lbf and the sensor touches the wall (the
        comparison window; the first 0.2 s after each contact onset are excluded).
    stiffness_error : float
        max |F − K (x_cmd − x_w)| over ``in_contact``, relative to the largest K (x_cmd − x_w).
    series_error : float
        The same against K_s (x_cmd − x_w), K_s = K k/(K + k) the target in series with the
        contact's stiffness k (the sensor's compliance moves the port off the wall).
    peak_force : float
        Largest contact force (N).
    contact_radius : float
        :func:`table_contact_radius` at the table's contact stiffness.
    stability_limit : float
        Upper end (N/m) of the band of contact stiffnesses with a sampled spectral radius
        below 1 (:func:`contact_stability_bands`, the amplifier's lag included) that holds the
        table's contact stiffness; NaN if that stiffness is unstable.
    """

    table: OneAxisTable
    run: TableRun
    in_contact: NDArray
    stiffness_error: float
    series_error: float
    peak_force: float
    contact_radius: float
    stability_limit: float


def wall_scenario(
    table: OneAxisTable | None = None,
    *,
    sample_time: float = 0.01,
    substeps: int = 2,
    relinearize_every: int = 10,
    periods: int = 3,
) -> WallScenario:
    """Run Fig. 6-16 (seed 001, §6.4).

    The command is a periodic ramp (triangle) from 0.5 in before the wall to 1.5 in beyond
    it and back, 4 s up and 4 s down; K = 3.5 lbf/in, ω_b = 4 Hz, ζ = 1.1, sampled at 0.01 s.

    Parameters
    ----------
    table : OneAxisTable, optional
        :meth:`OneAxisTable.seed_table` by default.
    sample_time : float
        Controller period (s).
    substeps : int
        Integration steps per sample.
    relinearize_every : int
        Steps between Jacobian updates.
    periods : int
        Command periods simulated, ≥ 1.

    Returns
    -------
    WallScenario
    """
    if isinstance(periods, bool) or not isinstance(periods, int) or periods < 1:
        raise ParameterError(f"periods must be a positive integer, got {periods!r}")
    table = OneAxisTable.seed_table() if table is None else table
    design = design_table_impedance(table)
    low, high = table.wall - 0.5 * INCH, table.wall + 1.5 * INCH
    command = Profile(times=[0.0, 4.0, 8.0], values=[low, high, low], period=8.0)
    run = simulate_table(
        table,
        design,
        command,
        duration=8.0 * periods,
        sample_time=sample_time,
        substeps=substeps,
        relinearize_every=relinearize_every,
    )
    d = run.data
    t = d.time.values
    stiff, force = d.stiffness_force.values, d.force.values
    onsets = np.array([ev.time for ev in run.events if ev.onset])
    settled = np.ones(t.size, dtype=bool)
    for t_on in onsets:
        settled &= ~((t >= t_on) & (t < t_on + 0.2))
    in_contact = (stiff > 0.5 * POUND_FORCE) & (force > 0) & settled
    scale = float(stiff.max())
    error = np.abs(force - stiff)[in_contact]
    k = table.contact.stiffness
    serror = np.abs(force - stiff * k / (k + float(design.target.K[0, 0])))[in_contact]
    bands = contact_stability_bands(table, design, sample_time)
    limit = next((b for a, b in bands if a <= k <= b), float("nan"))
    return WallScenario(
        table=table,
        run=run,
        in_contact=in_contact,
        stiffness_error=float(error.max() / scale) if error.size else float("nan"),
        series_error=float(serror.max() / scale) if serror.size else float("nan"),
        peak_force=float(force.max()),
        contact_radius=table_contact_radius(table, design, sample_time, table.contact.stiffness),
        stability_limit=float(limit),
    )
