"""Regulator structures mapping a measured force (N) to a desired velocity (m/s).

The regulators G_o and G_e of the bilateral loop (seed 000, Fig. 2.3 and §2.5.2) are SISO
rational transfer functions. Their parameters may be arrays that broadcast together, so one
object holds a whole parameter grid: every response has the grid's shape ``batch_shape``
followed by the frequency axis.

A new structure is a frozen dataclass that subclasses :class:`Regulator`, validates its
parameters in ``__post_init__`` and implements ``_num_den`` (numerator and denominator
coefficients, highest power first, along a trailing axis). Responses, the Tustin
discretization, the DC gain, scaling, grid indexing and the state space come from the base
class. A python-control ``TransferFunction`` or ``StateSpace`` becomes a
:class:`RationalRegulator` through :func:`as_regulator`.

Parameters are physical: gains are ≥ 0 (a positive force commands a velocity in its own
direction, seed 000, eq. 2.29), time constants and corner frequencies ≥ 0, and a regulator
has no pole in the open right half-plane.
"""

from __future__ import annotations

import dataclasses
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar, Self

import numpy as np
from numpy.typing import ArrayLike, NDArray

from compliant._lti import is_lti
from compliant._rational_kernel import rational_on_grid
from compliant._validation import frequency_grid
from compliant.errors import (
    ImproperRegulatorError,
    InputTypeError,
    ParameterError,
    ShapeError,
    UnsupportedModelError,
)

if TYPE_CHECKING:
    import control

__all__ = [
    "PI",
    "Admittance",
    "LeadLag",
    "RationalRegulator",
    "RealizationGroup",
    "Regulator",
    "as_regulator",
]

#: A denominator root p is in the open right half-plane when Re p > UNSTABLE_POLE_RTOL · max|p|.
UNSTABLE_POLE_RTOL = 1e-9
#: A python-control system's feedthrough D is dropped when |D| ≤ FEEDTHROUGH_RTOL times the
#: peak gain of its strictly proper part (a D of rounding size, e.g. 5e-16).
FEEDTHROUGH_RTOL = 1e-10


def _parameter(name: str, value: ArrayLike, *, nonnegative: bool = False) -> NDArray:
    """Return ``value`` as a finite real float array, optionally required to be ≥ 0."""
    arr = np.asarray(value)
    if np.iscomplexobj(arr):
        raise ParameterError(f"{name} must be real, got {value!r}")
    try:
        arr = arr.astype(float)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a real number or array, got {value!r}") from None
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"{name} must be finite, got {value!r}")
    if nonnegative and np.any(arr < 0):
        raise ParameterError(f"{name} must be >= 0, got {value!r}")
    return arr


def _scalar(name: str, value: float) -> float:
    """Return ``value`` as a finite real float."""
    arr = _parameter(name, value)
    if arr.ndim != 0:
        raise ParameterError(f"{name} must be a scalar, got shape {arr.shape}")
    return float(arr)


def _stack(*coefficients: NDArray) -> NDArray:
    """Stack broadcast coefficient arrays along a new trailing axis."""
    return np.stack(np.broadcast_arrays(*coefficients), axis=-1)


def _lowest_term(coefficients: NDArray) -> tuple[NDArray, NDArray]:
    """Order and coefficient of the lowest-order non-zero term of each polynomial (..., n + 1).

    A zero polynomial gets order n + 1 (above every other) and coefficient 0.
    """
    ascending = coefficients[..., ::-1]
    nonzero = ascending != 0
    order = np.where(nonzero.any(axis=-1), nonzero.argmax(axis=-1), ascending.shape[-1])
    index = np.minimum(order, ascending.shape[-1] - 1)[..., None]
    return order, np.take_along_axis(ascending, index, axis=-1)[..., 0]


def _degree(den: NDArray) -> NDArray:
    """Degree of each denominator row (P, n): the position of its first non-zero entry."""
    return den.shape[-1] - 1 - np.argmax(den != 0, axis=-1)


def _canonical(num: NDArray, den: NDArray, r: int) -> tuple[NDArray, NDArray, NDArray]:
    """Monic denominators and output rows of the controllable canonical form, degree r.

    For G = b(s)/a(s) with a monic of degree r (a₀ = 1) and b padded to r + 1 coefficients,
    ẋ = A x + e₁ u with first row of A −(a₁ … a_r) and ones below the diagonal, and
    y = (b₁ − b₀ a₁, …, b_r − b₀ a_r) x + b₀ u.

    Parameters
    ----------
    num, den : ndarray, shapes (P, n_num), (P, n_den)
        Rows of degree r (den) and at most r (num), highest power first.

    Returns
    -------
    a : ndarray, shape (P, r)
        a₁ … a_r.
    C : ndarray, shape (P, r)
    D : ndarray, shape (P,)
    """
    lead = den[:, den.shape[-1] - 1 - r]
    a = den[:, den.shape[-1] - 1 - r :] / lead[:, None]
    b = np.zeros((num.shape[0], r + 1))
    keep = min(num.shape[-1], r + 1)
    b[:, r + 1 - keep :] = num[:, num.shape[-1] - keep :]
    b = b / lead[:, None]
    return a[:, 1:], b[:, 1:] - b[:, :1] * a[:, 1:], b[:, 0]


def _companion(a: NDArray) -> NDArray:
    """Companion matrices (U, r, r) of monic denominators with lower coefficients a (U, r)."""
    U, r = a.shape
    A = np.zeros((U, r, r))
    if r:
        A[:, 0, :] = -a
    if r > 1:
        A[:, np.arange(1, r), np.arange(r - 1)] = 1.0
    return A


@dataclass(frozen=True)
class RealizationGroup:
    """Parameter sets of a regulator grid that share one canonical state equation.

    The sets ``index`` (flat, C-order indices into ``batch_shape``) have the canonical
    realizations ẋ = A[inverse] x + e₁ u, y = C x + D u (:meth:`Regulator.realization_groups`).

    Attributes
    ----------
    index : ndarray of int, shape (P_g,)
    A : ndarray, shape (U, r, r)
        The distinct companion matrices (monic denominators).
    inverse : ndarray of int, shape (P_g,)
        Row of ``A`` of each parameter set.
    C : ndarray, shape (P_g, r)
    D : ndarray, shape (P_g,)
    """

    index: NDArray
    A: NDArray
    inverse: NDArray
    C: NDArray
    D: NDArray


@dataclass(frozen=True, kw_only=True)
class Regulator(ABC):
    """SISO regulator G(s) = N(s)/D(s) from force (N) to velocity (m/s), possibly a grid.

    Subclasses declare their fields, list them in :attr:`parameter_names`, name the fields that
    scale with the overall gain in ``_gain_parameters`` and implement ``_num_den``.
    """

    #: Names of the dataclass fields holding the parameters.
    parameter_names: ClassVar[tuple[str, ...]]
    #: Fields multiplied by :meth:`scaled` (the numerator is linear in them).
    _gain_parameters: ClassVar[tuple[str, ...]]

    @abstractmethod
    def _num_den(self) -> tuple[NDArray, NDArray]:
        """Numerator and denominator coefficients, highest power first.

        Returns
        -------
        num : ndarray, shape (..., n_num)
        den : ndarray, shape (..., n_den)
            Real coefficients along the trailing axis; the leading axes broadcast to
            :attr:`batch_shape`; ``n_num <= n_den`` after leading zeros of ``num``.
        """

    def _freeze(self, **parameters: NDArray) -> None:
        """Store validated parameter arrays read-only."""
        for name, value in parameters.items():
            value.setflags(write=False)
            object.__setattr__(self, name, value)

    def _store(self, **parameters: NDArray) -> None:
        """Check that grid parameters broadcast together and store them read-only."""
        try:
            np.broadcast_shapes(*(np.shape(value) for value in parameters.values()))
        except ValueError:
            shapes = {name: np.shape(value) for name, value in parameters.items()}
            raise ShapeError(f"parameters do not broadcast together: {shapes}") from None
        self._freeze(**parameters)

    @property
    def batch_shape(self) -> tuple[int, ...]:
        """Broadcast shape of the parameters, ``()`` for one parameter set."""
        num, den = self._num_den()
        return np.broadcast_shapes(num.shape[:-1], den.shape[:-1])

    def parameters(self) -> dict[str, NDArray]:
        """The parameters by name, as stored (not broadcast).

        Returns
        -------
        dict of str to ndarray
            One entry per name in :attr:`parameter_names`.
        """
        return {name: getattr(self, name) for name in self.parameter_names}

    def _response(self, s: NDArray) -> NDArray:
        """G(s) on the 1-D grid ``s``, shape (*batch_shape, n_s); s = 0 gives the DC gain."""
        num, den = self._num_den()
        batch = np.broadcast_shapes(num.shape[:-1], den.shape[:-1])
        flat = [
            np.ascontiguousarray(np.broadcast_to(c, (*batch, c.shape[-1])).reshape(-1, c.shape[-1]))
            for c in (num, den)
        ]
        ratio = rational_on_grid(*flat, np.ascontiguousarray(s, dtype=complex))
        return np.where(s == 0, self.dc_gain()[..., None], ratio.reshape(*batch, s.size))

    def polynomials(self) -> tuple[NDArray, NDArray]:
        """Numerator and denominator coefficients of G(s), highest power first.

        Returns
        -------
        num : ndarray, shape (..., n_num)
        den : ndarray, shape (..., n_den)
            Leading axes broadcast to :attr:`batch_shape`.
        """
        return self._num_den()

    def frequency_response(self, omega: ArrayLike) -> NDArray:
        """G(jω) on a frequency grid.

        Parameters
        ----------
        omega : array_like, shape (n_omega,)
            Non-negative frequencies (rad/s).

        Returns
        -------
        ndarray, shape (*batch_shape, n_omega), complex
            Response in m/(N·s). At ω = 0 it is the DC gain (:meth:`dc_gain`, infinite for
            integral action); at another pole on the imaginary axis it is not finite.

        Raises
        ------
        ShapeError
            If ``omega`` is not 1-D or is empty.
        ParameterError
            If ``omega`` has negative entries.
        NonFiniteError
            If ``omega`` has non-finite entries.
        """
        return self._response(1j * frequency_grid(omega))

    def frequency_response_at(self, omega: ArrayLike) -> NDArray:
        """G(jω) with a frequency grid of its own for every parameter set.

        Parameters
        ----------
        omega : array_like, shape (*batch_shape, k)
            Positive frequencies (rad/s), one row per parameter set (broadcastable).

        Returns
        -------
        ndarray, shape (*batch_shape, k), complex
        """
        s = 1j * np.asarray(omega, dtype=float)
        num, den = self._num_den()
        out_n = np.zeros(np.broadcast_shapes((*num.shape[:-1], 1), s.shape), dtype=complex)
        out_d = np.zeros(np.broadcast_shapes((*den.shape[:-1], 1), s.shape), dtype=complex)
        for c in np.moveaxis(num, -1, 0):
            out_n = out_n * s + c[..., None]
        for c in np.moveaxis(den, -1, 0):
            out_d = out_d * s + c[..., None]
        return out_n / out_d

    def discrete_frequency_response(self, omega: ArrayLike, sample_time: float) -> NDArray:
        """Response of the Tustin (bilinear) discretization at z = e^{jωT}.

        The Tustin map s = (2/T)(z − 1)/(z + 1) sends z = e^{jωT} to s = j(2/T) tan(ωT/2), so
        G_d(e^{jωT}) = G(j(2/T) tan(ωT/2)) exactly. The response is 2π/T-periodic in ω; at the
        Nyquist frequency ω = π/T it is the high-frequency gain of G.

        Parameters
        ----------
        omega : array_like, shape (n_omega,)
            Non-negative frequencies (rad/s).
        sample_time : float
            Sampling period T (s), > 0.

        Returns
        -------
        ndarray, shape (*batch_shape, n_omega), complex
            Response in m/(N·s).

        Raises
        ------
        ParameterError
            If ``sample_time`` is not a finite positive number or ``omega`` has negative
            entries.
        ShapeError
            If ``omega`` is not 1-D or is empty.
        NonFiniteError
            If ``omega`` has non-finite entries.
        """
        T = _scalar("sample_time", sample_time)
        if T <= 0:
            raise ParameterError(f"sample_time must be > 0, got {sample_time!r}")
        w = frequency_grid(omega)
        return self._response(1j * (2.0 / T) * np.tan(w * T / 2.0))

    def dc_gain(self) -> NDArray:
        """Static gain lim_{s→0} G(s) (m/(N·s)).

        Common factors s in the numerator and denominator cancel; integral action gives
        ±inf.

        Returns
        -------
        ndarray, shape batch_shape, float
        """
        num, den = self._num_den()
        order_n, low_n = _lowest_term(num)
        order_d, low_d = _lowest_term(den)
        ratio = low_n / low_d  # low_d ≠ 0: the denominator is never the zero polynomial
        gain = np.where(order_n > order_d, 0.0, ratio)
        gain = np.where(order_n < order_d, np.copysign(np.inf, ratio), gain)
        return np.broadcast_to(gain, self.batch_shape).copy()

    def state_space(self) -> control.StateSpace:
        """State-space realization (python-control) of a regulator with scalar parameters.

        Returns
        -------
        control.StateSpace
            Continuous-time SISO realization of N(s)/D(s), force (N) in, velocity (m/s) out.

        Raises
        ------
        ShapeError
            If the regulator holds a parameter grid (``batch_shape != ()``); pick one set
            with :meth:`at`.
        """
        if self.batch_shape != ():
            raise ShapeError(
                f"state_space needs scalar parameters, this regulator has batch_shape "
                f"{self.batch_shape}; pick one parameter set with .at(index)"
            )
        import control

        num, den = self._num_den()
        return control.ss(control.tf(num, den))

    def _coefficients(self) -> tuple[NDArray, NDArray]:
        """Numerator and denominator of every parameter set, shapes (P, n) and (P, n_den)."""
        num, den = self._num_den()
        shape = self.batch_shape
        size = int(np.prod(shape))
        return (
            np.broadcast_to(num, (*shape, num.shape[-1])).reshape(size, -1).astype(float),
            np.broadcast_to(den, (*shape, den.shape[-1])).reshape(size, -1).astype(float),
        )

    def realization(self) -> tuple[NDArray, NDArray, NDArray, NDArray]:
        """Batched controllable-canonical realization (A, B, C, D) of the whole grid.

        Returns
        -------
        A : ndarray, shape (*batch_shape, r, r)
        B : ndarray, shape (*batch_shape, r, 1)
        C : ndarray, shape (*batch_shape, 1, r)
        D : ndarray, shape (*batch_shape, 1, 1)
            r is the denominator degree, common to the grid.

        Raises
        ------
        ParameterError
            If the denominator degree differs across the grid (a leading coefficient that is
            zero for some parameter sets only, e.g. ``time_constant`` = 0 for some sets).
        """
        num, den = self._coefficients()
        degree = _degree(den)
        if np.any(degree != degree.max(initial=0)):
            low = int(np.count_nonzero(degree != degree.max(initial=0)))
            raise ParameterError(
                "the denominator degree differs across the parameter grid (its leading "
                f"coefficient is 0 for {low} of {degree.size} parameter sets); realize those "
                "sets separately (realization_groups)"
            )
        r = int(degree.max(initial=0))
        a, C, D = _canonical(num, den, r)
        shape = self.batch_shape
        A = _companion(a).reshape(*shape, r, r)
        B = np.zeros((*shape, r, 1))
        if r:
            B[..., 0, 0] = 1.0
        return A, B, C.reshape(*shape, 1, r), D.reshape(*shape, 1, 1)

    def realization_groups(self) -> list[RealizationGroup]:
        """Canonical realizations of the grid, grouped by denominator.

        Parameter sets with the same monic denominator share the states of the canonical
        form (A, B) and differ in (C, D) only, so a time response computed once per distinct
        denominator, with C and D applied afterwards, serves the whole grid. Unlike
        :meth:`realization`, the degree may vary over the grid (one group per degree at
        least).

        Returns
        -------
        list of RealizationGroup
            Together, every parameter set once.
        """
        num, den = self._coefficients()
        degree = _degree(den)
        groups = []
        for r in np.unique(degree):
            rows = np.flatnonzero(degree == r)
            a, C, D = _canonical(num[rows], den[rows], int(r))
            distinct, inverse = np.unique(a, axis=0, return_inverse=True)
            groups.append(
                RealizationGroup(
                    index=rows, A=_companion(distinct), inverse=inverse.ravel(), C=C, D=D
                )
            )
        return groups

    def scaled(self, factor: float) -> Self:
        """The same structure with its overall gain multiplied by ``factor``.

        Used for the environment regulator G_e = (β_e/β_o) G_o (seed 000, §2.5.2).

        Parameters
        ----------
        factor : float
            Finite gain factor (dimensionless).

        Returns
        -------
        Regulator
            Same class, ``factor · G(s)``.

        Raises
        ------
        ParameterError
            If ``factor`` is not a finite scalar, or the scaled parameters leave their
            admissible range (e.g. a negative factor for :class:`PI`).
        """
        f = _scalar("factor", factor)
        return dataclasses.replace(
            self, **{name: getattr(self, name) * f for name in self._gain_parameters}
        )

    def at(self, index: int | tuple[int, ...]) -> Self:
        """The regulator of one grid point.

        Parameters
        ----------
        index : int or tuple of int
            Position in :attr:`batch_shape` (one integer per axis; ``()`` for a scalar
            regulator).

        Returns
        -------
        Regulator
            Same class with scalar parameters.

        Raises
        ------
        ShapeError
            If ``index`` does not select exactly one element of the grid.
        """
        idx = index if isinstance(index, tuple) else (index,)
        shape = self.batch_shape
        if len(idx) != len(shape) or not all(
            isinstance(i, int | np.integer) and -n <= i < n for i, n in zip(idx, shape, strict=True)
        ):
            raise ShapeError(f"index {index!r} does not select one element of batch_shape {shape}")
        if not shape:
            return self
        return dataclasses.replace(
            self, **{name: np.broadcast_to(v, shape)[idx] for name, v in self.parameters().items()}
        )


@dataclass(frozen=True, kw_only=True)
class Admittance(Regulator):
    """Admittance (low-pass) regulator G(s) = gain / (time_constant · s + 1) (seed 000, eq. 2.29).

    With virtual mass m_v and damping c_v, gain = β_x/c_v and time_constant = m_v/c_v
    (see :meth:`from_physical`); the seed's grid is over (β_o/c_v, m_v/c_v).

    Parameters
    ----------
    gain : array_like
        Static gain β_x/c_v (m/(N·s)), finite and ≥ 0 (β_x ≥ 0, c_v > 0); 0 switches the
        regulator off.
    time_constant : array_like
        m_v/c_v (s), finite and ≥ 0; 0 makes the regulator a pure gain.

    Raises
    ------
    ParameterError
        If a parameter is not finite or is negative.
    ShapeError
        If the parameters do not broadcast together.

    Examples
    --------
    >>> import numpy as np
    >>> g = Admittance(gain=np.array([0.01, 0.02]), time_constant=0.05)
    >>> g.batch_shape
    (2,)
    >>> g.dc_gain()
    array([0.01, 0.02])
    """

    parameter_names: ClassVar[tuple[str, ...]] = ("gain", "time_constant")
    _gain_parameters: ClassVar[tuple[str, ...]] = ("gain",)

    gain: NDArray
    time_constant: NDArray

    def __post_init__(self) -> None:
        self._store(
            gain=_parameter("gain", self.gain, nonnegative=True),
            time_constant=_parameter("time_constant", self.time_constant, nonnegative=True),
        )

    @classmethod
    def from_physical(
        cls, beta: ArrayLike, virtual_mass: ArrayLike, virtual_damping: ArrayLike
    ) -> Admittance:
        """Admittance β_x/(m_v s + c_v) from its physical parameters (seed 000, eq. 2.29).

        Parameters
        ----------
        beta : array_like
            Amplification parameter β_x (dimensionless; β_o for G_o, β_e for G_e), ≥ 0.
        virtual_mass : array_like
            Virtual inertia m_v (kg), ≥ 0.
        virtual_damping : array_like
            Virtual damping c_v (N·s/m), > 0.

        Returns
        -------
        Admittance
            With gain = β_x/c_v and time_constant = m_v/c_v.

        Raises
        ------
        ImproperRegulatorError
            If m_v = c_v = 0 for some element (the transfer function is undefined).
        ParameterError
            If a parameter is not finite or is negative, or if c_v = 0 with m_v > 0 (a pure
            virtual mass β_x/(m_v s) has no normalized form (2.29); use
            ``RationalRegulator(num=[beta], den=[m_v, 0])``).
        """
        b = _parameter("beta", beta, nonnegative=True)
        m = _parameter("virtual_mass", virtual_mass, nonnegative=True)
        c = _parameter("virtual_damping", virtual_damping, nonnegative=True)
        if np.any((m == 0) & (c == 0)):
            raise ImproperRegulatorError(
                "virtual_mass = virtual_damping = 0 leaves beta/(m_v s + c_v) undefined; "
                f"got virtual_mass={virtual_mass!r}, virtual_damping={virtual_damping!r}"
            )
        if np.any(c == 0):
            raise ParameterError(
                "virtual_damping must be > 0 (N·s/m) for the normalized admittance (2.29), got "
                f"{virtual_damping!r}; a pure virtual mass is "
                "RationalRegulator(num=[beta], den=[m_v, 0])"
            )
        return cls(gain=b / c, time_constant=m / c)

    def _num_den(self) -> tuple[NDArray, NDArray]:
        return self.gain[..., None], _stack(self.time_constant, np.ones(()))


@dataclass(frozen=True, kw_only=True)
class PI(Regulator):
    """Proportional-integral regulator G(s) = kp + ki/s = (kp s + ki)/s (seed 000, §2.5.2).

    Parameters
    ----------
    kp : array_like
        Proportional gain (m/(N·s)), finite and ≥ 0.
    ki : array_like
        Integral gain (m/(N·s²)), finite and ≥ 0; kp and ki are not both 0.

    Raises
    ------
    ParameterError
        If a gain is not finite or negative, or both are 0 for some element.
    ShapeError
        If the parameters do not broadcast together.
    """

    parameter_names: ClassVar[tuple[str, ...]] = ("kp", "ki")
    _gain_parameters: ClassVar[tuple[str, ...]] = ("kp", "ki")

    kp: NDArray
    ki: NDArray

    def __post_init__(self) -> None:
        self._store(
            kp=_parameter("kp", self.kp, nonnegative=True),
            ki=_parameter("ki", self.ki, nonnegative=True),
        )
        if np.any((self.kp == 0) & (self.ki == 0)):
            raise ParameterError(
                f"kp and ki must not both be 0 (the regulator would be zero), got kp={self.kp!r}, "
                f"ki={self.ki!r}"
            )

    def _num_den(self) -> tuple[NDArray, NDArray]:
        return _stack(self.kp, self.ki), np.array([1.0, 0.0])


@dataclass(frozen=True, kw_only=True)
class LeadLag(Regulator):
    """Lead/lag compensator G(s) = K_u (s + z)/(s + p) (seed 000, eq. 2.32).

    The phase is arctan(ω/z) − arctan(ω/p): pole > zero gives a lead (positive phase, DC
    gain K_u z/p below the high-frequency gain K_u); pole < zero gives a lag (negative phase,
    DC gain above K_u); pole = zero is the pure gain K_u.

    Parameters
    ----------
    gain : array_like
        K_u (m/(N·s)), finite and ≥ 0; the high-frequency gain.
    zero : array_like
        Zero frequency z (rad/s), finite and ≥ 0.
    pole : array_like
        Pole frequency p (rad/s), finite and ≥ 0; p = 0 gives integral action.

    Raises
    ------
    ParameterError
        If a parameter is not finite or is negative.
    ShapeError
        If the parameters do not broadcast together.
    """

    parameter_names: ClassVar[tuple[str, ...]] = ("gain", "zero", "pole")
    _gain_parameters: ClassVar[tuple[str, ...]] = ("gain",)

    gain: NDArray
    zero: NDArray
    pole: NDArray

    def __post_init__(self) -> None:
        self._store(
            gain=_parameter("gain", self.gain, nonnegative=True),
            zero=_parameter("zero", self.zero, nonnegative=True),
            pole=_parameter("pole", self.pole, nonnegative=True),
        )

    def _num_den(self) -> tuple[NDArray, NDArray]:
        return _stack(self.gain, self.gain * self.zero), _stack(np.ones(()), self.pole)


@dataclass(frozen=True, kw_only=True)
class RationalRegulator(Regulator):
    """General proper rational regulator G(s) = num(s)/den(s), one parameter set.

    A python-control system converts with :meth:`from_lti` (or :func:`as_regulator`).

    Parameters
    ----------
    num : array_like, shape (n_num,)
        Numerator coefficients, highest power first (leading zeros are dropped).
    den : array_like, shape (n_den,)
        Denominator coefficients, highest power first, leading coefficient ≠ 0; no root p
        with Re p > 10⁻⁹ max|p| (:data:`UNSTABLE_POLE_RTOL`): poles on the imaginary axis
        (integral action) are allowed, an unstable regulator is not.

    Raises
    ------
    ImproperRegulatorError
        If deg num > deg den or the leading denominator coefficient is 0.
    ParameterError
        If a coefficient is not finite or the denominator has a root in the open right
        half-plane.
    ShapeError
        If ``num`` or ``den`` is not a non-empty 1-D array.

    Examples
    --------
    >>> import control
    >>> g = RationalRegulator.from_lti(control.tf([0.02], [0.005, 1.0]))
    >>> float(g.dc_gain())
    0.02
    """

    parameter_names: ClassVar[tuple[str, ...]] = ("num", "den")
    _gain_parameters: ClassVar[tuple[str, ...]] = ("num",)

    num: NDArray
    den: NDArray

    def __post_init__(self) -> None:
        num = np.atleast_1d(_parameter("num", self.num))
        den = np.atleast_1d(_parameter("den", self.den))
        for name, value in (("num", num), ("den", den)):
            if value.ndim != 1 or value.size == 0:
                raise ShapeError(f"{name} must be a non-empty 1-D coefficient array")
        if den[0] == 0:
            raise ImproperRegulatorError(f"the leading denominator coefficient is 0: den={den}")
        num = np.trim_zeros(num, "f") if np.any(num) else np.zeros(1)
        if num.size > den.size:
            raise ImproperRegulatorError(
                f"improper: deg num = {num.size - 1} > deg den = {den.size - 1}"
            )
        poles = np.roots(den)
        if poles.size:
            unstable = poles[poles.real > UNSTABLE_POLE_RTOL * float(np.abs(poles).max())]
            if unstable.size:
                raise ParameterError(
                    "the regulator den must have no root in the open right half-plane (an "
                    f"unstable regulator), got den={den.tolist()} with poles "
                    f"{np.round(unstable, 6).tolist()} rad/s"
                )
        self._freeze(num=num, den=den)

    @classmethod
    def from_lti(cls, system: control.TransferFunction | control.StateSpace) -> RationalRegulator:
        """The regulator of a continuous-time SISO python-control system.

        A state space is converted to num(s)/den(s) by python-control (``control.tf``, which
        returns a minimal form); a direct feedthrough D of rounding size just adds a
        negligible leading numerator coefficient.

        Parameters
        ----------
        system : control.TransferFunction or control.StateSpace
            SISO, continuous time (``dt`` = 0 or unspecified), force (N) to velocity (m/s).

        Returns
        -------
        RationalRegulator

        Raises
        ------
        InputTypeError
            If ``system`` is not a ``TransferFunction`` or ``StateSpace``.
        ShapeError
            If ``system`` is not SISO.
        UnsupportedModelError
            If ``system`` is discrete time (the sampled loop is set by
            :class:`compliant.twoport.OuterLoop`).
        ImproperRegulatorError, ParameterError
            As for the class.
        """
        if not is_lti(system, "TransferFunction", "StateSpace"):
            raise InputTypeError(
                "system must be a python-control TransferFunction or StateSpace, got "
                f"{type(system).__name__} {system!r}"
            )
        if system.ninputs != 1 or system.noutputs != 1:
            raise ShapeError(
                f"a regulator must be SISO (force in, velocity out), got {system.noutputs} "
                f"outputs x {system.ninputs} inputs"
            )
        if not system.isctime():
            raise UnsupportedModelError(
                f"a regulator must be continuous time, got dt = {system.dt}; give the "
                "continuous regulator and set OuterLoop(sample_time=...) for the sampled loop"
            )
        import control

        tf = system if isinstance(system, control.TransferFunction) else control.tf(system)
        num = np.atleast_1d(np.squeeze(np.asarray(tf.num[0][0], dtype=float)))
        den = np.atleast_1d(np.squeeze(np.asarray(tf.den[0][0], dtype=float)))
        return cls(num=_drop_negligible_feedthrough(num, den), den=den)

    def _num_den(self) -> tuple[NDArray, NDArray]:
        return self.num, self.den


def _drop_negligible_feedthrough(num: NDArray, den: NDArray) -> NDArray:
    """Numerator without a feedthrough D that is negligible (:data:`FEEDTHROUGH_RTOL`).

    With deg num = deg den, G = D + R(s), D = num[0]/den[0] and R strictly proper. D is
    negligible when |D| ≤ FEEDTHROUGH_RTOL · max |R(jω)| over 200 frequencies spanning the
    poles' and zeros' magnitudes two decades either side (a unit-free comparison).
    """
    num = np.trim_zeros(num, "f") if np.any(num) else np.zeros(1)
    if num.size != den.size or den.size < 2 or den[0] == 0 or not np.isfinite(num).all():
        return num
    D = num[0] / den[0]
    rest = num - D * den  # numerator of R, leading coefficient 0
    roots = np.abs(np.concatenate([np.roots(den), np.roots(rest[1:]) if rest.size > 2 else []]))
    roots = roots[roots > 0]
    lo, hi = (roots.min() / 100, roots.max() * 100) if roots.size else (1e-3, 1e3)
    s = 1j * np.logspace(np.log10(lo), np.log10(hi), 200)
    peak = float(np.abs(np.polyval(rest[1:], s) / np.polyval(den, s)).max())
    if abs(D) <= FEEDTHROUGH_RTOL * peak:
        return rest[1:]
    return num


def as_regulator(
    value: Regulator | control.TransferFunction | control.StateSpace, name: str = "regulator"
) -> Regulator:
    """``value`` as a :class:`Regulator`: regulators pass, python-control systems are wrapped.

    Parameters
    ----------
    value : Regulator, control.TransferFunction or control.StateSpace
        A regulator structure, or a continuous-time SISO python-control system (wrapped by
        :meth:`RationalRegulator.from_lti`).
    name : str
        Name of the argument, used in error messages (e.g. ``"regulator_o"``).

    Returns
    -------
    Regulator

    Raises
    ------
    InputTypeError
        If ``value`` is neither (e.g. a bare gain 0.05: write ``Admittance(gain=0.05,
        time_constant=0.0)``).
    ShapeError, UnsupportedModelError, ImproperRegulatorError, ParameterError
        As for :meth:`RationalRegulator.from_lti`.

    Examples
    --------
    >>> import control
    >>> as_regulator(control.tf([1.0], [1.0, 2.0])).den
    array([1., 2.])
    """
    if isinstance(value, Regulator):
        return value
    if is_lti(value, "TransferFunction", "StateSpace"):
        return RationalRegulator.from_lti(value)
    raise InputTypeError(
        f"{name} must be a Regulator (Admittance, PI, LeadLag, RationalRegulator) or a "
        "continuous-time SISO python-control TransferFunction or StateSpace, got "
        f"{type(value).__name__} {value!r}; a pure gain g is Admittance(gain=g, "
        "time_constant=0.0)"
    )
