"""Frequency responses of state-space models, vectorized over frequency."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from compliant._validation import frequency_grid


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
