"""The classical two-port tests against complementary stability on the KUKA admittance map.

Seed 000, §2.1 argues that Llewellyn's absolute stability and passivity are too conservative
for force amplification. On the map of the amplification reproduction (z axis, pose
``fig_2_13``, 50 × 50 admittance grid, the human operator and the stiff environment of §2.5.2)
this module counts the regulators each test accepts — passivity, Llewellyn, the Z-width test
against the environment box (:mod:`compliant.robust.classical`) and the certified margin — and
the best cost each would allow. The tests are nested in theory (passive ⇒ absolutely stable ⇒
stable with any passive operator for every environment of the box ⇒ complementary stable for
the operator box); a regulator accepted by a classical test and rejected by the margin would
contradict it, and is listed with the destabilizing operator and environment the margin found.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from compliant.robust import RobustStabilityMargin
from compliant.robust.classical import ClassicalTests

__all__ = ["REGIONS", "TESTS", "ClassicalComparison", "classical_comparison", "classical_lines"]

#: The tests compared, from the most to the least conservative.
TESTS = ("passivity", "Llewellyn", "Z-width (environment box)", "complementary margin")
#: Regions of the map, by code: the least conservative test that accepts the regulator.
REGIONS = (
    "passive",
    "absolutely stable (Llewellyn), not passive",
    "Z-width test only",
    "complementary stable only",
    "not complementary stable",
)


@dataclass(frozen=True, kw_only=True)
class ClassicalComparison:
    """What each test accepts on a regulator map.

    Attributes
    ----------
    accepted : dict of str to ndarray of bool
        Test (:data:`TESTS`) → accepted regulators, shape of the map.
    regions : ndarray of int
        Code into :data:`REGIONS` per regulator: the most conservative test that accepts it.
    counts : dict of str to int
        Test → number of regulators accepted.
    best : dict of str to dict of str to tuple
        Test → cost name → (least cost over the accepted regulators, its map index), or
        (NaN, None) when the test accepts none.
    contradictions : list of dict
        Regulators a classical test accepts and the margin rejects: index, test, margin and
        the destabilizing operator and environment (m, c, k of each).
    nested : bool
        Every regulator a test accepts is accepted by each less conservative one (passive ⊆
        Llewellyn ⊆ Z-width ⊆ margin), as checked on the map.
    band : tuple of float
        Frequencies of the classical tests (rad/s): they are decided on that grid only.
    """

    accepted: dict[str, NDArray]
    regions: NDArray
    counts: dict[str, int]
    best: dict[str, dict[str, tuple[float, tuple[int, ...] | None]]]
    contradictions: list[dict[str, object]]
    band: tuple[float, float]
    nested: bool


def classical_comparison(
    tests: ClassicalTests, margins: RobustStabilityMargin, costs: dict[str, NDArray]
) -> ClassicalComparison:
    """Compare the classical tests with the certified margin on one regulator map.

    Parameters
    ----------
    tests : ClassicalTests
        :func:`~compliant.robust.classical.classical_tests` of the map's two-ports.
    margins : RobustStabilityMargin
        The certified margin of the same two-ports.
    costs : dict of str to ndarray
        Cost name → map of the same shape (e.g. C_β, C_T, C_I, eqs. 2.23–2.25).

    Returns
    -------
    ClassicalComparison
    """
    margin_ok = np.asarray(margins.complementary_stable, dtype=bool)
    accepted = {
        TESTS[0]: np.asarray(tests.passive, dtype=bool),
        TESTS[1]: np.asarray(tests.absolutely_stable, dtype=bool),
        TESTS[2]: np.asarray(tests.box_passive, dtype=bool),
        TESTS[3]: margin_ok,
    }
    regions = np.full(margin_ok.shape, len(REGIONS) - 1, dtype=int)
    for code, name in reversed(list(enumerate(TESTS))):
        regions[accepted[name]] = code
    best: dict[str, dict[str, tuple[float, tuple[int, ...] | None]]] = {}
    for name, ok in accepted.items():
        best[name] = {}
        for cost, values in costs.items():
            v = np.where(ok & np.isfinite(values), np.abs(values), np.inf)
            if np.isfinite(v).any():
                i = np.unravel_index(int(np.argmin(v)), v.shape)
                best[name][cost] = (float(v[i]), tuple(int(x) for x in i))
            else:
                best[name][cost] = (float("nan"), None)
    contradictions = []
    for name in TESTS[:3]:
        for i in zip(*np.nonzero(accepted[name] & ~margin_ok), strict=True):
            contradictions.append(
                {
                    "index": tuple(int(x) for x in i),
                    "test": name,
                    "margin": float(np.asarray(margins.margin)[i]),
                    "verdict": str(np.asarray(margins.verdict)[i]),
                    **{k: float(np.asarray(v)[i]) for k, v in margins.destabilizing.items()},
                }
            )
    return ClassicalComparison(
        accepted=accepted,
        regions=regions,
        counts={name: int(ok.sum()) for name, ok in accepted.items()},
        best=best,
        contradictions=contradictions,
        band=(float(tests.omega[0]), float(tests.omega[-1])),
        nested=all(not np.any(accepted[a] & ~accepted[b]) for a, b in itertools.pairwise(TESTS)),
    )


#: Units of the costs in the table (eqs. 2.23–2.25).
_COST_UNITS = {"C_beta": "", "C_T": " m/(N·s)", "C_I": " m·s/N"}


def classical_lines(
    comparison: ClassicalComparison, gains: NDArray, time_constants: NDArray
) -> list[str]:
    """The comparison as Markdown: the counts, the best cost each test allows, the
    contradictions (none expected).

    Parameters
    ----------
    comparison : ClassicalComparison
    gains, time_constants : ndarray
        The map's β_o/c_v (m/(N·s)) and m_v/c_v (s) values, along its two axes.
    """
    n = comparison.regions.size
    lo, hi = comparison.band
    costs = list(next(iter(comparison.best.values())))
    header = "| test | accepted | " + " | ".join(f"least {c}" for c in costs) + " |"
    lines = [
        "",
        "## Classical two-port tests against complementary stability, z axis (§2.1)",
        "",
        "Passivity (Y + Yᴴ ⪰ 0), Llewellyn's absolute stability (Re Y_oo, Re Y_ee ≥ 0, η ≥ 1) "
        "and the Z-width test against the stiff environment box (the operator feels a passive "
        "impedance for every environment of the box) decided on the "
        f"frequencies of the margin's grid, [{lo:.3g}, {hi:.3g}] rad/s (grid-limited), with "
        "the two-port itself stable; the certified margin over all frequencies against the "
        "human and environment boxes (docs/classical.md). Each test's least cost is over the "
        "regulators it accepts, at (β_o/c_v, m_v/c_v):",
        "",
        header,
        "|" + "---|" * (len(costs) + 2),
    ]
    for name, count in comparison.counts.items():
        cells = []
        for c in costs:
            value, index = comparison.best[name][c]
            if index is None:
                cells.append("—")
            else:
                at = f"({gains[index[0]]:.3g}, {time_constants[index[1]]:.3g})"
                cells.append(f"{value:.4g}{_COST_UNITS.get(c, '')} at {at}")
        lines.append(f"| {name} | {count} of {n} | " + " | ".join(cells) + " |")
    lines.append("")
    if comparison.contradictions:
        lines.append(
            f"- {len(comparison.contradictions)} regulators are accepted by a classical test "
            "and rejected by the margin (destabilizing operator and environment from the "
            "margin):"
        )
        for c in comparison.contradictions:
            i, j = c["index"]
            pair = ", ".join(
                f"{k} = {c[k]:.4g}" for k in ("m_o", "c_o", "k_o", "m_e", "c_e", "k_e")
            )
            lines.append(
                f"  - {c['test']} at ({gains[i]:.3g}, {time_constants[j]:.3g}): margin "
                f"{c['margin']:.4g} ({c['verdict']}); {pair}"
            )
    else:
        lines.append("- Every regulator a classical test accepts is complementary stable.")
    lines.append(
        "- The accepted sets are nested on this map (passive ⊆ Llewellyn ⊆ Z-width test ⊆ "
        "margin), as the guarantees are."
        if comparison.nested
        else "- The accepted sets are NOT nested on this map (passive ⊆ Llewellyn ⊆ Z-width "
        "test ⊆ margin fails somewhere)."
    )
    return lines
