"""Inverse kinematics with the wrist-centre redundancy resolution, and compliance search.

Both work for any :class:`~compliant.robots.ElasticJointRobot`; the kinematics (frame
placements and Jacobians) come from pinocchio.

* :func:`solve_ik` and :func:`solve_ik_path` place a task frame (the end-effector port by
  default) at a target position, optionally with a target orientation. Each Newton step
  realises the frame's pose error as a twist of the wrist centre and maps it to the joints
  with the Moore–Penrose pseudo-inverse of the wrist-centre Jacobian, the redundancy
  resolution R of the two-port (seed 000, §2.3).
* :func:`find_compliance_configuration` searches a configuration whose Cartesian
  compliance J K_θ⁻¹ Jᵀ (seed 000, eq. 2.36) has a target value along an axis, with the
  task frame held on given coordinates and orientation, as far from the joint limits as
  these constraints allow.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from compliant._validation import freeze_arrays
from compliant.errors import ConfigurationError, ParameterError, UnreachableTargetError
from compliant.robots.elastic_joint import ElasticJointRobot, joint_vector

__all__ = [
    "ComplianceConfiguration",
    "InverseKinematicsPath",
    "InverseKinematicsSolution",
    "find_compliance_configuration",
    "solve_ik",
    "solve_ik_path",
    "straight_line",
    "wrist_center_step",
]

_AXES = {"x": 0, "y": 1, "z": 2}


@dataclass(frozen=True, kw_only=True)
class InverseKinematicsSolution:
    """A configuration that places the task frame on its target (:func:`solve_ik`).

    Attributes
    ----------
    q : ndarray, shape (n,)
        Joint configuration (rad), within the joint limits.
    position_error : float
        ‖p* − p(q)‖ of the task frame (m).
    orientation_error : float
        ‖log(R* R(q)ᵀ)‖ (rad); 0 when no orientation was prescribed.
    iterations : int
        Newton steps taken.
    """

    q: NDArray
    position_error: float
    orientation_error: float
    iterations: int

    def __post_init__(self) -> None:
        freeze_arrays(self)


@dataclass(frozen=True, kw_only=True)
class InverseKinematicsPath:
    """Configurations along an end-effector path (:func:`solve_ik_path`).

    Attributes
    ----------
    q : ndarray, shape (n_points, n)
        Joint configurations (rad), one per path point, in the order of the path.
    positions : ndarray, shape (n_points, 3)
        Target positions of the task frame (m).
    position_error : ndarray, shape (n_points,)
        Achieved position error per point (m).
    orientation_error : ndarray, shape (n_points,)
        Achieved orientation error per point (rad).
    start_index : int
        The point solved first, from the initial guess; the others were started from their
        neighbour towards it.
    """

    q: NDArray
    positions: NDArray
    position_error: NDArray
    orientation_error: NDArray
    start_index: int

    def __post_init__(self) -> None:
        freeze_arrays(self)


@dataclass(frozen=True, kw_only=True)
class ComplianceConfiguration:
    """Result of :func:`find_compliance_configuration`.

    Attributes
    ----------
    q : ndarray, shape (n,)
        Joint configuration (rad).
    compliance : float
        Achieved uᵀ C u of the translational block of C = J K_θ⁻¹ Jᵀ (m/N with K_θ in
        N·m/rad; m/N per unit K_θ with the seed's K_θ = I), eq. 2.36.
    position : ndarray, shape (3,)
        Position of the task frame (m).
    orientation_error : float
        ‖log(R* R(q)ᵀ)‖ (rad); 0 when no orientation was prescribed.
    limit_margin : float
        Smallest distance of a joint to its limits (rad).
    objective : float
        Σ ((q_i − c_i)/h_i)^p at the solution (c, h: centre and half-range of the limits).
    """

    q: NDArray
    compliance: float
    position: NDArray
    orientation_error: float
    limit_margin: float
    objective: float

    def __post_init__(self) -> None:
        freeze_arrays(self)


# ----------------------------------------------------------------------------- helpers


def _frame_id(robot: ElasticJointRobot, frame: str | None) -> int:
    name = robot.frames.end_effector if frame is None else frame
    return robot.frame_id(name)


def _rotation(rotation: ArrayLike | None) -> NDArray | None:
    if rotation is None:
        return None
    R = np.asarray(rotation, dtype=float)
    if R.shape != (3, 3) or not np.all(np.isfinite(R)):
        raise ParameterError(f"rotation must be a finite 3 x 3 matrix, got shape {R.shape}")
    if not np.allclose(R.T @ R, np.eye(3), atol=1e-9) or np.linalg.det(R) < 0:
        raise ParameterError("rotation must be a proper rotation matrix (Rᵀ R = I, det R = +1)")
    return R


def _position(position: ArrayLike, name: str = "position") -> NDArray:
    p = np.asarray(position, dtype=float)
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise ParameterError(f"{name} must be 3 finite coordinates (m), got {position!r}")
    return p


def _initial_guess(robot: ElasticJointRobot, q0: ArrayLike) -> NDArray:
    q = np.asarray(q0, dtype=float)
    if q.shape != (robot.n,) or not np.all(np.isfinite(q)):
        raise ConfigurationError(f"q0 must be {robot.n} finite joint angles (rad), got {q0!r}")
    return q


def _placement(robot: ElasticJointRobot, data: pin.Data, q: NDArray, fid: int) -> pin.SE3:
    pin.framesForwardKinematics(robot.model, data, q)
    return data.oMf[fid]


def _pose_error(
    placement: pin.SE3, position: NDArray, rotation: NDArray | None
) -> tuple[NDArray, NDArray]:
    e_p = position - placement.translation
    e_r = np.zeros(3) if rotation is None else pin.log3(rotation @ placement.rotation.T)
    return e_p, e_r


def wrist_center_step(
    robot: ElasticJointRobot,
    q: ArrayLike,
    error: ArrayLike,
    *,
    frame: str | None = None,
    orientation: bool = True,
    damping: float = 0.0,
) -> NDArray:
    """Joint step that moves the task frame by ``error``, resolved at the wrist centre.

    The task frame f and the wrist centre w are on the same link, so a twist [v_w; ω] of
    the wrist centre moves f with v_f = v_w − [r]× ω, ω_f = ω, r = p_f − p_w: J_f = X J_w
    with X = [[I, −[r]×], [0, I]]. The step is

    dq = (S X J_w)⁺ S e,

    with S the task rows (all six, or the three translations when ``orientation`` is
    false) and ⁺ the Moore–Penrose pseudo-inverse. For the full pose and J_w of full row
    rank (n ≥ 6, away from singularities), (X J_w)⁺ = J_w⁺ X⁻¹: the step is the two-port's
    redundancy resolution R = J_w⁺ (seed 000, §2.3) applied to the wrist-centre twist
    X⁻¹ e that realises the error, the minimal-norm joint motion.

    Parameters
    ----------
    robot : ElasticJointRobot
        The robot.
    q : array_like, shape (n,)
        Configuration (rad); not checked against the joint limits.
    error : array_like, shape (6,) or (3,)
        Pose error of the task frame in world axes: [Δp (m); Δφ (rad)], or Δp alone when
        ``orientation`` is false.
    frame : str, optional
        Task frame; the end-effector port by default. Must be on the wrist centre's link.
    orientation : bool
        Whether the orientation is part of the task.
    damping : float
        Damping λ ≥ 0 (m or rad); λ > 0 replaces A⁺ by Aᵀ(A Aᵀ + λ² I)⁻¹.

    Returns
    -------
    ndarray, shape (n,)
        Joint step (rad).

    Raises
    ------
    ParameterError
        If the task frame is not rigidly attached to the wrist centre's link, the error has
        the wrong size, or ``damping`` is negative.
    """
    qa = _initial_guess(robot, q)
    fid = _frame_id(robot, frame)
    wid = robot.frame_id(robot.frames.wrist_center)
    model = robot.model
    if model.frames[fid].parentJoint != model.frames[wid].parentJoint:
        raise ParameterError(
            f"task frame {model.frames[fid].name!r} is not on the link of the wrist centre "
            f"{model.frames[wid].name!r}; the wrist-centre resolution needs both on one link"
        )
    rows = 6 if orientation else 3
    e = np.asarray(error, dtype=float)
    if e.shape != (rows,) or not np.all(np.isfinite(e)):
        raise ParameterError(f"error must have {rows} finite entries, got shape {e.shape}")
    if not (np.isfinite(damping) and damping >= 0):
        raise ParameterError(f"damping must be a non-negative number, got {damping!r}")
    data = robot.data
    pin.computeJointJacobians(model, data, qa)
    pin.updateFramePlacements(model, data)
    J_w = pin.getFrameJacobian(model, data, wid, pin.LOCAL_WORLD_ALIGNED)
    r = data.oMf[fid].translation - data.oMf[wid].translation
    X = np.eye(6)
    X[:3, 3:] = -pin.skew(r)
    A = (X @ J_w)[:rows]
    if damping == 0.0:
        return np.linalg.pinv(A) @ e
    return A.T @ np.linalg.solve(A @ A.T + damping**2 * np.eye(rows), e)


# ----------------------------------------------------------------------------- inverse kinematics


def solve_ik(
    robot: ElasticJointRobot,
    position: ArrayLike,
    q0: ArrayLike,
    *,
    rotation: ArrayLike | None = None,
    frame: str | None = None,
    tol: float = 1e-12,
    max_iter: int = 100,
    max_step: float = 0.2,
    damping: float = 0.0,
) -> InverseKinematicsSolution:
    """Configuration that puts the task frame at ``position`` (and ``rotation``).

    Newton iteration q ← q + dq with the wrist-centre step of :func:`wrist_center_step`
    on the error e = [p* − p(q); log(R* R(q)ᵀ)] (world axes), its largest joint entry
    limited to ``max_step``. The iteration stops when both error norms are below ``tol``.
    Started near a solution, it converges to the solution reached by minimal-norm joint
    motion, so the redundancy (e.g. the elbow's swivel) is resolved as in the two-port.

    Parameters
    ----------
    robot : ElasticJointRobot
        The robot.
    position : array_like, shape (3,)
        Target position p* of the task frame in the world (m).
    q0 : array_like, shape (n,)
        Initial guess (rad).
    rotation : array_like, shape (3, 3), optional
        Target orientation R* of the task frame (world axes); free if omitted.
    frame : str, optional
        Task frame; the end-effector port by default.
    tol : float
        Convergence tolerance on ‖p* − p‖ (m) and on the orientation error (rad).
    max_iter : int
        Largest number of Newton steps.
    max_step : float
        Largest change of one joint per step (rad).
    damping : float
        Damping λ of the step (m or rad, see :func:`wrist_center_step`); 0 for the
        Moore–Penrose pseudo-inverse.

    Returns
    -------
    InverseKinematicsSolution

    Raises
    ------
    UnreachableTargetError
        If the iteration does not converge in ``max_iter`` steps, or the solution it
        reaches lies outside the joint limits (joints named).
    ParameterError
        On a malformed target or a task frame off the wrist centre's link.

    Examples
    --------
    >>> import numpy as np
    >>> from compliant.robots import KUKA_LWR4_POSES, kuka_lwr4
    >>> tool_down = np.diag([-1.0, 1.0, -1.0])
    >>> sol = solve_ik(kuka_lwr4(), [0.6, 0.0, 0.2], KUKA_LWR4_POSES["home"], rotation=tool_down)
    >>> bool(np.allclose(sol.q, KUKA_LWR4_POSES["fig_2_13"], atol=1e-10))
    True
    """
    p_star = _position(position)
    R_star = _rotation(rotation)
    q = _initial_guess(robot, q0)
    if not (tol > 0 and max_step > 0 and max_iter >= 1):
        raise ParameterError(
            f"tol, max_step and max_iter must be positive, got {tol!r}, {max_step!r}, {max_iter!r}"
        )
    fid = _frame_id(robot, frame)
    data = robot.data
    orientation = R_star is not None
    for iteration in range(max_iter + 1):
        e_p, e_r = _pose_error(_placement(robot, data, q, fid), p_star, R_star)
        ep, er = float(np.linalg.norm(e_p)), float(np.linalg.norm(e_r))
        if ep <= tol and er <= tol:
            break
        if iteration == max_iter:
            raise UnreachableTargetError(
                f"inverse kinematics of frame {robot.model.frames[fid].name!r} did not reach "
                f"position {p_star.tolist()} m in {max_iter} steps from q0 = {np.asarray(q0)!r}: "
                f"position error {ep:.3g} m, orientation error {er:.3g} rad, expected both "
                f"<= {tol:g}"
            )
        e = np.concatenate([e_p, e_r]) if orientation else e_p
        dq = wrist_center_step(robot, q, e, frame=frame, orientation=orientation, damping=damping)
        largest = np.abs(dq).max()
        if largest > max_step:
            dq *= max_step / largest
        q = q + dq
    _check_limits(robot, q, f"inverse-kinematics solution for position {p_star.tolist()} m")
    return InverseKinematicsSolution(
        q=q, position_error=ep, orientation_error=er, iterations=iteration
    )


def _check_limits(robot: ElasticJointRobot, q: NDArray, what: str) -> None:
    try:
        robot.check_configuration(q)
    except ConfigurationError as err:
        raise UnreachableTargetError(f"{what}: {err}") from err


def straight_line(start: ArrayLike, end: ArrayLike, num: int) -> NDArray:
    """``num`` equally spaced points from ``start`` to ``end``, both included.

    Parameters
    ----------
    start, end : array_like, shape (3,)
        End points (m).
    num : int
        Number of points, at least 2.

    Returns
    -------
    ndarray, shape (num, 3)
        The points (m).
    """
    a, b = _position(start, "start"), _position(end, "end")
    if int(num) != num or num < 2:
        raise ParameterError(f"num must be an integer >= 2, got {num!r}")
    return np.linspace(a, b, int(num))


def solve_ik_path(
    robot: ElasticJointRobot,
    positions: ArrayLike,
    q0: ArrayLike,
    *,
    rotation: ArrayLike | None = None,
    frame: str | None = None,
    start_index: int | None = None,
    tol: float = 1e-12,
    max_iter: int = 100,
    max_step: float = 0.2,
    damping: float = 0.0,
) -> InverseKinematicsPath:
    """Configurations along an end-effector path, by continuation (:func:`solve_ik`).

    The point ``start_index`` is solved from ``q0``; then the path is followed outward in
    both directions, each point started from the solution of its neighbour. With the
    minimal-norm wrist-centre step this keeps one branch of the redundancy along the path
    (seed 000, §2.3, §2.6.1).

    Parameters
    ----------
    robot : ElasticJointRobot
        The robot.
    positions : array_like, shape (n_points, 3)
        Target positions of the task frame (m), e.g. from :func:`straight_line`.
    q0 : array_like, shape (n,)
        Initial guess for the point ``start_index`` (rad).
    rotation : array_like, shape (3, 3) or (n_points, 3, 3), optional
        Target orientation, one for the whole path or one per point; free if omitted.
    frame : str, optional
        Task frame; the end-effector port by default.
    start_index : int, optional
        Point solved first. Default: the point nearest to the frame's position at ``q0``
        (the first of equally near points).
    tol, max_iter, max_step, damping
        As for :func:`solve_ik` (m and rad, –, rad, m or rad).

    Returns
    -------
    InverseKinematicsPath

    Raises
    ------
    UnreachableTargetError
        If a point cannot be reached (see :func:`solve_ik`); the point is named.
    """
    P = np.asarray(positions, dtype=float)
    if P.ndim != 2 or P.shape[1] != 3 or P.shape[0] < 1 or not np.all(np.isfinite(P)):
        raise ParameterError(f"positions must be finite, shape (n_points, 3), got {P.shape}")
    n_points = P.shape[0]
    if rotation is None:
        rotations = [None] * n_points
    else:
        Rs = np.asarray(rotation, dtype=float)
        if Rs.shape == (3, 3):
            rotations = [Rs] * n_points
        elif Rs.shape == (n_points, 3, 3):
            rotations = list(Rs)
        else:
            raise ParameterError(
                f"rotation must have shape (3, 3) or ({n_points}, 3, 3), got {Rs.shape}"
            )
    q_init = _initial_guess(robot, q0)
    if start_index is None:
        fid = _frame_id(robot, frame)
        p0 = _placement(robot, robot.data, q_init, fid).translation
        start_index = int(np.argmin(np.linalg.norm(P - p0, axis=1)))
    if not (0 <= start_index < n_points):
        raise ParameterError(f"start_index must be in [0, {n_points - 1}], got {start_index}")
    options = dict(frame=frame, tol=tol, max_iter=max_iter, max_step=max_step, damping=damping)
    solutions: list[InverseKinematicsSolution | None] = [None] * n_points
    order = [start_index, *range(start_index + 1, n_points), *range(start_index - 1, -1, -1)]
    for k in order:
        if k == start_index:
            guess = q_init
        else:
            neighbour = solutions[k - 1 if k > start_index else k + 1]
            assert neighbour is not None
            guess = neighbour.q
        try:
            solutions[k] = solve_ik(robot, P[k], guess, rotation=rotations[k], **options)
        except UnreachableTargetError as err:
            raise UnreachableTargetError(f"path point {k} ({P[k].tolist()} m): {err}") from err
    done = [s for s in solutions if s is not None]
    return InverseKinematicsPath(
        q=np.array([s.q for s in done]),
        positions=P.copy(),
        position_error=np.array([s.position_error for s in done]),
        orientation_error=np.array([s.orientation_error for s in done]),
        start_index=start_index,
    )


# ----------------------------------------------------------------------------- compliance search


def _direction(axis: str | ArrayLike) -> NDArray:
    if isinstance(axis, str):
        if axis not in _AXES:
            raise ParameterError(f"axis must be 'x', 'y', 'z' or a 3-vector, got {axis!r}")
        u = np.zeros(3)
        u[_AXES[axis]] = 1.0
        return u
    u = np.asarray(axis, dtype=float)
    if u.shape != (3,) or not np.all(np.isfinite(u)) or np.linalg.norm(u) == 0:
        raise ParameterError(f"axis must be 'x', 'y', 'z' or a non-zero 3-vector, got {axis!r}")
    return u / np.linalg.norm(u)


def find_compliance_configuration(
    robot: ElasticJointRobot,
    compliance: float,
    q0: ArrayLike,
    *,
    axis: str | ArrayLike = "z",
    frame: str | None = None,
    position: Mapping[str, float] | None = None,
    rotation: ArrayLike | None = None,
    joint_stiffness: ArrayLike | None = None,
    limit_exponent: int = 8,
    tol: float = 1e-10,
    max_iter: int = 500,
) -> ComplianceConfiguration:
    """Configuration with a given Cartesian compliance along an axis (seed 000, eq. 2.36).

    Solves, by sequential quadratic programming (SLSQP) within the joint limits,

    min_q Σ_i ((q_i − c_i)/h_i)^p subject to uᵀ J_v K_θ⁻¹ J_vᵀ u = ``compliance``,
    p_f(q)_k = ``position[k]`` for the given coordinates k, R_f(q) = ``rotation``,

    with J_v the translational rows of the task frame's Jacobian, u the unit axis, c and h
    the centre and half-range of the joint limits and p = ``limit_exponent`` (even). The
    objective keeps the joints away from their limits (for symmetric limits it is
    Σ (q_i/q_max,i)^p). The constraints are then polished by Gauss–Newton steps to ``tol``.
    Redundant robots have several local solutions (e.g. mirror images); the one found is
    the one nearest to ``q0`` in the sense of the iteration.

    Parameters
    ----------
    robot : ElasticJointRobot
        The robot.
    compliance : float
        Target uᵀ C u (m/N for K_θ in N·m/rad), positive.
    q0 : array_like, shape (n,)
        Initial guess (rad), within the joint limits.
    axis : {'x', 'y', 'z'} or array_like, shape (3,)
        Direction u in world axes.
    frame : str, optional
        Frame of J; the end-effector port by default.
    position : mapping, optional
        Fixed world coordinates of the frame, e.g. ``{"y": 0.0, "z": 0.2}`` (m); the others
        are free.
    rotation : array_like, shape (3, 3), optional
        Fixed orientation of the frame (world axes); free if omitted.
    joint_stiffness : array_like, shape (n,), optional
        Diagonal of K_θ (N·m/rad); the identity by default, as the seed.
    limit_exponent : int
        Even exponent p of the joint-limit objective.
    tol : float
        Tolerance on each constraint (m/N, m, rad).
    max_iter : int
        Largest number of SLSQP iterations.

    Returns
    -------
    ComplianceConfiguration

    Raises
    ------
    UnreachableTargetError
        If no configuration meeting the constraints within ``tol`` is found from ``q0``.
    ParameterError
        On a non-positive compliance, an unknown coordinate or axis, or an odd exponent.
    """
    if not (np.isfinite(compliance) and compliance > 0):
        raise ParameterError(f"compliance must be positive (m/N), got {compliance!r}")
    if int(limit_exponent) != limit_exponent or limit_exponent < 2 or limit_exponent % 2:
        raise ParameterError(f"limit_exponent must be an even integer >= 2, got {limit_exponent!r}")
    u = _direction(axis)
    R_star = _rotation(rotation)
    fixed = {k: float(v) for k, v in (position or {}).items()}
    unknown = sorted(set(fixed) - set(_AXES))
    if unknown:
        raise ParameterError(f"position keys must be among 'x', 'y', 'z', got {unknown}")
    coords = np.array([_AXES[k] for k in fixed], dtype=int)
    values = np.array([fixed[k] for k in fixed])
    q_start = robot.check_configuration(_initial_guess(robot, q0))
    k_theta = (
        np.ones(robot.n)
        if joint_stiffness is None
        else joint_vector("joint_stiffness", joint_stiffness, robot.n, positive=True)
    )
    fid = _frame_id(robot, frame)
    model = robot.model
    data = robot.data
    lo, hi = robot.joint_limits
    centre, half = 0.5 * (lo + hi), 0.5 * (hi - lo)

    def kinematics(q: NDArray) -> tuple[pin.SE3, NDArray]:
        J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)
        pin.updateFramePlacements(model, data)
        return data.oMf[fid], np.array(J)

    def residual(q: NDArray) -> NDArray:
        T, J = kinematics(q)
        Jv = J[:3]
        c = u @ (Jv / k_theta) @ Jv.T @ u
        parts = [np.array([c - compliance]), T.translation[coords] - values]
        if R_star is not None:
            parts.append(pin.log3(T.rotation @ R_star.T))
        return np.concatenate(parts)

    def objective(q: NDArray) -> float:
        return float(np.sum(((q - centre) / half) ** limit_exponent))

    def objective_gradient(q: NDArray) -> NDArray:
        x = (q - centre) / half
        return limit_exponent * x ** (limit_exponent - 1) / half

    import scipy.optimize  # imported here: only inverse kinematics needs it

    result = scipy.optimize.minimize(
        objective,
        q_start,
        jac=objective_gradient,
        method="SLSQP",
        bounds=list(zip(lo, hi, strict=True)),
        constraints=[{"type": "eq", "fun": residual}],
        options={"maxiter": int(max_iter), "ftol": 1e-14},
    )
    q = np.clip(result.x, lo, hi)
    # Gauss–Newton polish of the constraints (minimal-norm steps; the objective is flat
    # to first order along them at a constrained optimum), only near a solution.
    for _ in range(20):
        r = residual(q)
        if np.abs(r).max() <= 0.1 * tol or np.abs(r).max() > 1e-6:
            break
        h = 1e-7
        A = np.column_stack(
            [(residual(q + h * e) - residual(q - h * e)) / (2 * h) for e in np.eye(robot.n)]
        )
        q = q - np.linalg.pinv(A) @ r
    r = residual(q)
    if np.abs(r).max() > tol:
        raise UnreachableTargetError(
            f"no configuration with compliance {compliance:g} along {u.tolist()} and the "
            f"given position {fixed} / orientation was found from q0 = {np.asarray(q0)!r}: "
            f"largest constraint residual {np.abs(r).max():.3g}, expected <= {tol:g} "
            f"(optimiser: {result.message})"
        )
    _check_limits(robot, q, "compliance configuration")
    T, J = kinematics(q)
    Jv = J[:3]
    return ComplianceConfiguration(
        q=q,
        compliance=float(u @ (Jv / k_theta) @ Jv.T @ u),
        position=np.array(T.translation),
        orientation_error=0.0
        if R_star is None
        else float(np.linalg.norm(pin.log3(T.rotation @ R_star.T))),
        limit_margin=float(np.min(np.minimum(q - lo, hi - q))),
        objective=objective(q),
    )
