"""Zeros of the entries of a transfer matrix (elemental zeros).

An entry C_i (sI − A)⁻¹ B_j of a multivariable system is a SISO transfer function whose
zeros, computed from its (non-minimal) realization, include the poles of A that the entry
does not see; :func:`entry_zeros` removes those, leaving the zeros of the entry itself (e.g.
of the closed-loop compliance Jc G_cl(s) of seed 001, ch. 6).
"""

from __future__ import annotations

import control
import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["entry_zeros"]

#: A zero within this fraction of the largest pole modulus of a pole cancels that pole.
CANCEL_RTOL = 1e-6


def entry_zeros(A: ArrayLike, B: ArrayLike, C: ArrayLike, i: int, j: int) -> NDArray:
    """Zeros of the entry (i, j) of C (sI − A)⁻¹ B that do not cancel a pole of A.

    Parameters
    ----------
    A, B, C : array_like, shapes (n, n), (n, m), (p, n)
        The realization.
    i, j : int
        Output and input of the entry.

    Returns
    -------
    ndarray, complex
        The entry's zeros, those within :data:`CANCEL_RTOL` · max|λ(A)| of an eigenvalue of
        A removed.

    Examples
    --------
    >>> A = np.diag([-1.0, -2.0]); B = np.array([[1.0], [1.0]]); C = np.array([[1.0, 1.0]])
    >>> entry_zeros(A, B, C, 0, 0).real  # (s + 1.5) / ((s + 1)(s + 2)) times 2
    array([-1.5])
    """
    A, B, C = (np.asarray(x, dtype=float) for x in (A, B, C))
    poles = np.linalg.eigvals(A)
    scale = float(np.abs(poles).max(initial=1.0))
    z = control.ss(A, B[:, [j]], C[[i], :], 0).zeros()
    keep = [np.min(np.abs(poles - x)) > CANCEL_RTOL * scale for x in z]
    return np.asarray(z)[keep]
