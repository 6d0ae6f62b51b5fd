"""What a margin analyses: the two-port as a problem on a frequency grid (seed 000, eq. 2.3).

A two-port reaches the margin as a :class:`~compliant.twoport.TwoPort` (with its axis), a
python-control 2×2 system or a frequency response. :func:`problem_of` turns a model into an
:class:`AnalysisProblem` (its response on the grid, computed when first needed, its response at
any frequency, its realization and, for a TwoPort, the factored modal form the certified search
evaluates); :func:`frequency_response_of` validates a sampled response; :func:`extended_grid` is
the grid the search starts from.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from compliant._frequency import DEFAULT_OMEGA, state_space_response
from compliant._lti import is_lti
from compliant._validation import frequency_grid, positive_frequencies
from compliant.errors import ParameterError, ShapeError, UnsupportedModelError
from compliant.response import FrequencyResponse
from compliant.robust.certify import FactoredModalForm, ModalForm
from compliant.twoport.model import AxisTwoPort, ZeroExpansion

if TYPE_CHECKING:
    import control

__all__ = [
    "EXTENSION_ABOVE",
    "EXTENSION_BELOW",
    "AnalysisProblem",
    "analysis_grid",
    "expansion_of",
    "extended_grid",
    "frequency_response_of",
    "modal_form_of",
    "problem_of",
]

#: Decades searched below and above the requested grid (see :func:`extended_grid`).
EXTENSION_BELOW = 2.0
EXTENSION_ABOVE = 3.0


def analysis_grid(omega: ArrayLike | None) -> NDArray:
    """The analysis grid: positive frequencies, sorted, without repeats."""
    if omega is None:
        return DEFAULT_OMEGA
    return np.unique(positive_frequencies(omega, "the impedances have a pole at s = 0"))


def extended_grid(omega: ArrayLike) -> NDArray:
    """``omega`` with EXTENSION_BELOW decades below and EXTENSION_ABOVE above, at its density.

    Parameters
    ----------
    omega : array_like, shape (n_omega,)
        Positive, increasing frequencies (rad/s).
    """
    w = np.unique(frequency_grid(omega))
    decades = max(np.log10(w[-1] / w[0]), 1.0)
    density = max(w.size / decades, 20.0)
    below = np.logspace(
        np.log10(w[0]) - EXTENSION_BELOW, np.log10(w[0]), int(density * EXTENSION_BELOW) + 1
    )[:-1]
    above = np.logspace(
        np.log10(w[-1]), np.log10(w[-1]) + EXTENSION_ABOVE, int(density * EXTENSION_ABOVE) + 1
    )[1:]
    return np.concatenate([below, w, above])


#: Relative size of D (against the largest |Y(jω)| on the grid) treated as rounding of D = 0.
D_TOLERANCE = 1e-9


@dataclass(frozen=True)
class AnalysisProblem:
    """A two-port on a frequency grid, as the margin analyses it (fields in the order built)."""

    grid_response: Callable[[], NDArray]  # () -> Y on omega, (..., n_omega, 2, 2)
    omega: NDArray
    response_at: object  # callable ω of shape (..., k) -> (..., k, 2, 2), or None
    realization: tuple[NDArray, NDArray, NDArray] | None
    stability_method: str
    rational: bool  # the response is the realization's (no delay): certifiable
    # callable: two-port indices -> their modal form (shared robot part), or None
    modal_form: object = None
    # callable: () -> the two-ports' ZeroExpansion (flat batch), or None
    expansion: object = None
    # callable: flat batch indices -> (H on omega, their g_o, g_e) of a TwoPort, or None
    rows_factors: object = None

    @cached_property
    def Y(self) -> NDArray:
        """The response on ``omega``, computed when first needed."""
        return self.grid_response()

    @property
    def batch(self) -> tuple[int, ...]:
        """Batch shape of the two-ports (from the realization, without computing Y)."""
        if self.realization is None:
            return self.Y.shape[:-3]
        return np.broadcast_shapes(*(x.shape[:-2] for x in self.realization))


def _lti_realization(sys: control.LTI) -> control.StateSpace:
    """A stable-where-the-model-is realization of a python-control 2x2 system.

    A transfer function is realized entry by entry (each entry's own poles), never through
    a common-denominator realization: for high-order mechanical models the latter can carry
    spurious unstable poles (the entries' polynomials hold coefficients over 100 decades).
    """
    import control

    if isinstance(sys, control.StateSpace):
        return sys
    blocks = [[control.ss(sys[i, j]) for j in range(2)] for i in range(2)]
    n = [[b.nstates for b in row] for row in blocks]
    N = sum(map(sum, n))
    A = np.zeros((N, N))
    B = np.zeros((N, 2))
    C = np.zeros((2, N))
    D = np.zeros((2, 2))
    k = 0
    for i in range(2):
        for j in range(2):
            blk, m = blocks[i][j], n[i][j]
            A[k : k + m, k : k + m] = blk.A
            B[k : k + m, j] = blk.B[:, 0]
            C[i, k : k + m] = blk.C[0]
            D[i, j] = blk.D[0, 0]
            k += m
    return control.ss(A, B, C, D)


def _factored_form(
    twoport: AxisTwoPort, axis: int | str, omega: NDArray, index: NDArray
) -> FactoredModalForm:
    """Modal form of the two-ports ``index`` of a TwoPort: one shared robot part, checked."""
    f = twoport.axis_factors(axis)
    H, go, ge = twoport.axis_factor_response(omega, axis)
    flat = lambda x: x.reshape(-1, *x.shape[-2:])[index]  # noqa: E731
    regulators = tuple(tuple(flat(x) for x in r) for r in (f.regulator_o, f.regulator_e))
    responses = tuple(g.reshape(-1, omega.size)[index] for g in (go, ge))
    return FactoredModalForm.from_factors(f.A, f.B, f.C, regulators, omega, H, responses)


def _factor_rows(
    twoport: AxisTwoPort, axis: int | str, omega: NDArray, rows: NDArray
) -> tuple[NDArray, NDArray, NDArray]:
    """H = [Y₀ | n] on ``omega`` and the regulators' responses of the two-ports ``rows``."""
    H, go, ge = twoport.axis_factor_response(omega, axis)
    return H, go.reshape(-1, omega.size)[rows], ge.reshape(-1, omega.size)[rows]


def _factored_expansion(twoport: AxisTwoPort, axis: int | str) -> ZeroExpansion:
    """The TwoPort's two-ports about s = 0 from the shared robot part and the regulators."""
    f = twoport.axis_factors(axis)
    flat = lambda x: x.reshape(-1, *x.shape[-2:])  # noqa: E731
    regulators = tuple(tuple(flat(x) for x in r) for r in (f.regulator_o, f.regulator_e))
    return ZeroExpansion.from_factors(f.A, f.B, f.C, regulators)


def expansion_of(prob: AnalysisProblem) -> ZeroExpansion | None:
    """The two-ports' expansion about s = 0 (a TwoPort's, from its factors), or None."""
    return prob.expansion() if prob.expansion is not None else None


def modal_form_of(
    prob: AnalysisProblem, index: NDArray, omega: NDArray
) -> ModalForm | FactoredModalForm:
    """Modal form of the two-ports ``index`` (flat batch indices) of the problem."""
    if prob.modal_form is not None:
        return prob.modal_form(index)
    batch = prob.Y.shape[:-3]
    n = int(np.prod(batch))
    A, B, C = (
        np.broadcast_to(x, (*batch, *x.shape[-2:])).reshape(n, *x.shape[-2:])[index]
        for x in prob.realization
    )
    return ModalForm.from_realization(A, B, C, omega, prob.Y.reshape(n, omega.size, 2, 2)[index])


def problem_of(twoport: object, omega: NDArray, axis: int | str | None) -> AnalysisProblem:
    """A model (TwoPort with ``axis``, or a python-control 2×2 system) as a problem on
    ``omega``; typed errors for anything else."""
    if isinstance(twoport, AxisTwoPort):
        if axis is None:
            raise ParameterError(
                "a TwoPort is reduced to one Cartesian axis: pass axis= ('x', 'y', 'z', "
                "'rx', 'ry' or 'rz')"
            )

        def response_at(w: NDArray) -> NDArray:
            return twoport.axis_response_at(w, axis)

        delayed = twoport.delay > 0
        return AnalysisProblem(
            lambda: twoport.axis_response(omega, axis),
            omega,
            response_at,
            twoport.axis_realization(axis),
            "pade" if delayed else "poles",
            not delayed,
            lambda index: _factored_form(twoport, axis, omega, index),
            lambda: _factored_expansion(twoport, axis),
            lambda rows: _factor_rows(twoport, axis, omega, rows),
        )
    if is_lti(twoport, "TransferFunction", "StateSpace"):
        if twoport.ninputs != 2 or twoport.noutputs != 2:
            raise ShapeError(f"the two-port must be 2x2, got {twoport.noutputs}x{twoport.ninputs}")
        if not twoport.isctime():
            raise UnsupportedModelError("the two-port must be a continuous-time system")
        sys = _lti_realization(twoport)
        A, B, C, D = (np.asarray(x, dtype=float) for x in (sys.A, sys.B, sys.C, sys.D))
        Y = state_space_response(A, B, C, omega)
        size = float(np.abs(Y).max(initial=0.0))
        if np.abs(D).max(initial=0.0) > D_TOLERANCE * size:
            raise UnsupportedModelError(
                f"the two-port must be strictly proper: |D| = {np.abs(D).max():.3g} exceeds "
                f"{D_TOLERANCE:g} x max|Y(jω)| = {D_TOLERANCE * size:.3g} (a mechanical "
                "admittance with mass has D = 0)"
            )

        def response_at(w: NDArray) -> NDArray:
            return state_space_response(A, B, C, w.ravel()).reshape(*w.shape, 2, 2)

        return AnalysisProblem(lambda: Y, omega, response_at, (A, B, C), "poles", True)
    raise ParameterError(
        "twoport must be a TwoPort, a python-control 2x2 StateSpace or TransferFunction, a "
        f"FrequencyResponse or FrequencyResponseData; got {type(twoport).__name__}"
    )


def frequency_response_of(twoport: object, omega: NDArray | None) -> FrequencyResponse | None:
    """The input as a validated FrequencyResponse, or None for a model."""
    if isinstance(twoport, FrequencyResponse):
        fr = twoport
    elif is_lti(twoport, "FrequencyResponseData"):
        fr = FrequencyResponse.from_frd(twoport)
    elif isinstance(twoport, np.ndarray | list | tuple):
        if omega is None:
            raise ParameterError("a response given as an array needs its omega")
        fr = FrequencyResponse(np.asarray(omega, dtype=float), np.asarray(twoport))
    else:
        return None
    if fr.shape != (2, 2):
        raise ShapeError(f"the two-port response must be 2x2 per frequency, got {fr.shape}")
    if omega is not None and not (
        np.shape(omega) == fr.omega.shape and np.allclose(omega, fr.omega, rtol=1e-12)
    ):
        raise ShapeError("omega does not match the frequencies of the response given")
    return fr
