"""Simulation results as labelled time series: :class:`xarray.Dataset` with units in attrs.

Every data variable has ``attrs["units"]`` (SI) and ``attrs["long_name"]``; the coordinate
``time`` is in seconds; vector quantities carry a second dimension (``axis`` for x, y, z;
``joint`` for joint vectors). Scenario metadata (parameters, the located events) go into the
Dataset's own attrs.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import xarray as xr
from numpy.typing import ArrayLike

from compliant.errors import ShapeError

__all__ = ["Variable", "time_series"]

#: (dims after "time", values, units, long name) of one data variable.
Variable = tuple[tuple[str, ...], ArrayLike, str, str]


def time_series(
    time: ArrayLike,
    variables: Mapping[str, Variable],
    coords: Mapping[str, Sequence[Any]] | None = None,
    attrs: Mapping[str, Any] | None = None,
) -> xr.Dataset:
    """Build a Dataset of time series with units.

    Parameters
    ----------
    time : array_like, shape (n_t,)
        Sample times (s).
    variables : mapping of str to (dims, values, units, long_name)
        ``dims`` are the dimensions after ``time`` (``()`` for a scalar series); ``values``
        has shape (n_t, ...) matching them; ``units`` a unit string ("N", "m/s", "1" for a
        dimensionless quantity); ``long_name`` a description.
    coords : mapping of str to sequence, optional
        Labels of the extra dimensions (e.g. ``{"axis": ["x", "y", "z"]}``).
    attrs : mapping, optional
        Dataset attributes (scenario parameters, notes).

    Returns
    -------
    xarray.Dataset

    Raises
    ------
    ShapeError
        If a variable's values do not have one row per time and one axis per dimension.

    Examples
    --------
    >>> ds = time_series([0.0, 0.1], {"f": ((), [1.0, 2.0], "N", "force")})
    >>> ds["f"].attrs["units"], float(ds["f"][1])
    ('N', 2.0)
    """
    t = np.asarray(time, dtype=float)
    data = {}
    for name, (dims, values, units, long_name) in variables.items():
        v = np.asarray(values)
        if v.ndim != 1 + len(dims) or v.shape[0] != t.size:
            raise ShapeError(
                f"variable {name!r} must have shape ({t.size}, ...) with {len(dims)} extra "
                f"dimensions {dims}, got {v.shape}"
            )
        data[name] = xr.DataArray(
            v, dims=("time", *dims), attrs={"units": units, "long_name": long_name}
        )
    coordinates: dict[str, Any] = {
        "time": xr.DataArray(t, dims=("time",), attrs={"units": "s", "long_name": "time"})
    }
    coordinates.update({k: list(v) for k, v in (coords or {}).items()})
    return xr.Dataset(data, coords=coordinates, attrs=dict(attrs or {}))
