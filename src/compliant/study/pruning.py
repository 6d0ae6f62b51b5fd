"""Pruned evaluation: the margins a study's optimum depends on, found in cost order.

Seed 000, eqs. 2.26–2.31: at one configuration and axis the optimum of a structure is its
admissible (complementary-stable) set of least global cost C = Σ w_i (|C_i| − C_i,min)/
(C_i,max − C_i,min), with C_i,min and C_i,max taken over the admissible sets of the
normalization's scope. Costs are cheap and margins are not, so the margins are computed in
the order that decides these quantities:

1. for each index C_i, the sets in increasing |C_i| until the first admissible one — its cost
   is C_i,min, since every set before it was evaluated and found not admissible — and in
   decreasing |C_i| until the first admissible one (C_i,max);
2. then, with the normalization known, each structure's sets in increasing global cost (ties
   in level, then grid order, as the exhaustive ranking breaks them) until the first
   admissible one: the optimum.

Every set before the decisive one in each order is evaluated (its verdict decided: nominally
unstable, a destabilizing pair on the analysis grid, or its certified margin;
:func:`~compliant.study.evaluate_unit`), so the extremes, every global cost the results report
and every optimum are those the exhaustive evaluation (every set's margin) finds, to the bit: a
set's margin does not depend on the batch it is evaluated in. The
sets after it cannot change them and are left "not evaluated". Which sets are asked for next is
a function of the results so far only, so a resumed run asks for the same ones.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from compliant.study.scoring import COSTS, Block, admissible, normalized_parts, weighted_total

__all__ = ["FIRST_BATCH", "Requests", "next_requests"]

#: Sets asked for at once by a search that has evaluated none of its order yet; a search asks
#: for as many more as it has evaluated, so long searches take few rounds.
FIRST_BATCH = 64

#: (structure, block index in its group) → positions in that block's flattened grid.
Requests = dict[tuple[str, int], NDArray]


@dataclass(frozen=True)
class _Scope:
    """The candidate sets of one normalization scope, flattened over its blocks."""

    structure: NDArray  # index into the scope's structures
    block: NDArray  # block index within its structure's group (level order)
    position: NDArray  # position in that block's grid
    costs: dict[str, NDArray]  # |C_i|
    evaluated: NDArray
    admissible: NDArray


def _scope(
    groups: Mapping[str, Sequence[Block]], names: Sequence[str], weights: NDArray, search: str
) -> _Scope:
    parts: dict[str, list[NDArray]] = {
        k: [] for k in ("structure", "block", "position", "evaluated", "admissible")
    }
    costs: dict[str, list[NDArray]] = {k: [] for k in COSTS}
    for si, name in enumerate(names):
        for bi, block in enumerate(groups[name]):
            c = {k: np.abs(np.asarray(block[k], dtype=float)) for k in COSTS}
            ok = np.ones(c[COSTS[0]].shape, dtype=bool)
            for k, w in zip(COSTS, weights, strict=True):
                if w > 0:
                    ok &= np.isfinite(c[k])
            pos = np.flatnonzero(ok)
            parts["structure"].append(np.full(pos.size, si))
            parts["block"].append(np.full(pos.size, bi))
            parts["position"].append(pos)
            parts["evaluated"].append(np.asarray(block["evaluated"], dtype=bool)[pos])
            parts["admissible"].append(admissible(block, search)[pos])
            for k in COSTS:
                costs[k].append(c[k][pos])
    cat = {k: np.concatenate(v) for k, v in parts.items()}
    return _Scope(
        structure=cat["structure"],
        block=cat["block"],
        position=cat["position"],
        costs={k: np.concatenate(v) for k, v in costs.items()},
        evaluated=cat["evaluated"],
        admissible=cat["admissible"],
    )


def _walk(order: NDArray, scope: _Scope) -> tuple[NDArray, int | None]:
    """The unevaluated sets before the first admissible one of ``order`` (at most as many as
    a batch) and that set, or None while some set before it is unevaluated or none is
    admissible."""
    adm = scope.admissible[order]
    first = int(np.argmax(adm)) if adm.any() else order.size
    prefix = order[:first]
    pending = prefix[~scope.evaluated[prefix]]
    if pending.size:
        done = int(np.count_nonzero(scope.evaluated[prefix]))
        return pending[: max(FIRST_BATCH, done)], None
    return pending, (int(order[first]) if first < order.size else None)


def next_requests(
    groups: Mapping[str, Sequence[Block]],
    weights: Sequence[float],
    normalization: str,
    search: str,
) -> Requests:
    """The sets whose margins are needed next at one configuration and axis.

    Parameters
    ----------
    groups : mapping of str to sequence of blocks
        Structure name → its blocks in level order, each with the costs of every set and
        ``evaluated`` (bool) with the margin fields where it is True.
    weights : sequence of float
        w of eq. 2.26.
    normalization : {"structure", "across"}
        The scope of C_min and C_max (eqs. 2.27–2.28 or 2.30–2.31).
    search : str
        The margin search (:func:`~compliant.study.scoring.admissible`).

    Returns
    -------
    dict of (str, int) to ndarray of int
        (structure, block index) → sorted positions to evaluate; empty when every optimum,
        and the normalization it rests on, is verified.
    """
    w = np.asarray(weights, dtype=float)
    names = list(groups)
    scopes = [names] if normalization == "across" else [[s] for s in names]
    wanted: list[tuple[_Scope, list[str], NDArray]] = []
    for scope_names in scopes:
        scope = _scope(groups, scope_names, w, search)
        lo: dict[str, float] = {}
        hi: dict[str, float] = {}
        pending = []
        for k in COSTS:
            valid = np.flatnonzero(np.isfinite(scope.costs[k]))
            c = scope.costs[k][valid]
            for sign, bound in ((1.0, lo), (-1.0, hi)):
                order = valid[np.argsort(sign * c, kind="stable")]
                ask, found = _walk(order, scope)
                pending.append(ask)
                if found is not None:
                    bound[k] = float(scope.costs[k][found])
        asked = np.concatenate(pending)
        if asked.size:  # extremes still open
            wanted.append((scope, scope_names, asked))
            continue
        weighted = [k for k, wk in zip(COSTS, w, strict=True) if wk > 0]
        if any(k not in lo for k in weighted):
            # A weighted index without an admissible set: every candidate has been evaluated
            # and none can be ranked.
            continue
        total = weighted_total(
            {k: normalized_parts(scope.costs[k], lo[k], hi[k]) for k in weighted}, w
        )
        for si in range(len(scope_names)):
            rows = np.flatnonzero((scope.structure == si) & np.isfinite(total))
            order = rows[np.lexsort((scope.position[rows], scope.block[rows], total[rows]))]
            ask, _ = _walk(order, scope)
            pending.append(ask)
        wanted.append((scope, scope_names, np.concatenate(pending)))
    out: Requests = {}
    for scope, scope_names, asked in wanted:
        for i in np.unique(asked):
            key = (scope_names[scope.structure[i]], int(scope.block[i]))
            out.setdefault(key, []).append(int(scope.position[i]))  # type: ignore[arg-type]
    return {k: np.array(sorted(v), dtype=np.int64) for k, v in out.items()}
