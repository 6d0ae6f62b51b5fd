"""Comparing computed values with reference values (printed examples, other methods).

Eigenvalues come in any order and eigenvectors with any scale: :func:`match_values` pairs two
sets one to one, :func:`align_columns` fits each column's free scale before comparing, and
:func:`relative_error` measures the entrywise difference against the reference.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["align_columns", "align_rows", "match_values", "relative_error"]


def relative_error(computed: ArrayLike, printed: ArrayLike, floor: float = 0.01) -> float:
    """Entrywise relative error with a floor of ``floor`` times the largest printed entry.

    The difference is signed: a computed value of the opposite sign counts as an error of
    about 2.

    Parameters
    ----------
    computed, printed : array_like
        Values of the same shape.
    floor : float, optional
        Entries smaller than ``floor`` times the largest |printed| are compared relative to
        that value.

    Returns
    -------
    float
        max_k |c_k − p_k| / max(|p_k|, floor · max|p|).

    Examples
    --------
    >>> relative_error([1.25, -2.0], [1.0, -2.0])
    0.25
    >>> relative_error([-1.0], [1.0])
    2.0
    """
    c, p = np.asarray(computed), np.asarray(printed)
    scale = np.maximum(np.abs(p), floor * np.abs(p).max())
    return float(np.max(np.abs(c - p) / scale))


def match_values(computed: NDArray, printed: NDArray) -> NDArray:
    """Index into ``computed`` of the nearest value to each reference value (one to one).

    Greedy in the reference's order: each reference value takes the nearest computed value
    not taken yet.

    Examples
    --------
    >>> match_values(np.array([3.0, 1.0, 2.0]), np.array([1.1, 2.9]))
    array([1, 0])
    """
    free = list(range(len(computed)))
    idx = []
    for p in printed:
        j = min(free, key=lambda k: abs(computed[k] - p))
        free.remove(j)
        idx.append(j)
    return np.array(idx)


def align_columns(computed: NDArray, printed: NDArray, rows: slice | None = None) -> NDArray:
    """Scale each computed column onto the printed one (sign included).

    For columns defined up to a factor only (eigenvectors built from latent vectors). The
    least-squares scale is fitted on ``rows`` (default: all) and applied to the whole column,
    so the other rows are compared, not fitted.
    """
    rows = slice(None) if rows is None else rows
    out = np.empty(printed.shape, dtype=complex)
    for k in range(printed.shape[1]):
        c, p = computed[:, k], printed[:, k]
        scale = np.vdot(c[rows], p[rows]) / np.vdot(c[rows], c[rows])
        out[:, k] = c * scale
    return np.real_if_close(out, tol=1e6)


def align_rows(computed: NDArray, printed: NDArray) -> NDArray:
    """:func:`align_columns` on the rows (vectors defined up to a factor, stored as rows)."""
    return align_columns(np.asarray(computed).T, np.asarray(printed).T).T
