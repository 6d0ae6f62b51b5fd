"""Frequency responses as validated objects: frequencies and data travel together."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from compliant._lti import is_lti
from compliant.errors import NonFiniteError, ParameterError, ShapeError

if TYPE_CHECKING:
    import control

__all__ = ["FrequencyResponse"]


@dataclass(frozen=True)
class FrequencyResponse:
    """Sampled frequency response H(jω) of a p×m system, possibly batched over parameters.

    Validated on construction: ω is 1-D, finite, positive and strictly increasing; the data
    are finite and have shape (*batch, n_omega, p, m).

    Parameters
    ----------
    omega : array_like, shape (n_omega,)
        Frequencies (rad/s).
    data : array_like, shape (*batch, n_omega, p, m)
        Complex response at each frequency.

    Raises
    ------
    ShapeError
        If ω is not 1-D or empty, or the data's frequency axis does not match it.
    ParameterError
        If ω is not positive and strictly increasing.
    NonFiniteError
        If ω or the data hold NaN or infinite entries.

    Examples
    --------
    >>> import numpy as np
    >>> w = np.logspace(-1, 2, 4)
    >>> fr = FrequencyResponse(w, 1.0 / (1j * w[:, None, None] + 1.0))
    >>> fr.shape, fr.batch_shape
    ((1, 1), ())
    """

    omega: NDArray
    data: NDArray

    def __post_init__(self) -> None:
        w = np.asarray(self.omega)
        if np.iscomplexobj(w):
            raise ShapeError("omega must be real frequencies (rad/s), got a complex array")
        w = w.astype(float)
        if w.ndim != 1 or w.size == 0:
            raise ShapeError(f"omega must be a non-empty 1-D array, got shape {w.shape}")
        if not np.all(np.isfinite(w)):
            raise NonFiniteError("omega has non-finite entries")
        if np.any(w <= 0) or np.any(np.diff(w) <= 0):
            raise ParameterError("omega must be positive and strictly increasing (rad/s)")
        d = np.asarray(self.data, dtype=complex)
        if d.ndim < 3 or d.shape[-3] != w.size:
            raise ShapeError(
                f"data must have shape (..., {w.size}, p, m) to match omega, got {d.shape}"
            )
        if not np.all(np.isfinite(d)):
            bad = np.argwhere(~np.isfinite(d).all(axis=(-2, -1)))
            raise NonFiniteError(
                f"response has non-finite entries at {len(bad)} (point, frequency) pairs, "
                f"first at ω = {w[bad[0][-1]]:.6g} rad/s"
            )
        w.setflags(write=False)
        d.setflags(write=False)
        object.__setattr__(self, "omega", w)
        object.__setattr__(self, "data", d)

    @property
    def shape(self) -> tuple[int, int]:
        """(p, m), outputs × inputs."""
        return self.data.shape[-2:]

    @property
    def batch_shape(self) -> tuple[int, ...]:
        """Shape of the parameter batch (``()`` for one system)."""
        return self.data.shape[:-3]

    @classmethod
    def from_frd(cls, frd: control.FrequencyResponseData) -> FrequencyResponse:
        """From python-control's ``FrequencyResponseData`` (its ``fresp`` is (p, m, n_omega))."""
        if not is_lti(frd, "FrequencyResponseData"):
            raise ParameterError(f"expected a FrequencyResponseData, got {type(frd).__name__}")
        order = np.argsort(frd.omega)
        return cls(np.asarray(frd.omega)[order], np.moveaxis(frd.frdata, -1, 0)[order])

    @classmethod
    def from_model(cls, sys: control.LTI, omega: ArrayLike) -> FrequencyResponse:
        """Sample a python-control model at ``omega`` (rad/s)."""
        w = np.asarray(omega, dtype=float)
        data = np.asarray(sys(1j * w)).reshape(sys.noutputs, sys.ninputs, w.size)
        return cls(w, np.moveaxis(data, -1, 0))

    def to_frd(self) -> control.FrequencyResponseData:
        """As python-control's ``FrequencyResponseData`` (single systems only)."""
        if self.batch_shape:
            raise ShapeError(f"a batch {self.batch_shape} has no single FrequencyResponseData")
        import control

        return control.frd(np.moveaxis(self.data, 0, -1), self.omega)
