"""Frequency responses of state-space models, vectorized over frequency."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from compliant._validation import frequency_grid

#: The seed's frequency grid (seed 000, §2.5.1 and app. 2.9.2): 200 log-spaced points in
#: [10⁻², 10²] rad/s. Read-only: every module that needs a default grid uses this one.
DEFAULT_OMEGA = np.logspace(-2, 2, 200)
DEFAULT_OMEGA.setflags(write=False)


def det2(M: NDArray) -> NDArray:
    """Determinant of 2×2 matrices stacked on the leading axes, shape (...)."""
    return M[..., 0, 0] * M[..., 1, 1] - M[..., 0, 1] * M[..., 1, 0]


def state_space_response(
    A: NDArray, B: NDArray, C: NDArray, omega: ArrayLike, D: NDArray | None = None
) -> NDArray:
    """C (jωI − A)⁻¹ B + D at every ω, by one batched linear solve.

    Parameters
    ----------
    A : ndarray, shape (k, k)
    B : ndarray, shape (k, m)
    C : ndarray, shape (p, k)
    omega : array_like, shape (n_omega,)
        Frequencies in rad/s.
    D : ndarray, shape (p, m), optional

    Returns
    -------
    ndarray, shape (n_omega, p, m), complex
    """
    w = frequency_grid(omega)
    k = A.shape[0]
    pencil = 1j * w[:, None, None] * np.eye(k) - A
    X = np.linalg.solve(pencil, np.broadcast_to(B.astype(complex), (w.size, *B.shape)))
    out = C @ X
    return out if D is None else out + D
