"""Performance indices of a bilateral two-port (seed 000, §2.5.1–2.5.2).

Every function takes per-axis 2×2 two-port frequency responses ``Y`` of shape
(..., n_omega, 2, 2): leading axes index a parameter grid, then frequency, then the port
matrix of eq. 2.3,

    [V_o; V_e] = Y [F_o; −F_e],   Y = [[Y_oo, Y_oe], [Y_eo, Y_ee]]  (m/(N·s)),

where F_o is the force the operator applies to the robot and F_e the force the robot applies
to the environment. Impedances are force over velocity, Z = m s + c + k/s.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from compliant._frequency import DEFAULT_OMEGA
from compliant._lti import is_lti
from compliant._validation import frequency_grid, nonnegative_integer
from compliant.errors import InputTypeError, NonFiniteError, ParameterError, ShapeError
from compliant.twoport.model import laurent_coefficients, require_set_point, settling_poles

if TYPE_CHECKING:
    import control

    from compliant.twoport.model import TwoPort

__all__ = [
    "DEFAULT_OMEGA",
    "amplification_cost",
    "amplification_factor",
    "global_cost",
    "impedance_response",
    "itae",
    "normalize_costs",
    "performance_costs",
    "step_itae",
    "transmitted_impedance",
    "transmitted_impedance_max",
    "transmitted_impedance_min",
    "transparency_cost",
    "z_width",
]


def _two_port(Y: ArrayLike) -> NDArray:
    """Return ``Y`` as a finite complex array of shape (..., n_omega, 2, 2)."""
    try:
        arr = np.asarray(Y, dtype=complex)
    except (TypeError, ValueError):
        raise InputTypeError(
            f"Y must be a numeric array of shape (..., n_omega, 2, 2), got {type(Y).__name__}"
        ) from None
    if arr.ndim < 3 or arr.shape[-2:] != (2, 2) or arr.shape[-3] == 0:
        raise ShapeError(
            f"Y must have shape (..., n_omega, 2, 2) with n_omega >= 1, got {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise NonFiniteError("Y has non-finite entries (NaN or inf)")
    return arr


def _entries(Y: ArrayLike) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """Y_oo, Y_oe, Y_eo, Y_ee, each of shape (..., n_omega)."""
    arr = _two_port(Y)
    return arr[..., 0, 0], arr[..., 0, 1], arr[..., 1, 0], arr[..., 1, 1]


def _divide(num: NDArray, den: NDArray) -> NDArray:
    """num/den, complex, with inf where den = 0."""
    safe = np.where(den == 0, 1.0, den)
    return np.where(den == 0, np.inf + 0j, num / safe)


def impedance_response(m: ArrayLike, c: ArrayLike, k: ArrayLike, omega: ArrayLike) -> NDArray:
    """Impedance Z(jω) = m jω + c + k/(jω), force over velocity (seed 000, eqs. 2.1–2.3).

    Parameters
    ----------
    m : array_like
        Mass (kg), finite and ≥ 0.
    c : array_like
        Damping (N·s/m), finite and ≥ 0.
    k : array_like
        Stiffness (N/m), finite and ≥ 0 (a passive impedance).
    omega : array_like, shape (n_omega,)
        Non-negative frequencies (rad/s).

    Returns
    -------
    ndarray, shape (*broadcast(m, c, k), n_omega), complex
        Force over velocity (N·s/m). At ω = 0 an element with k ≠ 0 is c − j·sign(k)·∞
        (``np.isinf`` is true; :func:`transmitted_impedance` treats it as rigid); with
        k = 0 it is c.

    Raises
    ------
    ParameterError
        If m, c or k is not finite, not real or negative, or ``omega`` has a negative entry.
    ShapeError
        If m, c and k do not broadcast, or ``omega`` is not 1-D or is empty.
    NonFiniteError
        If ``omega`` has non-finite entries.
    """
    w = frequency_grid(omega)
    arrays = []
    for name, value, unit in (("m", m, "kg"), ("c", c, "N·s/m"), ("k", k, "N/m")):
        arr = np.asarray(value)
        if np.iscomplexobj(arr) or not np.all(np.isfinite(arr.astype(float))):
            raise ParameterError(f"{name} must be finite and real, got {value!r}")
        if np.any(arr.astype(float) < 0):
            raise ParameterError(
                f"{name} must be >= 0 for a passive impedance ({unit}), got {value!r}"
            )
        arrays.append(arr.astype(float)[..., None])
    try:
        mm, cc, kk = np.broadcast_arrays(*arrays)
    except ValueError:
        raise ShapeError(
            f"m, c and k do not broadcast together: shapes {[a.shape[:-1] for a in arrays]}"
        ) from None
    with np.errstate(divide="ignore", invalid="ignore"):
        spring = np.where(kk == 0, 0.0, kk / w)  # k/ω, ±inf at ω = 0
    Z = np.empty(np.broadcast_shapes(mm.shape, w.shape), dtype=complex)
    Z.real = cc
    Z.imag = mm * w - spring
    return Z


def transmitted_impedance(Y: ArrayLike, Z_e: ArrayLike, *, literal: bool = False) -> NDArray:
    """Impedance Z_t = F_o/V_o felt by the operator (seed 000, eq. 2.14).

    With eq. 2.3, V_e = Y_eo F_o − Y_ee F_e and F_e = Z_e V_e (2.2) give
    F_e = Y_eo F_o/(1/Z_e + Y_ee); then V_o = Y_oo F_o − Y_oe F_e gives

        Z_t = 1/(Y_oo − Y_oe Y_eo/(1/Z_e + Y_ee)) = (1 + Y_ee Z_e)/(Y_oo + det(Y) Z_e).

    The seed prints "+" before Y_oe Y_eo in (2.14) but "−" in its limit (2.20); with the
    [F_o; −F_e] of (2.3) the minus sign is the correct one, and it is used here. For a rigid
    mass m shared by both ports, Y = [[1, 1], [1, 1]]/(m s), this gives Z_t = m s + Z_e.

    Parameters
    ----------
    Y : array_like, shape (..., n_omega, 2, 2)
        Two-port frequency responses (m/(N·s)), finite.
    Z_e : array_like, broadcastable to (..., n_omega)
        Environment impedance (N·s/m); 0 is free motion (Z_t = Z_tmin) and an infinite entry
        a rigid environment (Z_t = Z_tmax).
    literal : bool
        If true, return the seed's printed form 1/(Y_oo + Y_oe Y_eo/(1/Z_e + Y_ee)), for
        comparison only.

    Returns
    -------
    ndarray, shape broadcast(Y.shape[:-2], Z_e.shape), complex
        Z_t (N·s/m); inf where the denominator vanishes.

    Raises
    ------
    ShapeError
        If Y is not (..., n_omega, 2, 2) or Z_e does not broadcast against (..., n_omega).
    NonFiniteError
        If Y is not finite or Z_e has NaN entries.
    """
    Y_oo, Y_oe, Y_eo, Y_ee = _entries(Y)
    Ze = np.asarray(Z_e, dtype=complex)
    if np.any(np.isnan(Ze)):
        raise NonFiniteError("Z_e has NaN entries")
    try:
        np.broadcast_shapes(Y_oo.shape, Ze.shape)
    except ValueError:
        raise ShapeError(
            f"Z_e of shape {Ze.shape} does not broadcast against Y's (..., n_omega) = {Y_oo.shape}"
        ) from None
    coupling = Y_oe * Y_eo if literal else -Y_oe * Y_eo
    d = Y_oo * Y_ee + coupling  # det(Y) for the physical sign
    rigid = np.isinf(Ze)
    Zf = np.where(rigid, 0.0, Ze)
    return np.where(rigid, _divide(Y_ee, d), _divide(1 + Y_ee * Zf, Y_oo + d * Zf))


def transmitted_impedance_min(Y: ArrayLike) -> NDArray:
    """Z_tmin = Z_t at Z_e = 0 (free motion) = 1/Y_oo (seed 000, eq. 2.19).

    Parameters
    ----------
    Y : array_like, shape (..., n_omega, 2, 2)
        Two-port frequency responses (m/(N·s)), finite.

    Returns
    -------
    ndarray, shape (..., n_omega), complex
        N·s/m; inf where Y_oo = 0.

    Raises
    ------
    ShapeError
        If Y is not (..., n_omega, 2, 2).
    NonFiniteError
        If Y is not finite.
    """
    Y_oo = _entries(Y)[0]
    return _divide(np.ones_like(Y_oo), Y_oo)


def transmitted_impedance_max(Y: ArrayLike) -> NDArray:
    """Z_tmax = Z_t as Z_e → ∞ (clamped) = 1/(Y_oo − Y_oe Y_eo/Y_ee) (seed 000, eq. 2.20).

    Computed as Y_ee/det(Y), so a two-port with det(Y) = 0 exactly (e.g. a rigid mass shared
    by both ports) gives inf rather than a large rounding artefact.

    Parameters
    ----------
    Y : array_like, shape (..., n_omega, 2, 2)
        Two-port frequency responses (m/(N·s)), finite.

    Returns
    -------
    ndarray, shape (..., n_omega), complex
        N·s/m; inf where det(Y) = 0.

    Raises
    ------
    ShapeError
        If Y is not (..., n_omega, 2, 2).
    NonFiniteError
        If Y is not finite.
    """
    Y_oo, Y_oe, Y_eo, Y_ee = _entries(Y)
    return _divide(Y_ee, Y_oo * Y_ee - Y_oe * Y_eo)


def z_width(Y: ArrayLike) -> NDArray:
    """Complex Z-width Z_tmin − Z_tmax (seed 000, eq. 2.21, after Colgate and Brown).

    The seed's figure of merit is its magnitude: a perfectly transparent system has
    |Z_twidth| → ∞.

    Parameters
    ----------
    Y : array_like, shape (..., n_omega, 2, 2)
        Two-port frequency responses (m/(N·s)), finite.

    Returns
    -------
    ndarray, shape (..., n_omega), complex
        N·s/m; inf where exactly one of Z_tmin, Z_tmax is infinite, NaN where both are.

    Raises
    ------
    ShapeError
        If Y is not (..., n_omega, 2, 2).
    NonFiniteError
        If Y is not finite.
    """
    with np.errstate(invalid="ignore"):
        return transmitted_impedance_min(Y) - transmitted_impedance_max(Y)


def amplification_factor(Y: ArrayLike) -> NDArray:
    """Force amplification F_e/F_o = (Y_oo − Y_eo)/(Y_oe − Y_ee) (seed 000, eq. 2.15).

    Derived from (2.3) assuming V_o = V_e (steady state). The seed warns that it is
    ill-conditioned near transparency (Y_oe ≈ Y_ee) and assesses amplification through
    (2.16)–(2.17) instead (:func:`amplification_cost`).

    Parameters
    ----------
    Y : array_like, shape (..., n_omega, 2, 2)
        Two-port frequency responses (m/(N·s)), finite.

    Returns
    -------
    ndarray, shape (..., n_omega), complex
        Dimensionless; inf where Y_oe = Y_ee.

    Raises
    ------
    ShapeError
        If Y is not (..., n_omega, 2, 2).
    NonFiniteError
        If Y is not finite.
    """
    Y_oo, Y_oe, Y_eo, Y_ee = _entries(Y)
    return _divide(Y_oo - Y_eo, Y_oe - Y_ee)


def amplification_cost(Y: ArrayLike, beta: ArrayLike) -> NDArray:
    """Amplification index C_β = mean_i |β − |Y_eo(jω_i)|/|Y_ee(jω_i)|| (seed 000, eq. 2.23).

    Implements the printed formula: the ideal amplifier satisfies Y_eo = β Y_ee (2.17).

    Parameters
    ----------
    Y : array_like, shape (..., n_omega, 2, 2)
        Two-port frequency responses (m/(N·s)) on the evaluation grid (the seed uses
        :data:`DEFAULT_OMEGA`), finite.
    beta : array_like, broadcastable to (...)
        Desired force amplification β (dimensionless), > 0.

    Returns
    -------
    ndarray, shape broadcast((...), beta.shape), float
        Dimensionless; inf if Y_ee vanishes at some frequency.

    Raises
    ------
    ShapeError
        If Y is not (..., n_omega, 2, 2) or beta does not broadcast against (...).
    NonFiniteError
        If Y or beta is not finite.
    ParameterError
        If an entry of beta is ≤ 0 (C_β compares the magnitude ratio |Y_eo|/|Y_ee| with β).
    """
    _, _, Y_eo, Y_ee = _entries(Y)
    try:
        b = np.asarray(beta, dtype=float)
    except (TypeError, ValueError):
        raise InputTypeError(f"beta must be a real number or array, got {beta!r}") from None
    if not np.all(np.isfinite(b)):
        raise NonFiniteError(f"beta has non-finite entries: {beta!r}")
    if np.any(b <= 0):
        raise ParameterError(
            "beta, the desired force amplification (dimensionless), must be > 0 (C_β "
            f"compares it with the magnitude ratio |Y_eo|/|Y_ee|), got {beta!r}"
        )
    try:
        np.broadcast_shapes(b.shape, Y_ee.shape[:-1])
    except ValueError:
        raise ShapeError(
            f"beta of shape {b.shape} does not broadcast against Y's (...) = {Y_ee.shape[:-1]}"
        ) from None
    ratio = np.abs(_divide(np.abs(Y_eo), np.abs(Y_ee)))
    return np.mean(np.abs(b[..., None] - ratio), axis=-1)


def transparency_cost(Y: ArrayLike) -> NDArray:
    """Transparency index C_T = mean_i ||Y_oo| − |Y_oe||Y_eo|/|Y_ee|| (seed 000, eq. 2.24).

    A magnitude analogue of 1/Z_tmax (2.20): small when the clamped-environment impedance
    is transmitted to the operator over the whole grid.

    Parameters
    ----------
    Y : array_like, shape (..., n_omega, 2, 2)
        Two-port frequency responses (m/(N·s)) on the evaluation grid, finite.

    Returns
    -------
    ndarray, shape (...), float
        m/(N·s); inf if Y_ee vanishes at some frequency.

    Raises
    ------
    ShapeError
        If Y is not (..., n_omega, 2, 2).
    NonFiniteError
        If Y is not finite.
    """
    Y_oo, Y_oe, Y_eo, Y_ee = _entries(Y)
    coupling = np.abs(_divide(np.abs(Y_oe) * np.abs(Y_eo), np.abs(Y_ee)))
    return np.mean(np.abs(np.abs(Y_oo) - coupling), axis=-1)


def itae(t: ArrayLike, y: ArrayLike, set_point: ArrayLike, *, normalize: bool = False) -> NDArray:
    """ITAE ∫ t |y(t) − y_sp| dt by the trapezoid rule (seed 000, eqs. 2.22 and 2.25).

    The error ε is measured against the step response's set point. For the seed's index C_I,
    computed on Y_eo, that is its steady state, Y_eo(0) without integral action: the
    environment velocity per newton of operator force (:meth:`TwoPort.step_response_eo`,
    :func:`step_itae`). With integral action the open two-port's response ramps: it has no
    constant set point (:class:`~compliant.errors.NoSetPointError`), and its steady state is
    the ramp asymptote, a set-point series.

    Parameters
    ----------
    t : array_like, shape (n_t,)
        Strictly increasing sample times (s); the integral runs from t[0] (normally 0) to
        t[-1] = τ (the seed uses τ = 1 s).
    y : array_like, shape (..., n_t)
        Responses sampled at ``t``, finite.
    set_point : array_like, broadcastable to (...), or of y's shape
        Set point y_sp of each response (units of y), finite: a constant per response, or a
        series y_sp(t) sampled at ``t`` (the ramp asymptote of a response with integral action,
        :meth:`TwoPort.step_response_eo` with ``reference="asymptote"``).
    normalize : bool
        If true, divide the error by |y_sp| (dimensionless error, ITAE in s²).

    Returns
    -------
    ndarray, shape broadcast((...), set_point.shape), float
        ITAE in (units of y)·s², or s² if ``normalize``.

    Raises
    ------
    ShapeError
        If ``t`` is not 1-D with at least 2 samples, or y's last axis does not match it, or
        set_point does not broadcast against (...).
    NonFiniteError
        If t, y or set_point has non-finite entries.
    ParameterError
        If ``t`` is not strictly increasing or starts before 0, or ``normalize`` and a set
        point is 0.
    """
    tt = np.asarray(t, dtype=float)
    yy = np.asarray(y, dtype=float)
    sp = np.asarray(set_point, dtype=float)
    if tt.ndim != 1 or tt.size < 2:
        raise ShapeError(f"t must be a 1-D array of at least 2 times (s), got shape {tt.shape}")
    if yy.ndim == 0 or yy.shape[-1] != tt.size:
        raise ShapeError(f"y must have shape (..., {tt.size}) to match t, got {yy.shape}")
    for name, arr in (("t", tt), ("y", yy), ("set_point", sp)):
        if not np.all(np.isfinite(arr)):
            raise NonFiniteError(f"{name} has non-finite entries")
    if np.any(np.diff(tt) <= 0):
        k = int(np.argmax(np.diff(tt) <= 0))
        raise ParameterError(
            f"t must be strictly increasing (s), but t[{k}] = {tt[k]!r} >= t[{k + 1}] = "
            f"{tt[k + 1]!r}"
        )
    if tt[0] < 0:
        raise ParameterError(
            f"t must start at or after 0 s (the ITAE weight t must be >= 0), got t[0] = {tt[0]!r}"
        )
    series = sp.shape == yy.shape and yy.ndim > 0
    if not series:
        try:
            np.broadcast_shapes(sp.shape, yy.shape[:-1])
        except ValueError:
            raise ShapeError(
                f"set_point of shape {sp.shape} does not broadcast against y's (...) = "
                f"{yy.shape[:-1]} (nor is it a set-point series of y's shape {yy.shape})"
            ) from None
    if series and normalize:
        raise ParameterError("normalize=True needs constant set points, got a set-point series")
    error = np.abs(yy - (sp if series else sp[..., None]))
    if normalize:
        if np.any(sp == 0):
            raise ParameterError(
                f"normalize=True needs non-zero set points, got {np.count_nonzero(sp == 0)} zeros"
            )
        error = error / np.abs(sp)[..., None]
    return np.trapezoid(tt * error, tt, axis=-1)


def _systems(system: control.LTI | Sequence[control.LTI] | NDArray) -> NDArray:
    """The system(s) as an object array: shape () for one, (n,) for a list or tuple."""
    if isinstance(system, np.ndarray):
        return system
    several = isinstance(system, list | tuple)
    items = list(system) if several else [system]
    out = np.empty(len(items), dtype=object)
    for i, item in enumerate(items):  # element-wise: LTI objects support indexing
        out[i] = item
    return out if several else out.reshape(())


def step_itae(
    system: control.LTI | Sequence[control.LTI] | NDArray,
    tau: float = 1.0,
    n_samples: int = 2001,
    set_point: ArrayLike | None = None,
    *,
    normalize: bool = False,
) -> NDArray:
    """ITAE of the unit-step response over [0, τ] (seed 000, eq. 2.25).

    Each system's step response is simulated by :func:`control.step_response` on a uniform
    grid of ``n_samples`` points and integrated by :func:`itae`.

    Parameters
    ----------
    system : control.LTI or sequence of control.LTI
        Continuous-time SISO system(s), e.g. Y_eo(s) (m/(N·s)); a list or object array of
        systems gives one ITAE per system.
    tau : float
        Upper bound τ of the time range (s), > 0; the seed uses 1 s.
    n_samples : int
        Number of time samples, ≥ 2.
    set_point : array_like, optional
        Set point of each response, broadcastable to the shape of ``system``; by default
        each response's steady state, the s⁰ coefficient of the system's Laurent series at
        s = 0 (its DC gain; finite also for an integrator cancelled by a zero).
    normalize : bool
        If true, divide the error by |set point| (ITAE in s²).

    Returns
    -------
    ndarray, shape of ``system`` (() for one system), float
        ITAE in (output units)·s², or s² if ``normalize``.

    Raises
    ------
    InputTypeError
        If an entry of ``system`` is not a python-control LTI system (also a
        :class:`TypeError`).
    ShapeError
        If a system is not SISO.
    ParameterError
        If ``tau`` or ``n_samples`` is out of range (``n_samples`` must be an integer, not a
        float or bool).
    NoSetPointError
        Without ``set_point``, if a response has no steady state: a pole at s = 0 that no
        zero cancels (it ramps), or a pole with Re ≥ 0 elsewhere; pass ``set_point``
        explicitly. Also a :class:`ParameterError`.
    """
    systems = _systems(system)
    if isinstance(tau, bool) or not isinstance(tau, int | float | np.integer | np.floating):
        raise ParameterError(f"tau must be a finite positive time (s), got {tau!r}")
    if not np.isfinite(tau) or tau <= 0:
        raise ParameterError(f"tau must be a finite positive time (s), got {tau!r}")
    n_samples = nonnegative_integer("n_samples", n_samples, minimum=2)
    for sys in systems.flat:
        if not is_lti(sys, "LTI"):
            raise InputTypeError(
                f"system must be a python-control LTI system, got {type(sys).__name__} {sys!r}"
            )
        if sys.ninputs != 1 or sys.noutputs != 1:
            raise ShapeError(f"system must be SISO, got {sys.noutputs}x{sys.ninputs}")
    import control

    t = np.linspace(0.0, tau, n_samples)
    y = np.array([control.step_response(sys, T=t).outputs for sys in systems.flat])
    y = y.reshape(*systems.shape, t.size)
    if set_point is None:
        set_point = np.array([_steady_state(sys) for sys in systems.flat]).reshape(systems.shape)
    return itae(t, y, set_point, normalize=normalize)


def _steady_state(system: control.LTI) -> float:
    """Final value of a SISO system's unit-step response: the s⁰ Laurent coefficient at s = 0.

    A pole at s = 0 cancelled by a zero (a hidden integrator) leaves a finite value; one that
    is not, or a pole with Re ≥ 0 elsewhere, leaves none (:class:`NoSetPointError`).
    """
    import control

    ss = control.ss(system)
    A, B, C, D = (np.asarray(x, dtype=float) for x in (ss.A, ss.B, ss.C, ss.D))
    orders = np.arange(-A.shape[0], 1)
    if A.shape[0]:
        coef = laurent_coefficients(A[None], B[None, :, 0], C[None, 0], orders)[0]
        settles = bool(np.all(settling_poles(np.linalg.eigvals(A))))
    else:
        coef, settles = np.zeros(1), True
    require_set_point(
        coef[None, :-1], np.array([settles]), (), "the system", "pass set_point explicitly"
    )
    return float(coef[-1] + D[0, 0])


def _abs_costs(name: str, costs: ArrayLike, valid: ArrayLike | None) -> tuple[NDArray, NDArray]:
    """|costs| as floats and the boolean mask of entries to use, broadcast to costs' shape."""
    c = np.abs(np.asarray(costs, dtype=float))
    if valid is None:
        mask = np.ones(c.shape, dtype=bool)
    else:
        v = np.asarray(valid)
        if v.dtype != bool:
            raise InputTypeError(f"valid must be a boolean mask, got dtype {v.dtype}")
        try:
            mask = np.broadcast_to(v, c.shape)
        except ValueError:
            raise ShapeError(
                f"valid of shape {v.shape} does not broadcast to {name} of shape {c.shape}"
            ) from None
    if not np.all(np.isfinite(c[mask])):
        raise NonFiniteError(
            f"{name} has non-finite entries among the valid sets; mark them invalid"
        )
    return c, mask


def normalize_costs(
    costs: ArrayLike | Sequence[ArrayLike],
    valid: ArrayLike | Sequence[ArrayLike] | None = None,
) -> NDArray | list[NDArray]:
    """Unity-based normalization (|C| − C_min)/(C_max − C_min) (seed 000, eqs. 2.27–2.28).

    C_min = min |C| and C_max = max |C| are taken over the valid entries only (e.g. the
    complementary-stable parameter sets); invalid entries become NaN. Given a list or tuple
    of cost arrays (one per controller structure), all are normalized on the common
    C_min, C_max of eqs. 2.30–2.31 so that their costs compare. If all valid costs are equal,
    they normalize to 0.

    Parameters
    ----------
    costs : array_like or sequence of array_like
        Costs of every parameter set (any shape), or one such array per controller.
    valid : array_like of bool or sequence of them, optional
        Mask of the entries to use, broadcastable to each cost array; by default all.

    Returns
    -------
    ndarray or list of ndarray
        Normalized costs in [0, 1] (NaN where invalid), with the shape of ``costs`` (a list
        if ``costs`` is a list or tuple).

    Raises
    ------
    InputTypeError
        If a mask is not boolean.
    ShapeError
        If a mask does not broadcast, or the number of masks differs from the number of
        cost arrays.
    NonFiniteError
        If a valid cost is not finite.
    ParameterError
        If no entry is valid.
    """
    several = isinstance(costs, list | tuple)
    arrays = list(costs) if several else [costs]
    if valid is None:
        masks = [None] * len(arrays)
    elif several:
        if not isinstance(valid, list | tuple) or len(valid) != len(arrays):
            raise ShapeError("valid must be a sequence with one mask per cost array")
        masks = list(valid)
    else:
        masks = [valid]
    pairs = [
        _abs_costs(f"costs[{i}]" if several else "costs", c, m)
        for i, (c, m) in enumerate(zip(arrays, masks, strict=True))
    ]
    used = np.concatenate([c[m].ravel() for c, m in pairs])
    if used.size == 0:
        raise ParameterError("no valid cost to normalize over")
    lo, hi = used.min(), used.max()
    span = hi - lo if hi > lo else 1.0
    out = [np.where(m, (c - lo) / span, np.nan) for c, m in pairs]
    return out if several else out[0]


def performance_costs(
    twoport: TwoPort,
    axis: int | str,
    amplification: float,
    omega: ArrayLike | None = None,
    *,
    tau: float = 1.0,
    n_samples: int = 1001,
    reference: Literal["dc", "asymptote"] = "asymptote",
) -> dict[str, NDArray]:
    """The three performance costs of seed 000 (eqs. 2.23–2.25) of every parameter set.

    C_β and C_T on the frequency grid ``omega``; C_I, the ITAE of Y_eo's unit-step response
    over [0, τ] against its set point (``reference`` of :meth:`TwoPort.step_response_eo`:
    with "asymptote", regulators with integral action are measured against the ramp their
    response settles onto).

    Parameters
    ----------
    twoport : TwoPort
        Physical variant, any regulator batch.
    axis : int or str
        Cartesian axis.
    amplification : float
        β of C_β (the two-port's β_o/β_e).
    omega : array_like, optional
        Grid of C_β and C_T (rad/s); the seed's 200 frequencies by default.
    tau, n_samples : float, int
        Horizon (s) and time samples of C_I.
    reference : {"dc", "asymptote"}
        The set point of C_I.

    Returns
    -------
    dict of str to ndarray, each of the regulator batch shape
        ``C_beta`` (–), ``C_T`` (m/(N·s)) and ``C_I`` (m·s/N): NaN where the response has no
        set point (a pole on the imaginary axis or in the right half-plane, or integral
        action with ``reference="dc"``), ∞ where it overflows.
    """
    from compliant.twoport.kernels import frequency_costs

    w = DEFAULT_OMEGA if omega is None else frequency_grid(omega)
    if isinstance(amplification, bool) or not isinstance(
        amplification, int | float | np.integer | np.floating
    ):
        raise InputTypeError(f"amplification must be a real number, got {amplification!r}")
    b = float(amplification)
    if not (np.isfinite(b) and b > 0):
        raise ParameterError(
            f"amplification, the β of C_β (dimensionless), must be positive and finite, got {b!r}"
        )
    if twoport.outer_loop.sample_time is None:  # G(jω) from its coefficients, compiled
        basis = twoport.basis(w)
        H = basis.axis_factor(axis)
        regulators = (twoport.regulator_o, twoport.regulator_e)
        shape = np.broadcast_shapes(*(r.batch_shape for r in regulators))
        g_o, g_e = (_rational(r, 1j * basis.omega, shape) for r in regulators)
    else:
        H, g_o, g_e = twoport.axis_factor_response(w, axis)
        shape = g_o.shape[:-1]
        g_o, g_e = (np.ascontiguousarray(g.reshape(-1, w.size)) for g in (g_o, g_e))
    c_beta, c_t = frequency_costs(
        np.ascontiguousarray(H[:, :, :2]), np.ascontiguousarray(H[:, :, 2]), g_o, g_e, b
    )
    C_I = twoport.itae_eo(axis, tau=tau, n_samples=n_samples, reference=reference)
    return {
        "C_beta": c_beta.reshape(shape),
        "C_T": c_t.reshape(shape),
        "C_I": np.asarray(C_I, dtype=float).reshape(shape),
    }


def _rational(regulator: object, s: NDArray, shape: tuple[int, ...]) -> NDArray:
    """G(s) of every set of a regulator grid, shape (P, n_s) (kernel
    :func:`~compliant.twoport.kernels.rational_response`)."""
    from compliant.twoport.kernels import rational_response

    num, den = regulator.polynomials()
    size = int(np.prod(shape))
    num = np.broadcast_to(num, (*shape, num.shape[-1])).reshape(size, -1).astype(complex)
    den = np.broadcast_to(den, (*shape, den.shape[-1])).reshape(size, -1).astype(complex)
    return rational_response(np.ascontiguousarray(num), np.ascontiguousarray(den), s)


def global_cost(
    c_beta: ArrayLike | Sequence[ArrayLike],
    c_t: ArrayLike | Sequence[ArrayLike],
    c_i: ArrayLike | Sequence[ArrayLike],
    weights: ArrayLike = (1.0, 1.0, 1.0),
    valid: ArrayLike | Sequence[ArrayLike] | None = None,
) -> NDArray | list[NDArray]:
    """Global cost C = w_β C̄_β + w_T C̄_T + w_I C̄_I of normalized costs (seed 000, eq. 2.26).

    Each index is normalized by :func:`normalize_costs` over the valid sets. Lists or tuples
    (one array per controller structure) are normalized on common minima and maxima
    (eqs. 2.30–2.31) and give one global-cost array per controller.

    Parameters
    ----------
    c_beta, c_t, c_i : array_like or sequence of array_like
        Amplification, transparency and ITAE costs of every parameter set, of one shape (or
        one such array per controller).
    weights : array_like, shape (3,)
        w = [w_β, w_T, w_I] (dimensionless), finite and ≥ 0, not all 0; the seed's
        Fig. 2.11 uses [1, 1, 1].
    valid : array_like of bool or sequence of them, optional
        Mask of the sets to use (e.g. complementary stable); invalid sets get NaN.

    Returns
    -------
    ndarray or list of ndarray
        Global costs in [0, w_β + w_T + w_I], NaN where invalid.

    Raises
    ------
    ParameterError
        If ``weights`` is not three finite non-negative numbers with a positive sum, or no
        set is valid.
    ShapeError
        If the costs or masks do not match.
    NonFiniteError
        If a valid cost is not finite.
    """
    w = np.asarray(weights, dtype=float)
    if w.shape != (3,) or not np.all(np.isfinite(w)) or np.any(w < 0) or not np.any(w > 0):
        raise ParameterError(
            f"weights must be three finite numbers >= 0, not all 0, got {weights!r}"
        )
    parts = [normalize_costs(c, valid) for c in (c_beta, c_t, c_i)]
    if isinstance(c_beta, list | tuple):
        return [w[0] * b + w[1] * t + w[2] * i for b, t, i in zip(*parts, strict=True)]
    return w[0] * parts[0] + w[1] * parts[1] + w[2] * parts[2]
