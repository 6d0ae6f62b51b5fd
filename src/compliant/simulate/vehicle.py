"""The tethered underwater vehicle of seed 001, §6.3 (Figs. 6-12 to 6-14).

A rigid vehicle moves in the horizontal plane (surge u, sway v, yaw rate r in body axes;
position x, y and heading ψ in the world), with added mass, quadratic drag and three
generalized thrust channels (surge force, sway force, yaw moment) that lag their commands
and saturate (Fossen's planar model):

    η̇ = R(ψ) ν,   M ν̇ + C(ν) ν + D(ν) ν = T + τ_cable,   Ṫ = λ_a (sat(u) − T),

M = diag(m₁₁, m₂₂, m₃₃) (rigid body plus added mass), C(ν) ν = (−m₂₂ v r, m₁₁ u r,
(m₂₂ − m₁₁) u v), D(ν) ν = (d_u |u| u, d_v |v| v, d_r |r| r). A cable of slack length L from a
fixed anchor to the vehicle's centre pulls and never pushes (a Kelvin–Voigt law on its
stretch, :mod:`compliant.simulate.contacts`).

At rest with heading ψ₀ this is the seed's linear model (4.18) in the world coordinates
Θ = (x, y, ψ): M(Θ₀) = R(ψ₀) M Rᵀ(ψ₀), T_s = R(ψ₀) (thrust acts in body axes), J_c = I, GR = 0
(neutral buoyancy), actuator bandwidths λ_a; drag and the Coriolis terms vanish there
(ch. 4.1: quadratic in the velocities). Two controllers are designed on it:

* **impedance control** (§5.3.3) with J = J_c⁻ᵀ M J_c⁻¹ (eq. 5.41), C from a damping ratio
  slightly above 1 and K = diag(K_x, K_y, K_ψ), scheduled in K_x while it is ramped online;
* **a positioning controller** with an integrator in each input channel and about 2 Hz
  bandwidth: an LQR state feedback on the plant with the integrators, recovered at the plant
  input by the eigenstructure LTR observer of ch. 7 (:func:`~compliant.design.design_ltr_observer`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import control
import numpy as np
import scipy.linalg
import xarray as xr
from numpy.typing import ArrayLike, NDArray

from compliant.design import ImpedanceDesign, LTRObserver, design_impedance_controller
from compliant.design.ltr import design_ltr_observer
from compliant.errors import InputTypeError, ParameterError, ShapeError
from compliant.impedance import TargetImpedance
from compliant.plant import ManipulatorModel
from compliant.simulate.contacts import ContactLaw, KelvinVoigt, contact_force
from compliant.simulate.discrete import DiscreteSystem, zero_order_hold
from compliant.simulate.integrator import EventRecord, IntegratorSettings, integrate
from compliant.simulate.metrics import LimitCycle, limit_cycle, residual_amplitude
from compliant.simulate.results import time_series
from compliant.simulate.signals import Profile
from compliant.simulate.units import FOOT, POUND_FORCE, POUND_MASS

__all__ = [
    "SAME_CYCLE",
    "SETTLED_BOUND",
    "AblatedRun",
    "CableTensionScenario",
    "LimitCycleAblation",
    "PositioningScenario",
    "TensionRegion",
    "TetheredVehicle",
    "VehicleImpedanceController",
    "VehiclePositioningController",
    "VehicleRun",
    "cable_tension_scenario",
    "design_vehicle_impedance",
    "design_vehicle_positioning",
    "limit_cycle_ablation",
    "positioning_scenario",
    "sampled_contact_eigenvalue",
    "simulate_tethered_vehicle",
]

#: Stiffness unit of the seed's Fig. 6-13 (lbf/ft) in N/m.
LBF_PER_FT = POUND_FORCE / FOOT


def _rotation(psi: float) -> NDArray:
    c, s = np.cos(psi), np.sin(psi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _positive_vector(
    name: str, value: ArrayLike, unit: str, size: int = 3, *, infinite: bool = False
) -> NDArray:
    v = np.asarray(value, dtype=float)
    if v.shape != (size,):
        raise ShapeError(f"{name} must have {size} entries ({unit}), got shape {v.shape}")
    if np.any(np.isnan(v)) or np.any(v <= 0) or (not infinite and not np.all(np.isfinite(v))):
        finite = "" if infinite else " and finite"
        raise ParameterError(f"{name} must be positive{finite} ({unit}), got {v.tolist()}")
    v.setflags(write=False)
    return v


@dataclass(frozen=True, kw_only=True)
class TetheredVehicle:
    """Planar vehicle with thrusters and a cable to a fixed anchor (seed 001, Fig. 6-12).

    Parameters
    ----------
    mass : array_like, shape (3,)
        Diagonal of M including added mass: m₁₁, m₂₂ (kg), m₃₃ (kg·m²), > 0.
    drag : array_like, shape (3,)
        Quadratic drag d_u, d_v (N·s²/m²), d_r (N·m·s²/rad²), > 0.
    thruster_bandwidth : array_like, shape (3,)
        λ_a of the surge, sway and yaw channels (rad/s), > 0.
    thrust_limit : array_like, shape (3,)
        Saturation of the surge and sway forces (N) and the yaw moment (N·m), > 0; ``inf``
        for a channel without saturation.
    cable_length : float
        Slack length L of the cable (m), > 0.
    cable : ContactLaw
        Tension law of the cable's stretch (pull only).
    anchor : array_like, shape (2,)
        World position of the cable's fixed end (m).

    Raises
    ------
    ParameterError, ShapeError
        If a parameter is not positive and finite or has the wrong shape.
    InputTypeError
        If ``cable`` is not a :class:`~compliant.simulate.contacts.ContactLaw`.
    """

    mass: NDArray
    drag: NDArray
    thruster_bandwidth: NDArray
    thrust_limit: NDArray
    cable_length: float
    cable: ContactLaw
    anchor: NDArray = field(default_factory=lambda: np.zeros(2))

    def __post_init__(self) -> None:
        object.__setattr__(self, "mass", _positive_vector("mass", self.mass, "kg, kg, kg·m²"))
        object.__setattr__(self, "drag", _positive_vector("drag", self.drag, "N·s²/m²"))
        object.__setattr__(
            self,
            "thruster_bandwidth",
            _positive_vector("thruster_bandwidth", self.thruster_bandwidth, "rad/s"),
        )
        object.__setattr__(
            self,
            "thrust_limit",
            _positive_vector("thrust_limit", self.thrust_limit, "N, N, N·m", infinite=True),
        )
        if not (np.isfinite(self.cable_length) and self.cable_length > 0):
            raise ParameterError(f"cable_length must be positive (m), got {self.cable_length!r}")
        if not isinstance(self.cable, ContactLaw):
            raise InputTypeError(f"cable must be a ContactLaw, got {type(self.cable).__name__}")
        anchor = np.asarray(self.anchor, dtype=float)
        if anchor.shape != (2,) or not np.all(np.isfinite(anchor)):
            raise ShapeError(f"anchor must be a finite 2-vector (m), got {anchor!r}")
        anchor.setflags(write=False)
        object.__setattr__(self, "anchor", anchor)

    @classmethod
    def recon(cls) -> TetheredVehicle:
        """The vehicle of §6.3 with the parameters chosen here (SI; seed units in brackets).

        * 900 lb (408.2 kg), 6 ft (1.83 m) long; taken as a 6 × 3 × 3 ft box for the yaw
          inertia m (L² + W²)/12 = 142 kg·m².
        * Added mass (typical ratios for a box-shaped ROV, not given in the seed): 20 % of
          the mass in surge, 100 % in sway and yaw: M = diag(489.9 kg, 816.5 kg,
          284.5 kg·m²).
        * Quadratic drag ½ ρ C_d A with ρ = 1025 kg/m³: surge C_d = 1.0 on 3 × 3 ft,
          sway C_d = 1.2 on 6 × 3 ft; yaw ½ ρ C_d h ∫|x|³ dx over the length:
          d = (428, 1029, 197) in N·s²/m², N·s²/m², N·m·s²/rad².
        * Thrusters (five on the Recon V, lumped into surge, sway and yaw channels):
          first-order lag of 0.2 s (λ_a = 5 rad/s); saturation 120 lbf in surge, 60 lbf
          in sway and 80 lbf·ft in yaw — above the 60 lbf the cable scenario holds.
        * Cable: 3 ft slack length, a stiff line of 5·10⁴ lbf/ft (7.30·10⁵ N/m, about a
          3 mm steel wire rope of that length), 5 % damping ratio with the surge mass
          (c = 1.89·10³ N·s/m): its mode with the vehicle, √(k/m₁₁) = 38.6 rad/s (6.1 Hz),
          is three times the positioning bandwidth and 80 times the impedance's.
        """
        m = 900.0 * POUND_MASS
        length, width = 6.0 * FOOT, 3.0 * FOOT
        yaw_inertia = m * (length**2 + width**2) / 12.0
        rho = 1025.0
        drag = np.array(
            [
                0.5 * rho * 1.0 * width**2,
                0.5 * rho * 1.2 * length * width,
                0.5 * rho * 1.2 * width * 2.0 * (length / 2.0) ** 4 / 4.0,
            ]
        )
        k = 5.0e4 * LBF_PER_FT
        m11 = 1.2 * m
        return cls(
            mass=np.array([m11, 2.0 * m, 2.0 * yaw_inertia]),
            drag=drag,
            thruster_bandwidth=np.full(3, 5.0),
            thrust_limit=np.array(
                [120.0 * POUND_FORCE, 60.0 * POUND_FORCE, 80.0 * POUND_FORCE * FOOT]
            ),
            cable_length=3.0 * FOOT,
            cable=KelvinVoigt(stiffness=k, damping=2.0 * 0.05 * np.sqrt(k * m11)),
        )

    def linear_model(self, heading: float) -> ManipulatorModel:
        """The seed's model (4.18) at rest with heading ψ₀, in world coordinates (x, y, ψ).

        Parameters
        ----------
        heading : float
            ψ₀ (rad).

        Returns
        -------
        ManipulatorModel
            M = R(ψ₀) M Rᵀ(ψ₀), J_c = I, T_s = R(ψ₀), GR = 0, the thruster bandwidths.
        """
        R = _rotation(heading)
        M = R @ np.diag(self.mass) @ R.T
        return ManipulatorModel(
            M=0.5 * (M + M.T), Jc=np.eye(3), Ts=R, actuator_bandwidths=self.thruster_bandwidth
        )


@dataclass(frozen=True, kw_only=True)
class VehicleImpedanceController:
    """Controller 1 of §6.3: impedance control, scheduled in the X stiffness K_x.

    Attributes
    ----------
    heading : float
        ψ₀ of the design (rad).
    stiffness_x : ndarray, shape (n_schedule,)
        K_x of the scheduled designs (N/m), increasing.
    designs : tuple of ImpedanceDesign
        One design per K_x (seed 001, §5.3.3).
    feedforward : bool
        Whether the measured cable force is fed forward through G_d (eq. 5.1).
    """

    heading: float
    stiffness_x: NDArray
    designs: tuple[ImpedanceDesign, ...]
    feedforward: bool

    def gains(self, kx: float) -> tuple[NDArray, NDArray]:
        """(G, G_d) at K_x = ``kx`` (N/m), linearly interpolated between the designs.

        Parameters
        ----------
        kx : float
            X stiffness (N/m), clipped to the scheduled range.
        """
        grid = self.stiffness_x
        if grid.size == 1:
            i, s = 0, 0.0
        else:
            i = int(np.clip(np.searchsorted(grid, kx) - 1, 0, grid.size - 2))
            s = float(np.clip((kx - grid[i]) / (grid[i + 1] - grid[i]), 0.0, 1.0))
        lo, hi = self.designs[i], self.designs[min(i + 1, grid.size - 1)]
        G = (1 - s) * lo.G + s * hi.G
        Gd = (1 - s) * lo.Gd + s * hi.Gd if self.feedforward else np.zeros_like(lo.Gd)
        return G, Gd


def design_vehicle_impedance(
    vehicle: TetheredVehicle,
    *,
    heading: float,
    stiffness_x: ArrayLike,
    stiffness_y: float,
    stiffness_yaw: float,
    damping_ratio: float = 1.1,
    alpha: float = 3.0,
    feedforward: bool = True,
) -> VehicleImpedanceController:
    """Impedance controllers for a range of K_x (seed 001, §5.3.3, eq. 5.41).

    For each K_x the target is J = J_c⁻ᵀ M(Θ₀) J_c⁻¹ (eq. 5.41), K = diag(K_x, K_y, K_ψ) and
    C giving every mode of (J, K) the damping ratio ``damping_ratio``
    (:meth:`~compliant.impedance.TargetImpedance.from_damping_ratio`, app. B), re-chosen with
    K; the actuator poles are placed at −α λ_a (§5.4).

    Parameters
    ----------
    vehicle : TetheredVehicle
    heading : float
        ψ₀ (rad).
    stiffness_x : array_like, shape (n_schedule,)
        K_x values (N/m) to design at, positive, increasing (one value for a fixed K).
    stiffness_y : float
        K_y (N/m), > 0.
    stiffness_yaw : float
        K_ψ (N·m/rad), > 0.
    damping_ratio : float
        ζ of every target mode, > 0 (slightly above 1: slightly over-damped).
    alpha : float
        Actuator pole scale α, > 0.
    feedforward : bool
        Feed the measured cable force forward through G_d. With thruster dynamics in the
        model, eq. 5.41 makes G_d vanish only as the actuator poles go to −∞ (eq. D.23), so
        without it the static stiffness differs from K.

    Returns
    -------
    VehicleImpedanceController

    Raises
    ------
    ParameterError
        If a stiffness is not positive or the K_x grid is not increasing.
    """
    kx = np.atleast_1d(np.asarray(stiffness_x, dtype=float))
    if kx.ndim != 1 or not np.all(np.isfinite(kx)) or np.any(kx <= 0) or np.any(np.diff(kx) <= 0):
        raise ParameterError(
            f"stiffness_x must be positive and strictly increasing (N/m), got {kx.tolist()}"
        )
    for name, value in (("stiffness_y", stiffness_y), ("stiffness_yaw", stiffness_yaw)):
        if not (np.isfinite(value) and value > 0):
            raise ParameterError(f"{name} must be positive, got {value!r}")
    if isinstance(heading, bool) or not (
        isinstance(heading, int | float | np.floating) and np.isfinite(heading)
    ):
        raise ParameterError(f"heading must be a finite angle (rad), got {heading!r}")
    plant = vehicle.linear_model(heading)
    designs = []
    for k in kx:
        target = TargetImpedance.from_damping_ratio(
            J=plant.M, K=np.diag([k, stiffness_y, stiffness_yaw]), zeta=damping_ratio
        )
        designs.append(design_impedance_controller(plant, target, alpha=alpha))
    kx.setflags(write=False)
    return VehicleImpedanceController(
        heading=float(heading), stiffness_x=kx, designs=tuple(designs), feedforward=feedforward
    )


@dataclass(frozen=True, kw_only=True)
class VehiclePositioningController:
    """Controller 2 of §6.3: integrating positioning controller by LQG/LTR.

    The plant for the design is the linear model with an integrator in each input channel,
    states (Θ, Θ̇, T, w), input w̃ = ẇ, output Θ. The compensator K(s) = G (sI − A + BG +
    HC)⁻¹ H (eq. 7.4) acts on the position error, w̃ = −K(s)(Θ − Θ_ref); the thrust command
    is the integral w.

    Attributes
    ----------
    heading : float
        ψ₀ (rad).
    A, B, C : ndarray, shapes (12, 12), (12, 3), (3, 12)
        The augmented plant.
    G : ndarray, shape (3, 12)
        LQR state feedback.
    observer : LTRObserver
        The recovered observer (seed 001, §7.5).
    position_weight : float
        q of the LQR cost ∫ (q Θᵀ diag(M) Θ + w̃ᵀ w̃) dt that gives the bandwidth.
    crossover : float
        Frequency where σ_min of the loop G (sI − A)⁻¹ B crosses 1 (rad/s).
    """

    heading: float
    A: NDArray
    B: NDArray
    C: NDArray
    G: NDArray
    observer: LTRObserver
    position_weight: float
    crossover: float

    def compensator(self) -> control.StateSpace:
        """K(s), position error (m, m, rad) to thrust-command rate (N/s, N/s, N·m/s)."""
        return self.observer.compensator()


def _loop_crossover(A: NDArray, B: NDArray, G: NDArray) -> float:
    """Lowest frequency where σ_min(G (jωI − A)⁻¹ B) falls to 1 (rad/s).

    A 121-point log grid on [10⁻², 10⁴] rad/s brackets the first crossing, which bisection
    in log ω then locates to 10⁻⁶ relative.
    """
    n = A.shape[0]

    def sigma(w: NDArray) -> NDArray:
        pencil = 1j * w[:, None, None] * np.eye(n) - A
        L = G @ np.linalg.solve(pencil, np.broadcast_to(B, (w.size, *B.shape)))
        return np.linalg.svd(L, compute_uv=False)[:, -1]

    w = np.logspace(-2, 4, 121)
    below = np.flatnonzero(sigma(w) < 1.0)
    if below.size == 0 or below[0] == 0:
        return float(w[-1] if below.size == 0 else w[0])
    lo, hi = np.log(w[below[0] - 1]), np.log(w[below[0]])
    while hi - lo > 1e-6:
        mid = 0.5 * (lo + hi)
        if sigma(np.array([np.exp(mid)]))[0] < 1.0:
            hi = mid
        else:
            lo = mid
    return float(np.exp(0.5 * (lo + hi)))


def design_vehicle_positioning(
    vehicle: TetheredVehicle,
    *,
    heading: float,
    bandwidth: float = 2.0 * 2.0 * np.pi,
    observer_poles: ArrayLike | None = None,
) -> VehiclePositioningController:
    """LQG/LTR positioning controller with input integrators (seed 001, §6.3 and ch. 7).

    The LQR weight q on the positions is found by bisection (in log₁₀ q, to 10⁻³) so that
    σ_min of the state-feedback loop crosses 1 at ``bandwidth``; the observer places its poles at
    ``observer_poles`` with the left eigenvectors of eq. 7.41 (the plant with integrators has
    no finite transmission zeros, so all poles are free).

    Parameters
    ----------
    vehicle : TetheredVehicle
    heading : float
        ψ₀ (rad).
    bandwidth : float
        Target crossover of the loop at the plant input (rad/s), > 0; 2 Hz by default.
    observer_poles : array_like, shape (12,), optional
        Observer poles (rad/s), distinct, in the open left half-plane; by default 12 real
        poles from −5·ω_b to −8·ω_b, far beyond the crossover (§7.5).

    Returns
    -------
    VehiclePositioningController

    Raises
    ------
    ParameterError
        If the bandwidth is not positive or cannot be reached by the weight search.
    """
    if not (np.isfinite(bandwidth) and bandwidth > 0):
        raise ParameterError(f"bandwidth must be positive (rad/s), got {bandwidth!r}")
    plant = vehicle.linear_model(heading)
    n = plant.n
    A = np.zeros((4 * n, 4 * n))
    A[: 3 * n, : 3 * n] = plant.A
    A[: 3 * n, 3 * n :] = plant.B
    B = np.zeros((4 * n, n))
    B[3 * n :] = np.eye(n)
    C = np.zeros((n, 4 * n))
    C[:, :n] = np.eye(n)
    Q0 = np.zeros((4 * n, 4 * n))
    Q0[:n, :n] = np.diag(np.diag(plant.M))
    regular = 1e-9 * np.eye(4 * n)

    def feedback(log_q: float) -> NDArray:
        X = scipy.linalg.solve_continuous_are(A, B, 10.0**log_q * Q0 + regular, np.eye(n))
        return B.T @ X

    lo, hi = -4.0, 16.0
    if _loop_crossover(A, B, feedback(hi)) < bandwidth:
        raise ParameterError(f"no LQR weight reaches the bandwidth {bandwidth:.4g} rad/s")
    while hi - lo > 1e-3:  # the crossover grows like q^(1/6): 0.02 % in frequency
        mid = 0.5 * (lo + hi)
        if _loop_crossover(A, B, feedback(mid)) < bandwidth:
            lo = mid
        else:
            hi = mid
    G = feedback(hi)
    poles = (
        -bandwidth * np.linspace(5.0, 8.0, 4 * n)
        if observer_poles is None
        else np.asarray(observer_poles, dtype=complex)
    )
    observer = design_ltr_observer(A, B, C, G, poles)
    return VehiclePositioningController(
        heading=float(heading),
        A=A,
        B=B,
        C=C,
        G=G,
        observer=observer,
        position_weight=float(10.0**hi),
        crossover=_loop_crossover(A, B, G),
    )


class _VehiclePlant:
    """The vehicle, its cable and one of the two controllers, as a HybridSystem."""

    n_contacts = 1

    def __init__(
        self,
        vehicle: TetheredVehicle,
        controller: VehicleImpedanceController | VehiclePositioningController,
        command: Profile,
        stiffness: Profile | None,
        sample_time: float,
    ) -> None:
        self.v = vehicle
        self.controller = controller
        self.command = command
        self.stiffness = stiffness
        self.T = sample_time
        self.Minv = 1.0 / vehicle.mass
        self.limit = vehicle.thrust_limit
        self.anchor = (float(vehicle.anchor[0]), float(vehicle.anchor[1]))
        self.length = vehicle.cable_length
        self._gains: tuple[float, tuple[NDArray, NDArray]] | None = None
        if isinstance(controller, VehiclePositioningController):
            self.compensator = DiscreteSystem([controller.compensator()], sample_time)
            self.integral = np.zeros(3)

    # -- geometry ------------------------------------------------------------------------
    def _cable(self, x: NDArray) -> tuple[float, float, float, float, float, float]:
        """(e_x, e_y, ℓ, stretch, rate, ψ̇-free world speed along e) of the cable at state x.

        e is the unit vector from the anchor to the vehicle; the rate is ė·ṗ with ṗ = R₂ν.
        """
        c, s = math.cos(x[2]), math.sin(x[2])
        dx, dy = x[0] - self.anchor[0], x[1] - self.anchor[1]
        length = math.hypot(dx, dy)
        ex, ey = dx / length, dy / length
        px, py = c * x[3] - s * x[4], s * x[3] + c * x[4]
        return ex, ey, length, length - self.length, ex * px + ey * py, c

    def _tension(self, x: NDArray) -> tuple[float, float, float]:
        """(tension, e_x, e_y) with the cable law applied unclipped (the active mode)."""
        ex, ey, _, stretch, rate, _ = self._cable(x)
        return float(self.v.cable.force(stretch, rate)[0]), ex, ey

    def cable_force(self, x: NDArray, active: bool) -> NDArray:
        """World force (N, N) and moment (0) of the cable on the vehicle."""
        if not active:
            return np.zeros(3)
        tension, ex, ey = self._tension(x)
        return np.array([-tension * ex, -tension * ey, 0.0])

    # -- HybridSystem ---------------------------------------------------------------------
    def activations(self, t: float, x: NDArray, hold: NDArray) -> NDArray:
        _, _, _, stretch, rate, _ = self._cable(x)
        return np.atleast_1d(self.v.cable.activation(stretch, rate))

    def derivative(self, t: float, x: NDArray, hold: NDArray, active: NDArray) -> NDArray:
        m, Minv = self.v.mass, self.Minv
        u, v, r = x[3], x[4], x[5]
        c, s = math.cos(x[2]), math.sin(x[2])
        fx = fy = 0.0
        if active[0]:
            tension, ex, ey = self._tension(x)
            fx, fy = -tension * ex, -tension * ey
        out = np.empty(9)
        out[0] = c * u - s * v
        out[1] = s * u + c * v
        out[2] = r
        out[3:6] = x[6:9] - self.v.drag * np.abs(x[3:6]) * x[3:6]
        out[3] += c * fx + s * fy + m[1] * v * r
        out[4] += -s * fx + c * fy - m[0] * u * r
        out[5] -= (m[1] - m[0]) * u * v
        out[3:6] *= Minv
        command = np.minimum(np.maximum(hold, -self.limit), self.limit)
        out[6:9] = self.v.thruster_bandwidth * (command - x[6:9])
        return out

    def jacobian(self, t: float, x: NDArray, hold: NDArray, active: NDArray) -> NDArray:
        m = self.v.mass
        u, v, r = x[3:6]
        c, s = np.cos(x[2]), np.sin(x[2])
        A = np.zeros((9, 9))
        A[0, 2], A[1, 2] = -s * u - c * v, c * u - s * v
        A[0, 3], A[0, 4], A[1, 3], A[1, 4], A[2, 5] = c, -s, s, c, 1.0
        dcor = np.array(
            [
                [0.0, -m[1] * r, -m[1] * v],
                [m[0] * r, 0.0, m[0] * u],
                [(m[1] - m[0]) * v, (m[1] - m[0]) * u, 0.0],
            ]
        )
        A[3:6, 3:6] = -self.Minv[:, None] * (dcor + np.diag(2.0 * self.v.drag * np.abs(x[3:6])))
        A[3:6, 6:9] = np.diag(self.Minv)
        if active[0]:
            ex, ey, length, stretch, rate, _ = self._cable(x)
            e = np.array([ex, ey])
            R2 = np.array([[c, -s], [s, c]])
            pdot = R2 @ x[3:5]
            tension, dT_ds, dT_drate = (float(a) for a in self.v.cable.force(stretch, rate))
            P = (np.eye(2) - np.outer(e, e)) / length
            drate_dp = P @ pdot
            dF_dp = -dT_ds * np.outer(e, e) - dT_drate * np.outer(e, drate_dp) - tension * P
            dF_dpdot = -dT_drate * np.outer(e, e)
            F = -tension * e
            dR2T = np.array([[-s, c], [-c, -s]])  # d(R₂ᵀ)/dψ
            dpdot_dpsi = np.array([[-s, -c], [c, -s]]) @ x[3:5]
            A[3:5, 0:2] = self.Minv[:2, None] * (R2.T @ dF_dp)
            A[3:5, 2] = self.Minv[:2] * (dR2T @ F + R2.T @ dF_dpdot @ dpdot_dpsi)
            A[3:5, 3:5] += self.Minv[:2, None] * (R2.T @ dF_dpdot @ R2)
        A[6:9, 6:9] = -np.diag(self.v.thruster_bandwidth)
        return A

    def sample(self, k: int, t: float, x: NDArray) -> NDArray:
        reference = self.command(t)
        error = x[:3] - reference
        if isinstance(self.controller, VehiclePositioningController):
            rate = -self.compensator.step(error)
            u = self.integral.copy()
            self.integral = self.integral + self.T * rate
            return u
        kx = (
            float(self.stiffness(t))
            if self.stiffness is not None
            else float(self.controller.stiffness_x[0])
        )
        if self._gains is None or self._gains[0] != kx:
            self._gains = (kx, self.controller.gains(kx))
        G, Gd = self._gains[1]
        c, s = math.cos(x[2]), math.sin(x[2])
        velocity = np.array([c * x[3] - s * x[4], s * x[3] + c * x[4], x[5]])
        load = self.cable_force(x, self.activations(t, x, np.zeros(3))[0] > 0)
        return -G @ np.concatenate([error, velocity, x[6:9]]) + Gd @ load

    def stop_reason(self, t: float, x: NDArray) -> str:
        return ""


@dataclass(frozen=True, kw_only=True)
class VehicleRun:
    """A simulated run of the tethered vehicle.

    Attributes
    ----------
    data : xarray.Dataset
        Time series (SI): ``position`` (x, y in m; heading in rad, dims axis),
        ``velocity`` (body u, v in m/s, r in rad/s), ``thrust`` and ``thrust_command``
        (N, N, N·m), ``command`` (the reference, as ``position``), ``tension`` (N),
        ``stretch`` (m), ``stiffness_x`` (N/m, impedance control only).
    events : tuple of EventRecord
        Cable onsets (becoming taut) and releases.
    controller : VehicleImpedanceController or VehiclePositioningController
    """

    data: xr.Dataset
    events: tuple[EventRecord, ...]
    controller: VehicleImpedanceController | VehiclePositioningController


def simulate_tethered_vehicle(
    vehicle: TetheredVehicle,
    controller: VehicleImpedanceController | VehiclePositioningController,
    command: Profile,
    *,
    duration: float,
    stiffness: Profile | None = None,
    initial_position: ArrayLike = (FOOT, 0.0, 0.0),
    sample_time: float = 0.01,
    substeps: int = 1,
    relinearize_every: int = 5,
) -> VehicleRun:
    """Simulate the vehicle from rest under one of the two controllers.

    Parameters
    ----------
    vehicle : TetheredVehicle
    controller : VehicleImpedanceController or VehiclePositioningController
    command : Profile
        Reference (x (m), y (m), ψ (rad)) over time, three channels.
    duration : float
        Simulated time (s), > 0.
    stiffness : Profile, optional
        K_x over time (N/m) for the impedance controller; its first design's K_x if omitted.
    initial_position : array_like, shape (3,)
        (x (m), y (m), ψ (rad)) at t = 0, the vehicle at rest with zero thrust.
    sample_time : float
        Controller period (s), > 0.
    substeps : int
        Integration steps per sample, ≥ 1.
    relinearize_every : int
        Steps between Jacobian updates, ≥ 1.

    Returns
    -------
    VehicleRun

    Raises
    ------
    InputTypeError
        If ``controller`` or ``command`` is of the wrong kind.
    ShapeError
        If ``command`` does not have three channels or ``initial_position`` three entries.
    """
    if not isinstance(controller, VehicleImpedanceController | VehiclePositioningController):
        raise InputTypeError(
            f"controller must be a vehicle impedance or positioning controller, got "
            f"{type(controller).__name__}"
        )
    if not isinstance(command, Profile) or command.values.shape[1:] != (3,):
        raise ShapeError("command must be a Profile with three channels (x, y, heading)")
    x0 = np.zeros(9)
    p0 = np.asarray(initial_position, dtype=float)
    if p0.shape != (3,):
        raise ShapeError(f"initial_position must have 3 entries, got shape {p0.shape}")
    x0[:3] = p0
    plant = _VehiclePlant(vehicle, controller, command, stiffness, sample_time)
    settings = IntegratorSettings(
        sample_time=sample_time, substeps=substeps, relinearize_every=relinearize_every
    )
    traj = integrate(plant, x0, duration, settings)
    X, t = traj.state, traj.time
    stretch = (
        np.hypot(X[:, 0] - vehicle.anchor[0], X[:, 1] - vehicle.anchor[1]) - vehicle.cable_length
    )
    e = (X[:, :2] - vehicle.anchor) / (stretch + vehicle.cable_length)[:, None]
    c, s = np.cos(X[:, 2]), np.sin(X[:, 2])
    rate = e[:, 0] * (c * X[:, 3] - s * X[:, 4]) + e[:, 1] * (s * X[:, 3] + c * X[:, 4])
    tension = contact_force(vehicle.cable, stretch, rate)
    variables = {
        "position": (("axis",), X[:, :3], "m, m, rad", "position x, y and heading ψ"),
        "velocity": (("axis",), X[:, 3:6], "m/s, m/s, rad/s", "body velocity u, v, r"),
        "thrust": (("axis",), X[:, 6:9], "N, N, N·m", "thrust (surge, sway, yaw)"),
        "thrust_command": (
            ("axis",),
            np.clip(traj.hold, -vehicle.thrust_limit, vehicle.thrust_limit),
            "N, N, N·m",
            "saturated thrust command",
        ),
        "command": (("axis",), command(t), "m, m, rad", "reference x, y and heading"),
        "tension": ((), tension, "N", "cable tension"),
        "stretch": ((), stretch, "m", "cable stretch beyond its slack length"),
    }
    if isinstance(controller, VehicleImpedanceController):
        kx = stiffness(t) if stiffness is not None else np.full(t.size, controller.stiffness_x[0])
        variables["stiffness_x"] = ((), kx, "N/m", "target stiffness K_x")
    data = time_series(
        t,
        variables,
        coords={"axis": ["x", "y", "heading"]},
        attrs={
            "controller": type(controller).__name__,
            "sample_time_s": sample_time,
            "substeps": substeps,
            "cable_length_m": vehicle.cable_length,
            "cable_onsets": sum(ev.onset for ev in traj.events),
        },
    )
    return VehicleRun(data=data, events=traj.events, controller=controller)


def sampled_contact_eigenvalue(
    vehicle: TetheredVehicle,
    controller: VehicleImpedanceController | VehiclePositioningController,
    sample_time: float,
) -> complex:
    """Least stable eigenvalue of the sampled loop with the cable taut and linearized.

    The cable is replaced by its linearization along the world X axis (stiffness k and
    damping c of its law); the plant (4.18) is discretized exactly with a zero-order hold,
    the controller as it runs (the positioning compensator by Tustin, the integrators by
    forward Euler; the impedance law statically, with the cable force it measures). The
    eigenvalue z of largest modulus is returned as s = ln(z)/T: Re s > 0 means the taut
    loop is unstable and only the cable's going slack can bound the motion.

    Parameters
    ----------
    vehicle : TetheredVehicle
    controller : VehicleImpedanceController or VehiclePositioningController
        The impedance controller is taken at its first scheduled K_x.
    sample_time : float
        Controller period T (s), > 0.

    Returns
    -------
    complex
        s (1/s) of the least stable sampled mode.
    """
    heading = controller.heading
    plant = vehicle.linear_model(heading)
    law = vehicle.cable
    k = law.stiffness
    c = float(law.force(0.0, 1.0)[2])
    Kc, Cc = np.zeros((3, 3)), np.zeros((3, 3))
    Kc[0, 0], Cc[0, 0] = k, c
    A = plant.A.copy()
    Minv = np.linalg.inv(plant.M)
    A[3:6, 0:3] -= Minv @ Kc
    A[3:6, 3:6] -= Minv @ Cc
    Ad, Bd = zero_order_hold(A, plant.B, sample_time)
    Cd = plant.C
    if isinstance(controller, VehicleImpedanceController):
        G, Gd = controller.gains(float(controller.stiffness_x[0]))
        load = np.hstack([-Kc, -Cc, np.zeros((3, 3))])  # D = −K_c Δp − C_c Δṗ
        Acl = Ad - Bd @ (G - Gd @ load)
    else:
        K = DiscreteSystem([controller.compensator()], sample_time)
        n, nk = Ad.shape[0], K.A.shape[0]
        Acl = np.zeros((n + nk + 3, n + nk + 3))
        Acl[:n, :n], Acl[:n, n + nk :] = Ad, Bd
        Acl[n : n + nk, :n], Acl[n : n + nk, n : n + nk] = K.B @ Cd, K.A
        Acl[n + nk :, :n] = -sample_time * K.D @ Cd
        Acl[n + nk :, n : n + nk] = -sample_time * K.C
        Acl[n + nk :, n + nk :] = np.eye(3)
    z = np.linalg.eigvals(Acl)
    worst = z[np.argmax(np.abs(z))]
    return complex(np.log(complex(worst)) / sample_time)


@dataclass(frozen=True, kw_only=True)
class TensionRegion:
    """One region of Fig. 6-13 with its steady cable tension.

    Attributes
    ----------
    name : str
        "region 1" … "region 4".
    window : tuple of float
        (start, end) of the averaging window at the region's end (s).
    expected : float
        K_x × (command − cable length), the target's static tension (N); 0 in region 1.
    measured : float
        Mean simulated tension in the window (N).
    """

    name: str
    window: tuple[float, float]
    expected: float
    measured: float

    @property
    def relative_error(self) -> float:
        """|measured − expected| / expected (NaN where nothing is expected)."""
        return abs(self.measured - self.expected) / self.expected if self.expected else float("nan")


@dataclass(frozen=True, kw_only=True)
class CableTensionScenario:
    """Fig. 6-13: the vehicle under impedance control, pulled against its cable.

    Attributes
    ----------
    run : VehicleRun
    regions : tuple of TensionRegion
        Regions 1–4: approach (no tension), K_x = 10 lbf/ft with the command 3 ft beyond
        the cable, K_x ramped to 20 lbf/ft, command back at the cable length.
    impact_peak : float
        Largest tension (N), at the impact that ends region 1.
    static_stiffness_without_feedforward : float
        The X stiffness (N/m) the same state feedback gives without the force feedforward
        G_d, from its static compliance (the design target is K_x = 10 lbf/ft).
    contact_eigenvalue : complex
        :func:`sampled_contact_eigenvalue` of the controller (1/s).
    """

    run: VehicleRun
    regions: tuple[TensionRegion, ...]
    impact_peak: float
    static_stiffness_without_feedforward: float
    contact_eigenvalue: complex


def _recon_heading() -> float:
    return float(np.deg2rad(30.0))


def cable_tension_scenario(
    vehicle: TetheredVehicle | None = None,
    *,
    heading: float | None = None,
    sample_time: float = 0.01,
    substeps: int = 1,
    relinearize_every: int = 5,
) -> CableTensionScenario:
    """Run Fig. 6-13 (seed 001, §6.3, regions 1–4) with impedance control.

    Target K = diag(K_x, 200 lbf/ft, 200 lbf·ft/rad), J from eq. 5.41 at the heading,
    every mode damped at ζ = 1.1, actuator poles at −3 λ_a, the measured cable force fed
    forward. The command moves from 1 ft (cable slack, 3 ft long) to 6 ft over 5–30 s;
    K_x = 10 lbf/ft ramps to 20 lbf/ft over 60–80 s (the gains scheduled over 11 designs);
    the command returns to 3 ft over 100–110 s; 140 s in all.

    Parameters
    ----------
    vehicle : TetheredVehicle, optional
        :meth:`TetheredVehicle.recon` by default.
    heading : float, optional
        ψ₀ (rad) held throughout; 30° by default, so that J (5.41) is not diagonal in the
        world axes.
    sample_time : float
        Controller period (s).
    substeps : int
        Integration steps per sample.
    relinearize_every : int
        Steps between Jacobian updates.

    Returns
    -------
    CableTensionScenario
    """
    vehicle = TetheredVehicle.recon() if vehicle is None else vehicle
    psi = _recon_heading() if heading is None else float(heading)
    k0, k1 = 10.0 * LBF_PER_FT, 20.0 * LBF_PER_FT
    controller = design_vehicle_impedance(
        vehicle,
        heading=psi,
        stiffness_x=np.linspace(k0, k1, 11),
        stiffness_y=200.0 * LBF_PER_FT,
        stiffness_yaw=200.0 * POUND_FORCE * FOOT,
    )
    L = vehicle.cable_length + vehicle.anchor[0]
    start, beyond = L - 2.0 * FOOT, L + 3.0 * FOOT
    command = Profile(
        times=[0.0, 5.0, 30.0, 100.0, 110.0],
        values=[[v, vehicle.anchor[1], psi] for v in (start, start, beyond, beyond, L)],
    )
    stiffness = Profile(times=[60.0, 80.0], values=[k0, k1])
    run = simulate_tethered_vehicle(
        vehicle,
        controller,
        command,
        duration=140.0,
        stiffness=stiffness,
        initial_position=(start, vehicle.anchor[1], psi),
        sample_time=sample_time,
        substeps=substeps,
        relinearize_every=relinearize_every,
    )
    t, tension = run.data.time.values, run.data.tension.values
    offset = beyond - L
    regions = []
    for name, window, expected in (
        ("region 1", (0.0, 15.0), 0.0),
        ("region 2", (50.0, 60.0), k0 * offset),
        ("region 3", (90.0, 100.0), k1 * offset),
        ("region 4", (130.0, 140.0), 0.0),
    ):
        inside = (t >= window[0]) & (t <= window[1])
        regions.append(
            TensionRegion(
                name=name, window=window, expected=expected, measured=float(tension[inside].mean())
            )
        )
    free = controller.designs[0].without_feedforward().closed_loop().dcgain()
    return CableTensionScenario(
        run=run,
        regions=tuple(regions),
        impact_peak=float(tension[t < 50.0].max()),
        static_stiffness_without_feedforward=float(1.0 / free[0, 0]),
        contact_eigenvalue=sampled_contact_eigenvalue(vehicle, controller, sample_time),
    )


@dataclass(frozen=True, kw_only=True)
class PositioningScenario:
    """Fig. 6-14: the vehicle under the integrating positioning controller meets its cable.

    Attributes
    ----------
    run : VehicleRun
        Command ramped to ``offset`` beyond the cable's slack length and held.
    offset : float
        Command beyond the slack length (m).
    window : tuple of float
        (start, end) of the measurement window (s): the last 40 s of the run.
    sway_cycle : LimitCycle
        The vehicle's Y position (m): it swings about the anchor on the taut cable.
    surge_amplitude : float
        Half peak-to-peak of the X position in the window (m): the cable slackens and is
        re-tensioned once per cycle.
    tension_range : tuple of float
        (min, max) tension in the window (N).
    onsets_per_second : float
        Cable onsets (becoming taut) per second in the window.
    contact_eigenvalue : complex
        :func:`sampled_contact_eigenvalue` of the controller (1/s): Re > 0, the sampled loop
        with the taut cable is unstable.
    beyond : VehicleRun
        The same controller with the command of Fig. 6-13 (3 ft beyond the cable).
    beyond_tension : float
        Mean tension over the last 10 s of ``beyond`` (N): the integrators wind up into
        thruster saturation and the vehicle rests on the cable.
    """

    run: VehicleRun
    offset: float
    window: tuple[float, float]
    sway_cycle: LimitCycle
    surge_amplitude: float
    tension_range: tuple[float, float]
    onsets_per_second: float
    contact_eigenvalue: complex
    beyond: VehicleRun
    beyond_tension: float


def _positioning_run(
    vehicle: TetheredVehicle,
    controller: VehiclePositioningController,
    final: float,
    length: float,
    sample_time: float,
    substeps: int = 1,
    relinearize_every: int = 5,
) -> VehicleRun:
    """The command of Fig. 6-14: from 1 ft to ``final`` over 5–20 s (x, m), then held."""
    L = vehicle.cable_length + vehicle.anchor[0]
    start, y, psi = L - 2.0 * FOOT, float(vehicle.anchor[1]), controller.heading
    command = Profile(
        times=[0.0, 5.0, 20.0], values=[[start, y, psi], [start, y, psi], [final, y, psi]]
    )
    return simulate_tethered_vehicle(
        vehicle,
        controller,
        command,
        duration=length,
        initial_position=(start, y, psi),
        sample_time=sample_time,
        substeps=substeps,
        relinearize_every=relinearize_every,
    )


def positioning_scenario(
    vehicle: TetheredVehicle | None = None,
    *,
    heading: float | None = None,
    offset: float = 0.01,
    sample_time: float = 0.01,
    substeps: int = 1,
    relinearize_every: int = 5,
    duration: float = 100.0,
) -> PositioningScenario:
    """Run Fig. 6-14 (seed 001, §6.3) with the 2 Hz integrating LQG/LTR controller.

    The command ramps from 1 ft to ``offset`` beyond the cable's slack length over 5–20 s
    and is held (region 1: free approach; region 2: on the cable). With the cable that stiff
    the vehicle cannot reach it: the X integrators wind up into thruster saturation, the
    controller loses its grip on the sway the taut cable leaves free, and the vehicle falls
    into a limit cycle (a swing about the anchor, with the cable slackening and snapping
    taut once per period). A second run takes the command of Fig. 6-13 to 3 ft beyond the
    cable, where the vehicle simply rests on it at full thrust.

    Parameters
    ----------
    vehicle : TetheredVehicle, optional
        :meth:`TetheredVehicle.recon` by default.
    heading : float, optional
        ψ₀ (rad); 30° by default.
    offset : float
        Command beyond the slack length (m), > 0; 1 cm by default.
    sample_time : float
        Controller period (s).
    substeps : int
        Integration steps per sample.
    relinearize_every : int
        Steps between Jacobian updates.
    duration : float
        Length of the first run (s), > 60; measured over its last 40 s. The second run
        lasts 60 s.

    Returns
    -------
    PositioningScenario
    """
    if not duration > 60.0:
        raise ParameterError(f"duration must exceed 60 s, got {duration!r}")
    if not (np.isfinite(offset) and offset > 0):
        raise ParameterError(f"offset must be positive (m), got {offset!r}")
    vehicle = TetheredVehicle.recon() if vehicle is None else vehicle
    psi = _recon_heading() if heading is None else float(heading)
    controller = design_vehicle_positioning(vehicle, heading=psi)
    L = vehicle.cable_length + vehicle.anchor[0]

    def run_to(final: float, length: float) -> VehicleRun:
        return _positioning_run(
            vehicle, controller, final, length, sample_time, substeps, relinearize_every
        )

    run, beyond = run_to(L + offset, duration), run_to(L + 3.0 * FOOT, 60.0)
    window = (duration - 40.0, duration)
    t, tension = run.data.time.values, run.data.tension.values
    inside = t >= window[0]
    onsets = sum(ev.onset and ev.time >= window[0] for ev in run.events)
    tb = beyond.data.time.values
    position = run.data.position.values
    return PositioningScenario(
        run=run,
        offset=float(offset),
        window=window,
        sway_cycle=limit_cycle(t, position[:, 1], window),
        surge_amplitude=residual_amplitude(t, position[:, 0], window),
        tension_range=(float(tension[inside].min()), float(tension[inside].max())),
        onsets_per_second=onsets / (window[1] - window[0]),
        contact_eigenvalue=sampled_contact_eigenvalue(vehicle, controller, sample_time),
        beyond=beyond,
        beyond_tension=float(beyond.data.tension.values[tb >= 50.0].mean()),
    )


#: Residual amplitude (m) of x or y on the measurement window below which a run of the
#: positioning controller counts as settled: a tenth of the 1 cm the command lies beyond the
#: cable.
SETTLED_BOUND = 1e-3
#: Relative deviation of the period (and, doubled, of the amplitude) within which an ablated
#: run repeats the nominal run's cycle.
SAME_CYCLE = 0.1


@dataclass(frozen=True, kw_only=True)
class AblatedRun:
    """One run of the positioning scenario with a suspected cause of its cycle changed.

    Attributes
    ----------
    name : str
        What was changed ("as simulated" for the nominal run).
    sample_time : float
        Controller period (s).
    saturation : bool
        Whether the thrusts saturate at the vehicle's limits.
    contact_eigenvalue : complex
        :func:`sampled_contact_eigenvalue` at this sample time (1/s).
    sway, surge : LimitCycle
        The Y and X positions over the last 40 s (:func:`~compliant.simulate.metrics.limit_cycle`).
    sway_residual, surge_residual : float
        Half peak-to-peak of Y and X over the same window (m).
    tension_range : tuple of float
        (min, max) cable tension over the window (N).
    """

    name: str
    sample_time: float
    saturation: bool
    contact_eigenvalue: complex
    sway: LimitCycle
    surge: LimitCycle
    sway_residual: float
    surge_residual: float
    tension_range: tuple[float, float]

    @property
    def settled(self) -> bool:
        """Both residuals at most :data:`SETTLED_BOUND`."""
        return max(self.sway_residual, self.surge_residual) <= SETTLED_BOUND

    @property
    def taut_loop_stable(self) -> bool:
        """Whether the sampled loop with the taut cable is stable (Re s < 0)."""
        return self.contact_eigenvalue.real < 0.0

    def repeats(self, other: AblatedRun) -> bool:
        """Whether this run shows ``other``'s sway cycle: neither settled, the periods within
        :data:`SAME_CYCLE` and the amplitudes within twice that of each other."""
        a, b = self.sway, other.sway
        return (
            not self.settled
            and not other.settled
            and abs(a.period - b.period) <= SAME_CYCLE * b.period
            and abs(a.amplitude - b.amplitude) <= 2.0 * SAME_CYCLE * b.amplitude
        )

    def describe(self) -> str:
        """The measured motion in words and numbers."""
        if self.settled:
            return (
                f"settled (x, y residuals {1e3 * self.surge_residual:.2g}, "
                f"{1e3 * self.sway_residual:.2g} mm ≤ {1e3 * SETTLED_BOUND:g} mm)"
            )
        main, name = (
            (self.sway, "sway")
            if self.sway_residual >= self.surge_residual
            else (self.surge, "surge")
        )
        return (
            f"{name} cycle of period {main.period:.3g} s, amplitude {1e3 * main.amplitude:.3g} mm "
            f"(sway {1e3 * self.sway_residual:.3g} mm, surge {1e3 * self.surge_residual:.3g} mm)"
        )


@dataclass(frozen=True, kw_only=True)
class LimitCycleAblation:
    """The positioning scenario's limit cycle with each suspected cause removed.

    Two causes are tested: the sampled loop with the taut cable being unstable at 100 Hz
    (changed by sampling at 200 Hz, where it is stable), and the thrust saturation into which
    the integrators wind up (removed). A cause is *needed* for the cycle if the cycle is gone
    in every run without it; it is *not needed* if the cycle reappears in a run without it.

    Attributes
    ----------
    runs : tuple of AblatedRun
        As simulated; at 200 Hz; without saturation; without saturation at 200 Hz.
    unstable_taut_loop_needed, saturation_needed : bool
        Whether each cause is needed for the nominal cycle by the rule above.
    """

    runs: tuple[AblatedRun, ...]
    unstable_taut_loop_needed: bool
    saturation_needed: bool

    def cause(self) -> str:
        """The cause the runs support, as text computed from them."""
        nominal = self.runs[0]
        free = [r for r in self.runs[1:] if not r.saturation]
        stable = [r for r in self.runs[1:] if r.saturation and r.taut_loop_stable]

        def listing(runs: list[AblatedRun]) -> str:
            return "; ".join(
                f"{r.name} (s = {r.contact_eigenvalue.real:.3f} {r.contact_eigenvalue.imag:+.1f}j"
                f" 1/s, {'stable' if r.taut_loop_stable else 'unstable'}): {r.describe()}"
                for r in runs
            )

        causes = {
            "the thrust saturation": (self.saturation_needed, free),
            "an unstable sampled loop with the taut cable": (
                self.unstable_taut_loop_needed,
                stable,
            ),
        }
        needed = [name for name, (need, _) in causes.items() if need]
        lines = [
            f"The nominal {nominal.describe()} needs "
            + (" and ".join(needed) if needed else "neither tested cause alone")
            + "."
        ]
        for name, (need, runs) in causes.items():
            verdict = "needed: the cycle is gone" if need else "not needed: the cycle reappears"
            lines.append(f"Without {name} — {verdict} ({listing(runs)}).")
        return " ".join(lines)


def limit_cycle_ablation(
    vehicle: TetheredVehicle | None = None,
    *,
    heading: float | None = None,
    offset: float = 0.01,
    duration: float = 100.0,
    fast_sample_time: float = 0.005,
) -> LimitCycleAblation:
    """Run the positioning scenario (first run) with its suspected causes changed.

    Parameters
    ----------
    vehicle : TetheredVehicle, optional
        :meth:`TetheredVehicle.recon` by default.
    heading : float, optional
        ψ₀ (rad); 30° by default.
    offset : float
        Command beyond the slack length (m), > 0.
    duration : float
        Length of each run (s), > 60; measured over its last 40 s.
    fast_sample_time : float
        The shorter controller period (s), below the nominal 0.01 s.

    Returns
    -------
    LimitCycleAblation
    """
    if not duration > 60.0:
        raise ParameterError(f"duration must exceed 60 s, got {duration!r}")
    if not (np.isfinite(fast_sample_time) and 0 < fast_sample_time < 0.01):
        raise ParameterError(f"fast_sample_time must lie in (0, 0.01) s, got {fast_sample_time!r}")
    vehicle = TetheredVehicle.recon() if vehicle is None else vehicle
    psi = _recon_heading() if heading is None else float(heading)
    controller = design_vehicle_positioning(vehicle, heading=psi)
    free = replace(vehicle, thrust_limit=np.full(3, np.inf))
    window = (duration - 40.0, duration)
    runs = []
    for name, plant, T in (
        ("as simulated", vehicle, 0.01),
        (f"{1 / fast_sample_time:.0f} Hz sampling", vehicle, fast_sample_time),
        ("no thrust saturation", free, 0.01),
        (f"no thrust saturation, {1 / fast_sample_time:.0f} Hz", free, fast_sample_time),
    ):
        run = _positioning_run(
            plant, controller, plant.cable_length + plant.anchor[0] + offset, duration, T
        )
        t, position = run.data.time.values, run.data.position.values
        tension = run.data.tension.values[t >= window[0]]
        runs.append(
            AblatedRun(
                name=name,
                sample_time=T,
                saturation=bool(np.all(np.isfinite(plant.thrust_limit))),
                contact_eigenvalue=sampled_contact_eigenvalue(plant, controller, T),
                sway=limit_cycle(t, position[:, 1], window),
                surge=limit_cycle(t, position[:, 0], window),
                sway_residual=residual_amplitude(t, position[:, 1], window),
                surge_residual=residual_amplitude(t, position[:, 0], window),
                tension_range=(float(tension.min()), float(tension.max())),
            )
        )
    nominal = runs[0]
    stable = [r for r in runs[1:] if r.taut_loop_stable and r.saturation]
    unsaturated = [r for r in runs[1:] if not r.saturation]
    return LimitCycleAblation(
        runs=tuple(runs),
        unstable_taut_loop_needed=bool(stable) and not any(r.repeats(nominal) for r in stable),
        saturation_needed=bool(unsaturated) and not any(r.repeats(nominal) for r in unsaturated),
    )
