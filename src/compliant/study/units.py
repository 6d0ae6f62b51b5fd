"""Units of work of a study and the parameter grids of its refinement levels (app. 2.9.2).

A unit is one configuration × one axis × one structure × one chunk of that structure's
parameter grid at one refinement level; :func:`~compliant.study.evaluate_unit` evaluates it in
one vectorized call. A unit computes everything of its sets (``kind="full"``), their costs
only (``"costs"``), their margins only (``"margin"``: the sets a pruned evaluation asks
for, anywhere in the grid, with their positions in ``indices``) or the cheap part of the
margin that can decide a set without the certified search (``"screen"``, likewise). Level 0
uses the structures' grids. The grid of level k ≥ 1 at a configuration and axis is a
deterministic function of the results of levels 0 … k − 1 there (:func:`refined_grid`), so a
resumed run plans exactly the units an uninterrupted one would.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from compliant.study.scoring import Block, optimum, score
from compliant.study.spec import StructureSpec, StudySpec

__all__ = ["Unit", "chunk_grid", "flat_grid", "level_zero_grids", "refined_grid"]

#: (structure name, configuration index, axis) → parameter name → values along that axis.
Grids = dict[tuple[str, int, str], dict[str, NDArray]]


@dataclass(frozen=True, kw_only=True, eq=False)
class Unit:
    """One chunk of one structure's grid at one configuration, axis and refinement level.

    Attributes
    ----------
    level : int
        Refinement level, 0 for the structure's own grid.
    structure : str
        Name of the structure (:attr:`StructureSpec.name`).
    configuration : int
        Index into the study's configurations.
    axis : str
        "x", "y" or "z".
    chunk : int
        Index of the chunk in the flattened (C-order) grid.
    start : int
        Position of the chunk's first parameter set in the flattened grid.
    parameters : dict of str to ndarray
        Parameter name → values, shape (size,): the chunk's parameter sets.
    kind : {"full", "costs", "margin", "screen"}
        What is evaluated: everything, the costs, the margins, or the screening of the
        margins (nominal stability and a destabilizing pair on the analysis grid).
    indices : ndarray of int, optional
        A margin or screening unit's positions in the flattened grid (its sets in that order); a
        ``"full"`` or ``"costs"`` unit holds the positions ``start`` … ``start + size − 1``.
    """

    level: int
    structure: str
    configuration: int
    axis: str
    chunk: int
    start: int
    parameters: dict[str, NDArray]
    kind: Literal["full", "costs", "margin", "screen"] = "full"
    indices: NDArray | None = None

    @property
    def key(self) -> str:
        """Unique, file-name-safe name of the unit, e.g. ``L0-admittance-c003-z-k0002``
        (``-c0002`` for a costs unit, ``-m0002`` for a margin unit, ``-s0002`` for a
        screening unit)."""
        tag = {"full": "k", "costs": "c", "margin": "m", "screen": "s"}[self.kind]
        return (
            f"L{self.level}-{self.structure}-c{self.configuration:03d}-{self.axis}"
            f"-{tag}{self.chunk:04d}"
        )

    @property
    def positions(self) -> NDArray:
        """Positions of the unit's sets in the flattened grid."""
        if self.indices is not None:
            return self.indices
        return np.arange(self.start, self.start + self.size)

    @property
    def size(self) -> int:
        """Number of parameter sets."""
        return int(next(iter(self.parameters.values())).size)


def flat_grid(structure: StructureSpec, values: Mapping[str, NDArray]) -> dict[str, NDArray]:
    """The Cartesian product of ``values``, flattened in C order: parameter → values."""
    mesh = np.meshgrid(*(np.asarray(values[k]) for k in structure.grids), indexing="ij")
    return {k: m.ravel() for k, m in zip(structure.grids, mesh, strict=True)}


def chunk_grid(
    spec: StudySpec,
    structure: StructureSpec,
    values: Mapping[str, NDArray],
    *,
    level: int,
    configuration: int,
    axis: str,
    kind: Literal["full", "costs"] = "full",
    chunk_size: int | None = None,
) -> list[Unit]:
    """Split the Cartesian product of ``values`` into units of ``spec.chunk_size`` sets.

    Parameters
    ----------
    spec : StudySpec
        The study (for the chunk size).
    structure : StructureSpec
        The structure the grid belongs to.
    values : mapping of str to ndarray
        Parameter name → 1-D values, in the structure's parameter order.
    level : int
        Refinement level.
    configuration : int
        Configuration index.
    axis : str
        Cartesian axis.
    kind : {"full", "costs"}
        What the units evaluate.
    chunk_size : int, optional
        Sets per unit; ``spec.chunk_size`` by default.

    Returns
    -------
    list of Unit
        In chunk order; together they hold every parameter set once, in C order.
    """
    flat = flat_grid(structure, values)
    n = next(iter(flat.values())).size
    size = spec.chunk_size if chunk_size is None else chunk_size
    return [
        Unit(
            level=level,
            structure=structure.name,
            configuration=configuration,
            axis=axis,
            chunk=c,
            start=start,
            parameters={k: v[start : start + size].copy() for k, v in flat.items()},
            kind=kind,
        )
        for c, start in enumerate(range(0, n, size))
    ]


def level_zero_grids(spec: StudySpec, n_configurations: int) -> Grids:
    """Every structure's own grid at every configuration and axis (level 0).

    Parameters
    ----------
    spec : StudySpec
        The study.
    n_configurations : int
        Number of configurations.
    """
    return {
        (s.name, c, a): {k: g.values() for k, g in s.grids.items()}
        for c in range(n_configurations)
        for a in spec.axes
        for s in spec.structures
    }


def refined_grid(
    spec: StudySpec,
    level: int,
    groups: Mapping[str, Sequence[tuple[Mapping[str, NDArray], Block]]],
) -> dict[str, dict[str, NDArray]]:
    """Grids of refinement level ``level`` ≥ 1 at one configuration and axis (app. 2.9.2).

    The global cost of every admissible set of levels 0 … level − 1 is computed with the
    study's weights and normalization scope (:func:`~compliant.study.scoring.score`); each
    structure's grid is centred on its optimum, with each parameter's range narrowed by
    ``zoom ** level`` (:meth:`ParameterGrid.zoomed`).

    Parameters
    ----------
    spec : StudySpec
        The study.
    level : int
        The level to plan, ≥ 1.
    groups : mapping of str to sequence of (parameters, block)
        Structure name → per previous level, the flat parameter values and the evaluated
        block of the whole grid (in grid order).

    Returns
    -------
    dict of str to dict of str to ndarray
        Structure name → parameter → values; structures without an admissible set are left
        out (not refined).
    """
    scored = score(
        {s: [block for _, block in items] for s, items in groups.items()},
        spec.cost.weights,
        spec.cost.normalization,
        spec.margin.search,
    )
    out = {}
    for name, items in groups.items():
        best = optimum(scored[name])
        if best is None:
            continue
        b, i = best
        structure = spec.structure(name)
        factor = spec.refinement.zoom**level
        out[name] = {
            k: g.zoomed(float(items[b][0][k][i]), factor) for k, g in structure.grids.items()
        }
    return out
