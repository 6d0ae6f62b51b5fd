"""Input validation shared by the models: shapes, finiteness, invertibility, definiteness."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from compliant.errors import (
    InputTypeError,
    NonFiniteError,
    NotPositiveDefiniteError,
    ParameterError,
    ShapeError,
    SingularMatrixError,
)

#: Reciprocal condition number below which a matrix is treated as singular.
RCOND_SINGULAR = 1e-12

#: Relative asymmetry ‖A − Aᵀ‖₂ / ‖A‖₂ above which a matrix is not symmetric.
SYMMETRY_RTOL = 1e-9


def real_matrix(name: str, value: ArrayLike, shape: tuple[int, int] | None = None) -> NDArray:
    """Return ``value`` as a finite 2-D float array, optionally of a given shape.

    Parameters
    ----------
    name : str
        Name used in error messages.
    value : array_like
        The matrix.
    shape : tuple of int, optional
        Required shape; ``None`` accepts any 2-D shape.

    Raises
    ------
    InputTypeError
        If the array is complex or not numeric.
    ShapeError
        If the array is not 2-D or has the wrong shape.
    NonFiniteError
        If an entry is NaN or infinite.
    """
    arr = np.asarray(value)
    if np.iscomplexobj(arr):
        raise InputTypeError(f"{name} must be a real matrix, got a complex array {value!r}")
    try:
        arr = arr.astype(float)
    except (TypeError, ValueError) as exc:
        raise InputTypeError(
            f"{name} must be a real numeric matrix, got {type(value).__name__} {value!r} ({exc})"
        ) from None
    if arr.ndim == 0 and shape == (1, 1):
        arr = arr.reshape(1, 1)
    if arr.ndim != 2:
        raise ShapeError(f"{name} must be a 2-D matrix, got an array with {arr.ndim} dimensions")
    if shape is not None and arr.shape != shape:
        raise ShapeError(f"{name} must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise NonFiniteError(f"{name} has non-finite entries (NaN or inf)")
    return arr


def square_matrix(name: str, value: ArrayLike, n: int | None = None) -> NDArray:
    """Return ``value`` as a finite square float matrix (of size ``n`` if given).

    Raises
    ------
    ShapeError
        If the matrix is not square or not ``n`` x ``n``.
    NonFiniteError
        If an entry is NaN or infinite.
    """
    arr = real_matrix(name, value)
    if arr.shape[0] != arr.shape[1]:
        raise ShapeError(f"{name} must be square, got shape {arr.shape}")
    if n is not None and arr.shape != (n, n):
        raise ShapeError(f"{name} must be {n}x{n} to match the other matrices, got {arr.shape}")
    return arr


def require_nonsingular(name: str, matrix: NDArray) -> None:
    """Raise :class:`SingularMatrixError` if ``matrix`` is numerically singular.

    The test is on the reciprocal condition number in the 2-norm, so it is invariant
    under scaling of the matrix (unit-free).
    """
    s = np.linalg.svd(matrix, compute_uv=False)
    if s.size == 0 or s[0] == 0.0 or s[-1] / s[0] < RCOND_SINGULAR:
        rcond = 0.0 if s.size == 0 or s[0] == 0.0 else s[-1] / s[0]
        raise SingularMatrixError(
            f"{name} is singular (reciprocal condition number {rcond:.3g} < {RCOND_SINGULAR:g})"
        )


def require_symmetric_positive_definite(
    name: str, matrix: NDArray, rtol: float = SYMMETRY_RTOL
) -> None:
    """Raise :class:`NotPositiveDefiniteError` unless ``matrix`` is symmetric positive definite.

    Symmetric means ‖A − Aᵀ‖₂ ≤ ``rtol`` · ‖A‖₂ (unit-free); positive definite means the
    Cholesky factorization of the symmetric part ½(A + Aᵀ) exists, i.e. every eigenvalue is
    > 0. An inertia matrix must pass both: ½ Θ̇ᵀ M Θ̇ is the kinetic energy.

    Parameters
    ----------
    name : str
        Name used in error messages.
    matrix : ndarray, shape (n, n)
        A finite square matrix.
    rtol : float
        Relative symmetry tolerance, :data:`SYMMETRY_RTOL` by default.

    Raises
    ------
    NotPositiveDefiniteError
        If the matrix is not symmetric within ``rtol`` or not positive definite.
    """
    scale = float(np.linalg.norm(matrix, 2))
    asym = float(np.linalg.norm(matrix - matrix.T, 2))
    if asym > rtol * scale:
        raise NotPositiveDefiniteError(
            f"{name} must be symmetric: ‖{name} − {name}ᵀ‖₂ / ‖{name}‖₂ = {asym / scale:.3g} "
            f"exceeds {rtol:g} ({name} = {matrix.tolist()})"
        )
    sym = 0.5 * (matrix + matrix.T)
    try:
        np.linalg.cholesky(sym)
    except np.linalg.LinAlgError:
        lowest = float(np.linalg.eigvalsh(sym).min())
        raise NotPositiveDefiniteError(
            f"{name} must be positive definite (all eigenvalues > 0), but its smallest "
            f"eigenvalue is {lowest:.6g} ({name} = {matrix.tolist()})"
        ) from None


def frequency_grid(omega: ArrayLike) -> NDArray:
    """Return ``omega`` as a non-empty, finite, non-negative 1-D float array (rad/s).

    Raises
    ------
    InputTypeError
        If ``omega`` is complex or not numeric.
    ShapeError
        If ``omega`` is not a scalar or 1-D array, or holds no frequency.
    NonFiniteError
        If an entry is NaN or infinite.
    ParameterError
        If an entry is negative.
    """
    raw = np.asarray(omega)
    if np.iscomplexobj(raw):
        raise InputTypeError(f"omega must be real frequencies (rad/s), got complex {omega!r}")
    try:
        w = np.atleast_1d(raw.astype(float))
    except (TypeError, ValueError):
        raise InputTypeError(
            f"omega must be a real numeric array of frequencies (rad/s), got {omega!r}"
        ) from None
    if w.ndim != 1:
        raise ShapeError(f"omega must be a 1-D array of frequencies, got {w.ndim} dimensions")
    if w.size == 0:
        raise ShapeError("omega must hold at least one frequency (rad/s), got an empty array")
    if not np.all(np.isfinite(w)):
        raise NonFiniteError(f"omega has non-finite entries: {w[~np.isfinite(w)]}")
    if np.any(w < 0):
        raise ParameterError(
            f"omega must be non-negative (rad/s), got {w.size - np.count_nonzero(w >= 0)} "
            f"negative entries, the lowest {w.min():.6g}"
        )
    return w


def positive_frequencies(omega: ArrayLike, reason: str) -> NDArray:
    """Return ``omega`` (as :func:`frequency_grid`) after checking every entry is > 0.

    Parameters
    ----------
    omega : array_like, shape (n_omega,)
        Frequencies (rad/s).
    reason : str
        Why ω = 0 is excluded, appended to the error message.

    Raises
    ------
    ParameterError
        If an entry is zero or negative.
    """
    w = frequency_grid(omega)
    if np.any(w == 0):
        raise ParameterError(f"omega must be positive (rad/s), got ω = 0: {reason}")
    return w


def nonnegative_integer(name: str, value: object, minimum: int = 0) -> int:
    """Return ``value`` as an ``int`` ≥ ``minimum``; bools and floats are refused.

    Raises
    ------
    ParameterError
        If ``value`` is not a Python or numpy integer (``True``/``False`` and ``1.0`` are
        refused) or is below ``minimum``.
    """
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | np.integer):
        raise ParameterError(
            f"{name} must be an integer >= {minimum}, got {type(value).__name__} {value!r}"
        )
    if value < minimum:
        raise ParameterError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def freeze_arrays(record: object) -> None:
    """Make the ndarray attributes of a frozen result (and those in its dict attributes)
    read-only: a result is a record of what was computed."""
    for value in vars(record).values():
        values = value.values() if isinstance(value, dict) else (value,)
        for v in values:
            if isinstance(v, np.ndarray):
                v.setflags(write=False)
