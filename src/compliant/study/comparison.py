"""The controller comparison of seed 000, Table 2.1, from a study's results.

At one configuration and axis, every structure's sets of every level are scored together with
the costs normalized across the structures (eqs. 2.30–2.31) and weighted by w (eq. 2.26); each
structure's row is its best (least) relative global cost among its ranked sets, with the raw
criteria there. The seed's Table 2.1 lists, at the reference pose and along z with
w = [1, 1, 1], the ITAE, transparency and amplification criteria and the global cost; its
"Global" column is not the sum of the other three, so the raw and the normalized values are
both reported.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd
import xarray as xr
from numpy.typing import NDArray

from compliant.study.evaluate import RESULT_FIELDS
from compliant.study.results import StudyResults
from compliant.study.scoring import COSTS, optimum, score
from compliant.study.spec import StudySpec

__all__ = [
    "SEED_TABLE_2_1",
    "controller_comparison",
    "dataset_block",
    "grid_edges",
    "ranking_statement",
]

#: Table 2.1 as printed (ITAE, transparency, amplification, global) per structure type.
SEED_TABLE_2_1 = {
    "pi": (0.0451, 5.636e-5, 0.6338, 0.3527),
    "admittance": (0.0051, 6.168e-5, 0.4360, 0.1606),
    "lead_lag": (8.730e-4, 6.452e-5, 0.3147, 0.0746),
}
#: The evaluated fields a comparison reads: RESULT_FIELDS but the code of what bounds the margin.
_FIELDS = tuple(f for f in RESULT_FIELDS if f != "capped_by")
_BOOLEAN = ("evaluated", "nominal_stable", "certified", "band_closed")


def dataset_block(
    ds: xr.Dataset, parameters: Sequence[str], configuration: str, axis: str
) -> tuple[dict[str, NDArray], dict[str, NDArray]] | None:
    """One configuration and axis of a level's Dataset, flattened in grid (C) order.

    Parameters
    ----------
    ds : xarray.Dataset
        A level of a structure (:class:`StudyResults.datasets`).
    parameters : sequence of str
        The structure's parameters, in grid order.
    configuration, axis : str
        Where.

    Returns
    -------
    (parameters, block) or None
        Flat parameter values and result arrays; None where that level did not evaluate the
        configuration and axis (not refined there).
    """
    sel = ds.sel(configuration=configuration, axis=axis)
    if int(ds.attrs["level"]) == 0:
        mesh = np.meshgrid(*(ds[k].values for k in parameters), indexing="ij")
    else:
        if np.isnan(sel[parameters[0]].values).all():
            return None
        mesh = np.meshgrid(*(sel[k].values for k in parameters), indexing="ij")
    params = {k: m.ravel() for k, m in zip(parameters, mesh, strict=True)}
    block = {}
    for name in _FIELDS:
        values = sel[name].values.ravel()
        # Flags are −1 ("not evaluated"), 0 or 1: only 1 is true.
        block[name] = values == 1 if name in _BOOLEAN else values
    return params, block


def controller_comparison(
    results: StudyResults,
    configuration: str,
    axis: str = "z",
    weights: Sequence[float] = (1.0, 1.0, 1.0),
) -> pd.DataFrame:
    """Best relative global cost of each structure at one configuration and axis (Table 2.1).

    Parameters
    ----------
    results : StudyResults
        A study with several structures.
    configuration : str
        Name of the configuration (e.g. ``"fig_2_13"``).
    axis : {"x", "y", "z"}
        The axis.
    weights : sequence of float
        w = [w_β, w_T, w_I] (eq. 2.26); the seed's Table 2.1 uses [1, 1, 1].

    Returns
    -------
    pandas.DataFrame
        Indexed by structure name, sorted by global cost: ``type``, ``level``, the parameters,
        ``C_I`` (ITAE), ``C_T`` (transparency), ``C_beta`` (amplification), their normalized
        values, ``global_cost``, ``margin``, ``margin_lower``, ``n_ranked``; and the seed's
        printed row (``seed_C_I``, ``seed_C_T``, ``seed_C_beta``, ``seed_global``) for the
        structure's type. A structure without a ranked set has ``level`` −1 and NaN values.
    """
    spec = results.spec
    groups, params = {}, {}
    for s in spec.structures:
        names = list(s.grids)
        found = [dataset_block(ds, names, configuration, axis) for ds in results.datasets[s.name]]
        kept = [(level, b) for level, b in enumerate(found) if b is not None]
        groups[s.name] = [b[1] for _, b in kept]
        params[s.name] = [(level, b[0]) for level, b in kept]
    scored = score(groups, weights, "across", spec.margin.search)
    rows = []
    for s in spec.structures:
        seed = SEED_TABLE_2_1.get(s.type, (np.nan,) * 4)
        row: dict[str, object] = {
            "structure": s.name,
            "type": s.type,
            "level": -1,
            **{k: np.nan for k in s.grids},
            **{k: np.nan for k in ("C_I", "C_T", "C_beta", "C_I_norm", "C_T_norm", "C_beta_norm")},
            "global_cost": np.nan,
            "margin": np.nan,
            "margin_lower": np.nan,
            "n_ranked": int(sum(e["ranked"].sum() for e in scored[s.name])),
            "seed_C_I": seed[0],
            "seed_C_T": seed[1],
            "seed_C_beta": seed[2],
            "seed_global": seed[3],
        }
        best = optimum(scored[s.name])
        if best is not None:
            b, i = best
            level, values = params[s.name][b]
            block, entry = groups[s.name][b], scored[s.name][b]
            row["level"] = level
            row.update({k: float(v[i]) for k, v in values.items()})
            row.update({k: float(block[k][i]) for k in (*COSTS, "margin", "margin_lower")})
            row.update({f"{k}_norm": float(entry[f"{k}_norm"][i]) for k in COSTS})
            row["global_cost"] = float(entry["global_cost"][i])
        rows.append(row)
    return pd.DataFrame(rows).set_index("structure").sort_values("global_cost")


#: Names of the criteria in the statement, by cost.
_CRITERIA = {"C_beta": "amplification C_β", "C_T": "transparency C_T", "C_I": "ITAE C_I"}


def ranking_statement(comparison: pd.DataFrame) -> list[str]:
    """The computed ranking of structures next to the seed's, and where they differ, why.

    For every pair of ranked structures whose order is the reverse of the seed's, the
    normalized criteria at the two optima are compared and the one with the largest
    difference (weighted as in the global cost) is named: an account computed from the
    results, nothing more.

    Parameters
    ----------
    comparison : pandas.DataFrame
        :func:`controller_comparison`.

    Returns
    -------
    list of str
        Markdown list items.
    """
    ranked = comparison[np.isfinite(comparison["global_cost"])]
    if ranked.empty:
        return ["- No structure has a ranked set."]
    order = " < ".join(f"{name} {row.global_cost:.4g}" for name, row in ranked.iterrows())
    lines = [f"- Ranking computed here (global cost, eq. 2.31): {order}."]
    seeded = comparison[np.isfinite(comparison["seed_global"])].sort_values("seed_global")
    if len(seeded) > 1:
        printed = " < ".join(f"{name} {row.seed_global:.4g}" for name, row in seeded.iterrows())
        lines.append(f"- Seed 000, Table 2.1: {printed}.")
        names = [n for n in seeded.index if n in ranked.index]
        swapped = [
            (a, b)
            for i, a in enumerate(names)
            for b in names[i + 1 :]
            if ranked.loc[a, "global_cost"] > ranked.loc[b, "global_cost"]
        ]
        if not swapped:
            lines.append("- The order is the seed's.")
        for a, b in swapped:
            diff = {k: ranked.loc[a, f"{k}_norm"] - ranked.loc[b, f"{k}_norm"] for k in COSTS}
            worst = max(diff, key=lambda k: diff[k])
            norm = {k: (ranked.loc[b, f"{k}_norm"], ranked.loc[a, f"{k}_norm"]) for k in COSTS}
            parts = ", ".join(
                f"{_CRITERIA[k]} {x:.3g} against {y:.3g}" for k, (x, y) in norm.items()
            )
            lines.append(
                f"- The order differs: {b} ranks before {a} here and after it in the seed. Their "
                f"normalized criteria at the optima ({b} against {a}): {parts}; {b} gains most "
                f"on the {_CRITERIA[worst]}."
            )
    return lines


def grid_edges(comparison: pd.DataFrame, spec: StudySpec) -> list[str]:
    """The optima of :func:`controller_comparison` that lie on an end of their parameter's
    level-0 range (where a wider grid could move them).

    Parameters
    ----------
    comparison : pandas.DataFrame
        :func:`controller_comparison`.
    spec : StudySpec
        The study, for the parameter ranges.

    Returns
    -------
    list of str
        Markdown list items, one per parameter at an end (fixed parameters excluded).
    """
    lines = []
    for s in spec.structures:
        if s.name not in comparison.index or comparison.loc[s.name, "level"] < 0:
            continue
        for name, grid in s.grids.items():
            if grid.points < 2:
                continue
            value = float(comparison.loc[s.name, name])
            for end, where in ((grid.min, "lower"), (grid.max, "upper")):
                if np.isclose(value, end, rtol=1e-9):
                    lines.append(
                        f"- The {s.name} optimum has {name} = {value:.4g} at the {where} end "
                        "of its range: a wider range could move it."
                    )
    return lines
