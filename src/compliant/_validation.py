"""Input validation shared by the models: shapes, finiteness, invertibility."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from compliant.errors import NonFiniteError, ShapeError, SingularMatrixError

#: Reciprocal condition number below which a matrix is treated as singular.
RCOND_SINGULAR = 1e-12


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
    ShapeError
        If the array is not 2-D, has the wrong shape or is complex.
    NonFiniteError
        If an entry is NaN or infinite.
    """
    arr = np.asarray(value)
    if np.iscomplexobj(arr):
        raise ShapeError(f"{name} must be real, got a complex array")
    try:
        arr = arr.astype(float)
    except (TypeError, ValueError) as exc:
        raise ShapeError(f"{name} must be a numeric array: {exc}") from None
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


def frequency_grid(omega: ArrayLike) -> NDArray:
    """Return ``omega`` as a finite, non-negative 1-D float array (rad/s).

    Raises
    ------
    ShapeError
        If ``omega`` is not a scalar or 1-D array.
    NonFiniteError
        If an entry is NaN or infinite.
    """
    w = np.atleast_1d(np.asarray(omega, dtype=float))
    if w.ndim != 1:
        raise ShapeError(f"omega must be a 1-D array of frequencies, got {w.ndim} dimensions")
    if not np.all(np.isfinite(w)):
        raise NonFiniteError("omega has non-finite entries")
    if np.any(w < 0):
        raise ShapeError("omega must be non-negative (rad/s)")
    return w
