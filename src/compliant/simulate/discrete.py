"""Discrete controller blocks: sampled LTI systems and the sample delay.

A continuous design (a regulator, a compensator) runs on the computer as its Tustin (bilinear)
discretization, as :class:`~compliant.twoport.OuterLoop` assumes for the regulators, or as its
zero-order-hold equivalent. :class:`DelayLine` holds a signal for a whole number of samples (the
computation delay).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from typing import Literal

import control
import numpy as np
import scipy.signal
from numpy.typing import ArrayLike, NDArray

from compliant.errors import InputTypeError, ParameterError, ShapeError
from compliant.simulate.integrator import Propagator, balancing

__all__ = ["DelayLine", "DiscreteSystem", "zero_order_hold"]


def zero_order_hold(A: ArrayLike, B: ArrayLike, sample_time: float) -> tuple[NDArray, NDArray]:
    """Exact zero-order-hold discretization: A_d = e^{AT}, B_d = ∫₀ᵀ e^{sA} ds B.

    Parameters
    ----------
    A : array_like, shape (n, n)
        State matrix (1/s).
    B : array_like, shape (n, m)
        Input matrix.
    sample_time : float
        T (s), > 0.

    Returns
    -------
    A_d, B_d : ndarray, shapes (n, n), (n, m)
    """
    if not (isinstance(sample_time, int | float) and np.isfinite(sample_time) and sample_time > 0):
        raise ParameterError(f"sample_time must be positive (s), got {sample_time!r}")
    Am, Bm = np.atleast_2d(np.asarray(A, dtype=float)), np.asarray(B, dtype=float)
    P = Propagator(Am, balancing(Am))(float(sample_time))
    return np.eye(Am.shape[0]) + P @ Am, P @ Bm.reshape(Am.shape[0], -1)


class DiscreteSystem:
    """x⁺ = A x + B u, y = C x + D u at one sample time: the sampled form of a continuous LTI.

    Parameters
    ----------
    systems : sequence of control.StateSpace or control.TransferFunction
        Continuous-time systems, stacked block-diagonally (inputs and outputs concatenated
        in the order given).
    sample_time : float
        T (s), > 0.
    method : {"tustin", "zoh"}
        Bilinear transform, or the exact zero-order-hold equivalent.

    Raises
    ------
    InputTypeError
        If an entry is not a python-control LTI system, or is discrete-time.
    ParameterError
        If the sample time is not positive or the method is unknown.
    """

    def __init__(
        self,
        systems: Sequence[control.StateSpace | control.TransferFunction],
        sample_time: float,
        method: Literal["tustin", "zoh"] = "tustin",
    ) -> None:
        if not (
            isinstance(sample_time, int | float) and np.isfinite(sample_time) and sample_time > 0
        ):
            raise ParameterError(f"sample_time must be positive (s), got {sample_time!r}")
        if method not in ("tustin", "zoh"):
            raise ParameterError(f"method must be 'tustin' or 'zoh', got {method!r}")
        blocks = []
        for sys in systems:
            if not isinstance(sys, control.StateSpace | control.TransferFunction):
                raise InputTypeError(
                    f"systems must be python-control LTI systems, got {type(sys).__name__}"
                )
            if sys.dt not in (0, None):
                raise InputTypeError("systems must be continuous-time (dt = 0)")
            ss = sys if isinstance(sys, control.StateSpace) else control.ss(sys)
            A, B, C, D = (
                np.atleast_2d(np.asarray(m, dtype=float)) for m in (ss.A, ss.B, ss.C, ss.D)
            )
            n = ss.nstates
            A, B, C = A.reshape(n, n), B.reshape(n, ss.ninputs), C.reshape(ss.noutputs, n)
            if n:
                kind = "bilinear" if method == "tustin" else "zoh"
                A, B, C, D, _ = scipy.signal.cont2discrete((A, B, C, D), sample_time, method=kind)
            blocks.append((A, B, C, D))
        sizes = np.array([(b[0].shape[0], b[1].shape[1], b[2].shape[0]) for b in blocks])
        n, n_in, n_out = (int(v) for v in sizes.sum(axis=0)) if blocks else (0, 0, 0)
        self.A, self.B = np.zeros((n, n)), np.zeros((n, n_in))
        self.C, self.D = np.zeros((n_out, n)), np.zeros((n_out, n_in))
        i = j = k = 0
        for (A, B, C, D), (ni, nj, nk) in zip(blocks, sizes, strict=True):
            self.A[i : i + ni, i : i + ni] = A
            self.B[i : i + ni, j : j + nj] = B
            self.C[k : k + nk, i : i + ni] = C
            self.D[k : k + nk, j : j + nj] = D
            i, j, k = i + ni, j + nj, k + nk
        self.sample_time = float(sample_time)
        self.state = np.zeros(self.A.shape[0])

    @property
    def n_inputs(self) -> int:
        """Number of inputs."""
        return self.B.shape[1]

    @property
    def n_outputs(self) -> int:
        """Number of outputs."""
        return self.C.shape[0]

    def step(self, u: ArrayLike) -> NDArray:
        """Output y_k = C x_k + D u_k, then advance x_{k+1} = A x_k + B u_k.

        Parameters
        ----------
        u : array_like, shape (n_inputs,)
            Input at this sample.

        Raises
        ------
        ShapeError
            If ``u`` has the wrong length.
        """
        uu = np.asarray(u, dtype=float).reshape(-1)
        if uu.size != self.n_inputs:
            raise ShapeError(f"u must have {self.n_inputs} entries, got {uu.size}")
        y = self.C @ self.state + self.D @ uu
        self.state = self.A @ self.state + self.B @ uu
        return y


class DelayLine:
    """Output the input of ``samples`` samples ago (zeros before that).

    Parameters
    ----------
    samples : int
        Delay d ≥ 0 (0 passes the input through).
    width : int
        Length of the delayed vector, ≥ 1.

    Raises
    ------
    ParameterError
        If ``samples`` or ``width`` is not an integer in range.

    Examples
    --------
    >>> line = DelayLine(samples=1, width=1)
    >>> [float(line.push([v])[0]) for v in (1.0, 2.0, 3.0)]
    [0.0, 1.0, 2.0]
    """

    def __init__(self, samples: int, width: int) -> None:
        for name, value, low in (("samples", samples, 0), ("width", width, 1)):
            if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < low:
                raise ParameterError(f"{name} must be an integer >= {low}, got {value!r}")
        self._buffer: deque[NDArray] = deque(
            [np.zeros(width) for _ in range(samples)], maxlen=samples + 1
        )
        self.width = int(width)

    def push(self, value: ArrayLike) -> NDArray:
        """Insert this sample's value; return the value of ``samples`` samples ago.

        Parameters
        ----------
        value : array_like, shape (width,)
            The value at this sample.
        """
        v = np.asarray(value, dtype=float).reshape(self.width)
        self._buffer.append(v.copy())
        return self._buffer.popleft() if len(self._buffer) > 1 else self._buffer[0].copy()
