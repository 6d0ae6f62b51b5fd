"""Labelled results: arrays over a regulator grid as xarray data with named coordinates.

A regulator grid (e.g. ``Admittance(gain=g[:, None], time_constant=t)``) knows which parameter
varies along which axis; :func:`labelled` turns any array over that grid (costs, margins,
responses with their frequency and port axes) into an :class:`xarray.DataArray` whose
dimensions are the parameter names, with their values and units.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from compliant.controllers import Regulator
from compliant.errors import ShapeError

__all__ = ["PARAMETER_UNITS", "grid_axes", "labelled"]

#: Units of the regulators' parameters (force in N, velocity in m/s).
PARAMETER_UNITS = {
    "gain": "m/(N·s)",
    "time_constant": "s",
    "kp": "m/(N·s)",
    "ki": "m/(N·s²)",
    "zero": "rad/s",
    "pole": "rad/s",
}


def grid_axes(regulator: Regulator) -> tuple[tuple[str, ...], dict[str, NDArray]]:
    """Names and coordinates of a regulator grid's axes.

    An axis along which exactly one parameter varies (and that parameter varies along no
    other axis) takes the parameter's name and values; any other axis is ``batch_k``.

    Parameters
    ----------
    regulator : Regulator

    Returns
    -------
    dims : tuple of str
        One name per axis of ``regulator.batch_shape``.
    coords : dict of str to ndarray
        1-D values of the named axes.
    """
    shape = regulator.batch_shape
    nd = len(shape)
    padded = {
        name: np.reshape(np.asarray(v), (1,) * (nd - np.ndim(v)) + np.shape(v))
        for name, v in regulator.parameters().items()
    }
    dims, coords = [], {}
    for k, size in enumerate(shape):
        varying = [n for n, v in padded.items() if v.shape[k] > 1]
        if size > 1 and len(varying) == 1 and sum(s > 1 for s in padded[varying[0]].shape) == 1:
            name = varying[0]
            dims.append(name)
            coords[name] = padded[name].reshape(-1)
        else:
            dims.append(f"batch_{k}")
    return tuple(dims), coords


def labelled(
    values: ArrayLike,
    regulator: Regulator,
    *,
    name: str,
    units: str,
    trailing: Sequence[str] = (),
    trailing_coords: Mapping[str, ArrayLike] | None = None,
) -> object:
    """``values`` over the regulator grid as a labelled :class:`xarray.DataArray`.

    Parameters
    ----------
    values : array_like, shape (*regulator.batch_shape, *trailing)
        E.g. a cost map, or a two-port response with trailing (omega, output, input) axes.
    regulator : Regulator
        The grid the values were computed on.
    name, units : str
        Name and units of the values.
    trailing : sequence of str
        Names of the axes after the grid's.
    trailing_coords : mapping of str to array_like, optional
        Their coordinates (e.g. ``{"omega": omega}``).

    Returns
    -------
    xarray.DataArray

    Raises
    ------
    ShapeError
        If ``values`` does not start with the grid's shape or ``trailing`` does not name the
        remaining axes.
    """
    import xarray as xr

    v = np.asarray(values)
    dims, coords = grid_axes(regulator)
    if v.shape[: len(dims)] != regulator.batch_shape or v.ndim != len(dims) + len(trailing):
        raise ShapeError(
            f"values of shape {v.shape} do not match the grid {regulator.batch_shape} followed "
            f"by the axes {tuple(trailing)}"
        )
    out = xr.DataArray(v, dims=(*dims, *trailing), name=name, attrs={"units": units})
    for dim, c in coords.items():
        out = out.assign_coords({dim: (dim, c, {"units": PARAMETER_UNITS.get(dim, "")})})
    for dim, c in (trailing_coords or {}).items():
        out = out.assign_coords({dim: (dim, np.asarray(c))})
    return out
