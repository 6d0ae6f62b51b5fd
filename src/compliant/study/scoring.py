"""Which parameter sets count, and their normalized and global costs (seed 000, eqs. 2.26–2.31).

At one configuration and axis, every evaluated block (one structure at one refinement level)
holds per parameter set the raw costs C_β, C_T, C_I (eqs. 2.23–2.25) and the margin. Only
complementary-stable sets are admissible (§2.5.2: "the normalized performance costs that are
complementary stable"); the unity-based normalization takes C_min and C_max over them
(eqs. 2.27–2.28, per structure, or eqs. 2.30–2.31, across structures), and the global cost is
C = wᵀ [C̄_β, C̄_T, C̄_I] (eq. 2.26). The optimum is the admissible set of least global cost;
ties go to the first in (level, grid) order, so it is a deterministic function of the blocks.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from compliant.robust.result import Verdict, margin_verdict
from compliant.twoport.indices import normalize_costs

__all__ = [
    "COSTS",
    "NOT_EVALUATED",
    "admissible",
    "normalized_parts",
    "optimum",
    "score",
    "verdicts",
    "weighted_total",
]

#: The raw costs of eqs. 2.23–2.25, in the order of the weights w.
COSTS = ("C_beta", "C_T", "C_I")

Block = Mapping[str, NDArray]

#: The verdict of a set whose margin a pruned evaluation did not compute: its costs cannot
#: make it an optimum, nor move the normalization (:mod:`compliant.study.pruning`).
NOT_EVALUATED = "not evaluated: its costs cannot beat a verified optimum"


def verdicts(block: Block) -> NDArray:
    """The verdict of every set (:func:`~compliant.robust.margin_verdict`).

    Parameters
    ----------
    block : mapping of str to ndarray
        Sets: ``nominal_stable``, ``certified``, ``band_closed``, ``margin_lower``,
        ``margin_upper`` (:func:`~compliant.study.evaluate_unit`), and ``evaluated`` where
        some sets have no margin (every set has one without it).

    Returns
    -------
    ndarray of str
        Values of :class:`~compliant.robust.Verdict`, and :data:`NOT_EVALUATED` where
        ``evaluated`` is False.
    """
    verdict = np.asarray(
        margin_verdict(
            nominal_stable=block["nominal_stable"],
            lower=block["margin_lower"],
            upper=block["margin_upper"],
            certified=block["certified"],
            band_closed=block["band_closed"],
        )
    )
    if "evaluated" not in block:
        return verdict
    return np.where(np.asarray(block["evaluated"], dtype=bool), verdict, NOT_EVALUATED)


def admissible(block: Block, search: str) -> NDArray:
    """The parameter sets the study may rank: complementary stable, as far as its search
    verifies it.

    Parameters
    ----------
    block : mapping of str to ndarray
        Evaluated sets (:func:`verdicts`).
    search : {"certified", "refined", "grid"}
        The margin search of the study.

    Returns
    -------
    ndarray of bool
        Certified search: the verdict is complementary stable (eq. 2.11 verified over (0, ∞):
        nominally stable, the search closed, the band below the grid decided, certified lower
        bound ≥ 1). Grid-limited searches: lower bound ≥ 1 on the searched frequencies (the
        verdict stable on the analysed band only, the most such a search can say).
    """
    verdict = verdicts(block)
    if search == "certified":
        return verdict == Verdict.COMPLEMENTARY_STABLE
    return (verdict == Verdict.COMPLEMENTARY_STABLE) | (verdict == Verdict.STABLE_ON_BAND_ONLY)


def normalized_parts(costs: NDArray, lo: float, hi: float) -> NDArray:
    """(|C| − C_min)/(C_max − C_min), 1 in place of a zero span (eqs. 2.27–2.28, as
    :func:`~compliant.twoport.normalize_costs` computes it)."""
    span = hi - lo if hi > lo else 1.0
    return (np.abs(np.asarray(costs, dtype=float)) - lo) / span


def weighted_total(parts: Mapping[str, NDArray], weights: NDArray) -> NDArray:
    """Σ w_i C̄_i over the indices of positive weight, in the order of :data:`COSTS` (eq. 2.26)."""
    total: NDArray | float = 0.0
    for i, name in enumerate(COSTS):
        if weights[i] > 0:
            total = total + weights[i] * parts[name]
    return np.asarray(total)


def _rankable(block: Block, search: str, weights: NDArray) -> NDArray:
    """Admissible sets whose weighted costs are all finite (only those can be ranked)."""
    ok = admissible(block, search)
    for name, w in zip(COSTS, weights, strict=True):
        if w > 0:
            ok &= np.isfinite(np.asarray(block[name], dtype=float))
    return ok


def score(
    groups: Mapping[str, Sequence[Block]],
    weights: Sequence[float],
    normalization: Literal["structure", "across"],
    search: str,
) -> dict[str, list[dict[str, NDArray]]]:
    """Normalized costs and global cost of every block at one configuration and axis.

    Parameters
    ----------
    groups : mapping of str to sequence of blocks
        Structure name → its blocks (one per refinement level evaluated).
    weights : sequence of float
        w = [w_β, w_T, w_I] (eq. 2.26).
    normalization : {"structure", "across"}
        C_min, C_max over each structure's ranked sets (eqs. 2.27–2.28) or over all
        structures' (eqs. 2.30–2.31).
    search : str
        The margin search (for :func:`admissible`).

    Returns
    -------
    dict of str to list of dict
        Per structure and block: ``ranked`` (bool: :func:`admissible` and every cost of
        positive weight finite — a set whose cost is undefined, e.g. the ITAE of a regulator
        with integral action, cannot be ranked), ``C_beta_norm``, ``C_T_norm``, ``C_I_norm``
        (over the ranked sets where the cost is finite, NaN elsewhere) and ``global_cost``
        (the weighted sum of the costs of positive weight, NaN where not ranked, and
        everywhere when no set of the normalization's scope is ranked).
    """
    w = np.asarray(weights, dtype=float)
    masks = {s: [_rankable(b, search, w) for b in blocks] for s, blocks in groups.items()}
    scopes = [list(groups)] if normalization == "across" else [[s] for s in groups]
    out: dict[str, list[dict[str, NDArray]]] = {s: [] for s in groups}
    for scope in scopes:
        blocks = [b for s in scope for b in groups[s]]
        ranked = [m for s in scope for m in masks[s]]
        normalized: dict[str, list[NDArray]] = {}
        for name in COSTS:
            costs = [np.asarray(b[name], dtype=float) for b in blocks]
            valid = [m & np.isfinite(c) for m, c in zip(ranked, costs, strict=True)]
            if any(v.any() for v in valid):
                normalized[name] = normalize_costs(costs, valid)
            else:
                normalized[name] = [np.full(v.shape, np.nan) for v in valid]
        for k, (name_s, mask) in enumerate((n, m) for n in scope for m in masks[n]):
            parts = {f"{name}_norm": normalized[name][k] for name in COSTS}
            total = weighted_total({name: parts[f"{name}_norm"] for name in COSTS}, w)
            total = np.where(mask, np.broadcast_to(total, mask.shape), np.nan)
            out[name_s].append({"ranked": mask, **parts, "global_cost": total})
    return out


def optimum(scored: Sequence[Mapping[str, NDArray]]) -> tuple[int, int] | None:
    """(block, index) of the least global cost over one structure's blocks; None if none.

    Parameters
    ----------
    scored : sequence of mappings
        The structure's entries of :func:`score`, in level order.
    """
    best: tuple[float, int, int] | None = None
    for b, entry in enumerate(scored):
        g = np.asarray(entry["global_cost"], dtype=float)
        if not np.any(np.isfinite(g)):
            continue
        i = int(np.nanargmin(g))
        if best is None or g[i] < best[0]:
            best = (float(g[i]), b, i)
    return None if best is None else (best[1], best[2])
