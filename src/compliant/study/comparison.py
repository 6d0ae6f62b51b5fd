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

from compliant.study.results import StudyResults
from compliant.study.scoring import COSTS, optimum, score

__all__ = ["SEED_TABLE_2_1", "controller_comparison", "dataset_block"]

#: Table 2.1 as printed (ITAE, transparency, amplification, global) per structure type.
SEED_TABLE_2_1 = {
    "pi": (0.0451, 5.636e-5, 0.6338, 0.3527),
    "admittance": (0.0051, 6.168e-5, 0.4360, 0.1606),
    "lead_lag": (8.730e-4, 6.452e-5, 0.3147, 0.0746),
}
_FIELDS = ("nominal_stable", "certified", "margin", "margin_lower", "critical_frequency", *COSTS)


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
        block[name] = values.astype(bool) if name in ("nominal_stable", "certified") else values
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
