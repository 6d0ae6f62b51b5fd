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

A set is decided in two steps of different cost. Its screening (nominal stability and a
destabilizing pair on the analysis grid) is cheap and decides most sets that are not
admissible; the certified search decides the others and costs a hundred screenings. So an
order is screened in batches, and the sets a screening leaves open are certified in order, a
few at a time: the first open set of an order is most often admissible and ends it, and the
open sets behind it are then never certified.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from functools import partial
from typing import NamedTuple, TypeVar

import numpy as np
from numpy.typing import NDArray

from compliant.study.scoring import COSTS, Block, admissible, normalized_parts, weighted_total

__all__ = ["FIRST_BATCH", "FIRST_CERTIFIED", "Asked", "Orders", "Requests", "next_requests"]

_T = TypeVar("_T")

#: Sets an order asks to screen at once while it has screened none; it asks for as many more
#: as it has screened, so long orders take few rounds.
FIRST_BATCH = 64
#: Open sets an order asks to certify at once while it has certified none; it asks for as
#: many more as it has certified.
FIRST_CERTIFIED = 1

#: (structure, block index in its group) → positions in that block's flattened grid.
Requests = dict[tuple[str, int], NDArray]


class Asked(NamedTuple):
    """The sets to evaluate next: to screen, and (screened and left open) to certify."""

    screen: Requests
    certify: Requests

    def __bool__(self) -> bool:
        return bool(self.screen or self.certify)


@dataclass(frozen=True)
class _Scope:
    """The candidate sets of one normalization scope, flattened over its blocks."""

    structure: NDArray  # index into the scope's structures
    block: NDArray  # block index within its structure's group (level order)
    position: NDArray  # position in that block's grid
    costs: dict[str, NDArray]  # |C_i|
    evaluated: NDArray  # verdict decided
    screened: NDArray  # screened (decided, or left open for the certified search)
    searched: NDArray  # decided by the certified search
    admissible: NDArray


class Orders:
    """What the orders of one configuration and axis rest on, computed once per level.

    The candidate sets of a scope and their cost orders depend on the costs only, and a
    structure's order in global cost on the normalization too, which does not change once
    found: none depends on the margins a round adds, so a run keeps one :class:`Orders` per
    configuration and axis across its rounds (a resumed run computes the same ones again).
    """

    def __init__(self) -> None:
        self._cache: dict[tuple, object] = {}
        self._latest: dict[tuple, tuple[tuple, object]] = {}

    def get(self, key: tuple, compute: Callable[[], _T]) -> _T:
        """The value of ``key``, computed on first use."""
        if key not in self._cache:
            self._cache[key] = compute()
        return self._cache[key]  # type: ignore[return-value]

    def latest(self, key: tuple, version: tuple, compute: Callable[[], _T]) -> _T:
        """The value of ``key`` at ``version``, computed when the version changes (only the
        latest is kept)."""
        found = self._latest.get(key)
        if found is None or found[0] != version:
            found = (version, compute())
            self._latest[key] = found
        return found[1]  # type: ignore[return-value]


def _candidates(
    groups: Mapping[str, Sequence[Block]], names: Sequence[str], weights: NDArray
) -> tuple[NDArray, NDArray, NDArray, list[NDArray], dict[str, NDArray]]:
    """(structure, block, position, |C_i|) of the sets of a scope with every weighted cost
    finite, flattened over its blocks, and the positions of each block in order."""
    parts: list[list[NDArray]] = [[], [], []]
    costs: dict[str, list[NDArray]] = {k: [] for k in COSTS}
    for si, name in enumerate(names):
        for bi, block in enumerate(groups[name]):
            c = {k: np.abs(np.asarray(block[k], dtype=float)) for k in COSTS}
            ok = np.ones(c[COSTS[0]].shape, dtype=bool)
            for k, w in zip(COSTS, weights, strict=True):
                if w > 0:
                    ok &= np.isfinite(c[k])
            pos = np.flatnonzero(ok)
            parts[0].append(np.full(pos.size, si))
            parts[1].append(np.full(pos.size, bi))
            parts[2].append(pos)
            for k in COSTS:
                costs[k].append(c[k][pos])
    structure, block, position = (np.concatenate(p) for p in parts)
    costs_ = {k: np.concatenate(v) for k, v in costs.items()}
    return structure, block, position, parts[2], costs_


def _scope(
    groups: Mapping[str, Sequence[Block]],
    names: Sequence[str],
    weights: NDArray,
    search: str,
    orders: Orders,
    key: tuple,
) -> _Scope:
    structure, block, position, pieces, costs = orders.get(
        (*key, "candidates"), lambda: _candidates(groups, names, weights)
    )
    dynamic: dict[str, list[NDArray]] = {k: [] for k in ("evaluated", "screened", "searched")}
    dynamic["admissible"] = []
    blocks = (b for name in names for b in groups[name])
    for i, (b, pos) in enumerate(zip(blocks, pieces, strict=True)):
        evaluated = np.asarray(b["evaluated"], dtype=bool)
        screened = np.asarray(b.get("screened", evaluated), dtype=bool)
        lower = np.asarray(b["margin_lower"], dtype=float)
        dynamic["evaluated"].append(evaluated[pos])
        dynamic["screened"].append(screened[pos])
        dynamic["searched"].append((evaluated & np.isfinite(lower))[pos])
        # A unit writes only sets not yet screened (a screening) or screened and open (a
        # certified search), so the counts of screened and decided sets change whenever any
        # verdict of the block does.
        version = (int(np.count_nonzero(evaluated)), int(np.count_nonzero(screened)))
        dynamic["admissible"].append(
            orders.latest(
                (*key, "admissible", i), version, lambda b=b, pos=pos: admissible(b, search)[pos]
            )
        )
    cat = {k: np.concatenate(v) for k, v in dynamic.items()}
    return _Scope(
        structure=structure,
        block=block,
        position=position,
        costs=costs,
        evaluated=cat["evaluated"],
        screened=cat["screened"] | cat["evaluated"],
        searched=cat["searched"],
        admissible=cat["admissible"],
    )


def _walk(order: NDArray, scope: _Scope) -> tuple[NDArray, NDArray, int | None]:
    """What ``order`` needs next: the sets to screen and to certify before its first
    admissible set, and that set (None while some set before it is undecided or none is
    admissible).

    While sets before the first admissible one are screened and open, the first of them are
    certified (at least :data:`FIRST_CERTIFIED`, as many as are certified there already) and
    nothing more is screened: the first one that is admissible ends the order. Otherwise the
    next unscreened sets are screened (at least :data:`FIRST_BATCH`, as many as are screened
    there already).
    """
    adm = scope.admissible[order]
    first = int(np.argmax(adm)) if adm.any() else order.size
    prefix = order[:first]
    undecided = prefix[~scope.evaluated[prefix]]
    none = undecided[:0]
    if not undecided.size:
        return none, none, (int(order[first]) if first < order.size else None)
    screened = scope.screened[undecided]
    if screened.any():
        certified = int(np.count_nonzero(scope.searched[prefix]))
        return none, undecided[screened][: max(FIRST_CERTIFIED, certified)], None
    done = int(np.count_nonzero(scope.screened[prefix]))
    return undecided[: max(FIRST_BATCH, done)], none, None


def next_requests(
    groups: Mapping[str, Sequence[Block]],
    weights: Sequence[float],
    normalization: str,
    search: str,
    orders: Orders | None = None,
) -> Asked:
    """The sets whose margins are needed next at one configuration and axis.

    Parameters
    ----------
    groups : mapping of str to sequence of blocks
        Structure name → its blocks in level order, each with the costs of every set,
        ``evaluated`` (bool: verdict decided) with the margin fields where it is True and
        ``screened`` (bool, optional: screened, decided or left open; ``evaluated`` if
        absent).
    weights : sequence of float
        w of eq. 2.26.
    normalization : {"structure", "across"}
        The scope of C_min and C_max (eqs. 2.27–2.28 or 2.30–2.31).
    search : str
        The margin search (:func:`~compliant.study.scoring.admissible`).
    orders : Orders, optional
        The orders of this configuration and axis from the rounds before (filled here); new
        ones by default.

    Returns
    -------
    Asked
        The sets to screen and the (screened, open) sets to certify, each as (structure,
        block index) → sorted positions; both empty when every optimum, and the
        normalization it rests on, is verified.
    """
    w = np.asarray(weights, dtype=float)
    orders = Orders() if orders is None else orders
    names = list(groups)
    scopes = [names] if normalization == "across" else [[s] for s in names]
    wanted: list[tuple[_Scope, list[str], NDArray, NDArray]] = []
    for scope_names in scopes:
        # The scope's blocks (their sizes) identify it: a refinement level adds blocks.
        key = (tuple(tuple(np.size(b[COSTS[0]]) for b in groups[n]) for n in scope_names),)
        key = (tuple(scope_names), *key)
        scope = _scope(groups, scope_names, w, search, orders, key)
        lo: dict[str, float] = {}
        hi: dict[str, float] = {}
        screen: list[NDArray] = []
        certify: list[NDArray] = []
        for k in COSTS:
            for sign, bound in ((1.0, lo), (-1.0, hi)):
                order = orders.get((*key, k, sign), partial(_cost_order, scope.costs[k], sign))
                to_screen, to_certify, found = _walk(order, scope)
                screen.append(to_screen)
                certify.append(to_certify)
                if found is not None:
                    bound[k] = float(scope.costs[k][found])
        if any(a.size for a in (*screen, *certify)):  # extremes still open
            wanted.append((scope, scope_names, np.concatenate(screen), np.concatenate(certify)))
            continue
        weighted = [k for k, wk in zip(COSTS, w, strict=True) if wk > 0]
        if any(k not in lo for k in weighted):
            # A weighted index without an admissible set: every candidate has been evaluated
            # and none can be ranked.
            continue
        total = weighted_total(
            {k: normalized_parts(scope.costs[k], lo[k], hi[k]) for k in weighted}, w
        )
        bounds = tuple((lo[k], hi[k]) for k in weighted)
        for si in range(len(scope_names)):
            order = orders.get((*key, "total", si, bounds), partial(_total_order, scope, total, si))
            to_screen, to_certify, _ = _walk(order, scope)
            screen.append(to_screen)
            certify.append(to_certify)
        wanted.append((scope, scope_names, np.concatenate(screen), np.concatenate(certify)))
    return Asked(
        screen=_requests((scope, names, s) for scope, names, s, _ in wanted),
        certify=_requests((scope, names, c) for scope, names, _, c in wanted),
    )


def _cost_order(cost: NDArray, sign: float) -> NDArray:
    """The rows with a finite cost, in increasing (sign 1) or decreasing (−1) cost."""
    valid = np.flatnonzero(np.isfinite(cost))
    return valid[np.argsort(sign * cost[valid], kind="stable")]


def _total_order(scope: _Scope, total: NDArray, structure: int) -> NDArray:
    """A structure's rows with a finite global cost, in increasing cost (ties in level, then
    grid order, as the exhaustive ranking breaks them)."""
    rows = np.flatnonzero((scope.structure == structure) & np.isfinite(total))
    return rows[np.lexsort((scope.position[rows], scope.block[rows], total[rows]))]


def _requests(asked: Iterable[tuple[_Scope, list[str], NDArray]]) -> Requests:
    """Rows of scopes as (structure, block index) → sorted positions."""
    out: dict[tuple[str, int], list[int]] = {}
    for scope, scope_names, rows in asked:
        for i in np.unique(rows):
            key = (scope_names[scope.structure[i]], int(scope.block[i]))
            out.setdefault(key, []).append(int(scope.position[i]))
    return {k: np.array(sorted(v), dtype=np.int64) for k, v in out.items()}
