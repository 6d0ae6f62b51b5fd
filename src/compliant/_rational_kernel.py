"""Rational functions num(s)/den(s) evaluated on a grid, compiled: one pass per polynomial pair.

A regulator grid's responses G(jω) = num(jω)/den(jω) are evaluated for every parameter set at
every frequency of the analysis grid (hundreds of thousands of values per chunk). In numpy each
Horner step and the division is a pass with a temporary of that size; :func:`rational_on_grid`
computes each value in registers, with the operations of the numpy evaluation in their order
(Horner's rule from a zero start, numpy's complex division): on the imaginary axis, where
regulators are evaluated, the values are the same bits (``tests/test_kernels.py``); off it
numpy's vectorized complex products may round differently. The performance costs evaluate
the regulators on their own grid with :func:`compliant.twoport.kernels.rational_response`,
which divides as numba does: the two agree to rounding, and each keeps the bits of the results
built on it (the full study's optimum table picks among parameter sets whose global costs tie
to rounding, so a last-bit change of C_β or C_T moves a few of its rows). Compiled once per
machine (numba's cache).
"""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray

from compliant._complex_kernel import numpy_div

__all__ = ["rational_on_grid"]

_JIT = {"cache": True, "error_model": "numpy", "nogil": True}


@numba.njit(**_JIT)
def rational_on_grid(num: NDArray, den: NDArray, s: NDArray) -> NDArray:
    """num(s)/den(s) for B coefficient pairs at every point of s.

    Parameters
    ----------
    num, den : ndarray, shapes (B, n_num), (B, n_den)
        Coefficients, highest power first.
    s : ndarray, shape (n_s,), complex
        The points.

    Returns
    -------
    ndarray, shape (B, n_s), complex
        The ratio (numpy's division: inf or NaN where den(s) = 0).
    """
    B, n_s = num.shape[0], s.size
    out = np.empty((B, n_s), dtype=np.complex128)
    for b in range(B):
        for k in range(n_s):
            x = s[k]
            p = 0j
            for c in num[b]:
                p = p * x + c
            q = 0j
            for c in den[b]:
                q = q * x + c
            out[b, k] = numpy_div(p, q)
    return out
