"""Figures of a study: the maps of Figs. 2.7–2.11 and the compliance relation of Fig. 2.14.

matplotlib is imported inside the functions only (as in :mod:`compliant.plotting`, whose
``save_figure`` is used); these figures are drawn from :class:`StudyResults`, so they live with
the study.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from compliant.plotting.frequency import save_figure
from compliant.study.results import StudyResults
from compliant.study.schedule import GainSchedule

__all__ = ["compliance_figure", "map_figures"]

_MAPS = (
    ("margin", "robust stability margin κ* (eq. 2.11)", "–", "2.7"),
    ("C_beta", "amplification cost C_β (eq. 2.23)", "–", "2.8"),
    ("C_T", "transparency cost C_T (eq. 2.24)", "m/(N·s)", "2.9"),
    ("C_I", "ITAE cost C_I (eq. 2.25)", "m·s/N", "2.10"),
    ("global_cost", "global cost C (eq. 2.26)", "–", "2.11"),
)


def map_figures(
    results: StudyResults,
    out: str | Path,
    *,
    configuration: str,
    structure: str = "admittance",
    axis: str = "z",
) -> list[Path]:
    """Maps of a two-parameter structure's level-0 grid (Figs. 2.7–2.11 analogues).

    One PNG per quantity: the margin κ* (sets that are not complementary stable hatched), the
    three costs and the global cost (NaN where not ranked, shown blank), each with the study's
    optimum for the configuration and axis marked (a red dot; at level ≥ 1 it lies between
    the level-0 grid points).

    Parameters
    ----------
    results : StudyResults
        The study.
    out : str or Path
        Folder for the files (created if missing).
    configuration : str
        The configuration's name.
    structure : str
        A structure with two parameters (the admittance: β_o/c_v, m_v/c_v).
    axis : {"x", "y", "z"}
        The axis.

    Returns
    -------
    list of Path

    Raises
    ------
    ValueError
        If the structure does not have two parameters.
    """
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap, LogNorm
    from matplotlib.patches import Patch

    spec = results.spec
    names = list(spec.structure(structure).grids)
    if len(names) != 2:
        raise ValueError(f"maps need a structure with two parameters, {structure!r} has {names}")
    ds = results.dataset(structure).sel(configuration=configuration, axis=axis)
    x, y = (ds[k].values for k in names)
    kind = spec.structure(structure).kind
    labels = [f"{kind.symbols[k]} ({kind.units[k]})" for k in names]
    stable = ds.admissible.values == 1
    table = results.optimum
    row = table[
        (table.configuration == configuration)
        & (table.axis == axis)
        & (table.structure == structure)
    ]
    best = row.iloc[0] if len(row) and row.iloc[0].level >= 0 else None
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for name, quantity, unit, figure in _MAPS:
        values = ds[name].values.astype(float)
        fig, ax = plt.subplots(figsize=(6.8, 4.8))
        positive = values[np.isfinite(values) & (values > 0)]
        norm = (
            LogNorm(vmin=positive.min(), vmax=positive.max())
            if name != "margin" and positive.size
            else None
        )
        mesh = ax.pcolormesh(x, y, np.ma.masked_invalid(values).T, shading="auto", norm=norm)
        excluded = np.ma.masked_where(stable, np.ones(stable.shape))
        ax.pcolor(
            x,
            y,
            excluded.T,
            shading="auto",
            cmap=ListedColormap(["none"]),
            hatch="//",
            edgecolor="0.35",
            linewidth=0.0,
        )
        handles = [
            Patch(facecolor="none", edgecolor="0.35", hatch="//", label="not complementary stable")
        ]
        if best is not None:
            (dot,) = ax.plot(
                best[names[0]],
                best[names[1]],
                "r.",
                markersize=12,
                label=f"optimum (level {int(best.level)})",
            )
            handles.insert(0, dot)
        for scale, set_scale in zip(
            (spec.structure(structure).grids[k].scale for k in names),
            (ax.set_xscale, ax.set_yscale),
            strict=True,
        ):
            set_scale("log" if scale == "log" else "linear")
        ax.set_xlabel(labels[0])
        ax.set_ylabel(labels[1])
        ax.set_title(f"{quantity}, {configuration}, {axis} (Fig. {figure} analogue)", fontsize=9)
        ax.legend(handles=handles, fontsize=8, loc="lower left")
        fig.colorbar(mesh, ax=ax, label=f"{name} ({unit})")
        safe = configuration.replace("/", "-")
        written.append(save_figure(fig, folder / f"{structure}_{safe}_{axis}_{name}.png"))
    return written


def compliance_figure(
    results: StudyResults,
    out: str | Path,
    *,
    structure: str = "admittance",
    axis: str = "z",
    schedule: GainSchedule | None = None,
) -> Path:
    """Optimal β_o/c_v and m_v/c_v against the compliance along the axis (Fig. 2.14 analogue).

    Parameters
    ----------
    results : StudyResults
        A study of the admittance at several configurations.
    out : str or Path
        Folder for the file (created if missing).
    structure : str
        The admittance structure.
    axis : {"x", "y", "z"}
        The axis.
    schedule : GainSchedule, optional
        A fitted schedule to draw (its line, R² and back-off).

    Returns
    -------
    Path
    """
    import matplotlib.pyplot as plt

    table = results.optimum
    rows = table[(table.structure == structure) & (table.axis == axis) & (table.level >= 0)]
    rows = rows.sort_values("compliance")
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(6.4, 6.0), sharex=True)
    top.plot(rows.compliance, rows.gain, "o", label="optimum of each configuration")
    if schedule is not None:
        c = np.linspace(*schedule.compliance_range, 50)
        fitted = schedule.intercept + schedule.slope * c
        top.plot(c, fitted, "-", label=f"linear fit, R² = {schedule.r_squared:.3f}")
        if schedule.backoff < 1:
            top.plot(c, schedule.backoff * fitted, "--", label=f"backed off ×{schedule.backoff:g}")
    top.set_ylabel("β_o/c_v (m/(N·s))")
    top.legend(fontsize=8)
    bottom.plot(rows.compliance, rows.time_constant, "s", color="C2", label="optimum")
    if schedule is not None:
        c = np.linspace(*schedule.compliance_range, 50)
        bottom.plot(c, schedule.time_constant_at(c), "-", color="C2", label="schedule")
    limit = results.spec.min_time_constant
    bottom.axhline(limit, color="0.4", linestyle=":", label=f"hardware limit {limit:g} s")
    bottom.set_ylabel("m_v/c_v (s)")
    bottom.set_xlabel(f"Cartesian compliance along {axis} (m/N, eq. 2.36, K_θ = I)")
    bottom.legend(fontsize=8)
    top.set_title("Optimal admittance against the compliance (Fig. 2.14 analogue)", fontsize=10)
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    return save_figure(fig, folder / f"{structure}_{axis}_compliance.png")
