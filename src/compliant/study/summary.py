"""A study's results as ``summary.md``, CSV tables and figures (for ``compliant report``).

The summary claims only what the study computed: the optimum of every configuration, axis and
structure over its verified complementary-stable sets, the controller comparison at the first
configuration next to the seed's Table 2.1 (seed 000), and the map figures of every
two-parameter structure there. :func:`write_schedule_summary` does the same for a verified gain
schedule (§2.6.1, Fig. 2.14).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from compliant.study.comparison import controller_comparison, grid_edges, ranking_statement
from compliant.study.figures import compliance_figure, map_figures
from compliant.study.results import StudyResults
from compliant.study.schedule import ScheduleCheck

__all__ = ["write_schedule_summary", "write_study_summary"]


def _markdown(table: pd.DataFrame) -> list[str]:
    cols = list(table.columns)
    lines = ["| " + " | ".join(str(c) for c in cols) + " |", "|" + "---|" * len(cols)]
    for _, row in table.iterrows():
        cells = []
        for c in cols:
            v = row[c]
            if isinstance(v, float | np.floating):
                cells.append("—" if np.isnan(v) else f"{v:.4g}")
            else:
                cells.append(str(v).replace("|", "\\|"))
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def write_study_summary(results: StudyResults, out_dir: str | Path) -> list[Path]:
    """Write ``summary.md``, ``optimum.csv``, ``comparison.csv`` and map figures.

    Parameters
    ----------
    results : StudyResults
        A finished study.
    out_dir : str or Path
        Folder for the files (created if missing).

    Returns
    -------
    list of Path
        The files written.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    spec = results.spec
    optimum = results.optimum
    written = [out / "optimum.csv"]
    optimum.to_csv(written[0], index=False)
    first = str(optimum["configuration"].iloc[0])
    # Table 2.1 of seed 000 compares the structures on the z axis: that axis when studied.
    axis = spec.map_axis
    search = spec.margin.search
    lines = [
        f"# Optimization study {spec.name!r}",
        "",
        spec.description or "",
        "",
        f"{optimum['configuration'].nunique()} configurations × {len(spec.axes)} axes × "
        f"{len(spec.structures)} structures; margin search: {search}"
        + ("" if search == "certified" else " (grid-limited: NOT certified between frequencies)")
        + f"; normalization {spec.cost.normalization!r}, weights w = {list(spec.cost.weights)}. "
        + (
            "An optimum is taken over the parameter sets that are verified complementary stable "
            "(nominally stable, certified search closed over all frequencies (0, ∞), certified "
            "lower bound of the margin ≥ 1) and whose weighted costs are defined."
            if search == "certified"
            else "An optimum is taken over the parameter sets whose margin lower bound is ≥ 1 "
            "on the searched frequencies and whose weighted costs are defined: stable on that "
            "grid only, not a verdict of complementary stability."
        ),
        *(
            [
                "",
                "Pruned evaluation: the margins the optimum depends on were decided "
                f"({int(optimum['n_evaluated'].sum())} of {int(optimum['n_sets'].sum())} "
                "parameter sets, `n_evaluated` of `n_sets` per row; `n_stable` and `n_ranked` "
                "count among them); the others cannot beat the verified optimum or move the "
                'normalization and are not evaluated (docs/study.md, "Pruned evaluation").',
            ]
            if spec.margin.evaluation == "pruned"
            else []
        ),
        "",
        "## Optimum per configuration, axis and structure",
        "",
    ]
    keep = [
        c
        for c in (
            "configuration", "axis", "structure", "level", "global_cost", "C_beta", "C_T",
            "C_I", "margin", "margin_lower", "n_stable", "n_ranked", "n_evaluated", "n_sets",
        )
        if c in optimum.columns
    ]  # fmt: skip
    lines += _markdown(optimum[keep])
    if len(spec.structures) > 1:
        comparison = controller_comparison(results, first, axis, spec.cost.weights)
        written.append(out / "comparison.csv")
        comparison.to_csv(written[-1])
        shown = comparison.reset_index()
        cols = [c for c in ("structure", "global_cost", "seed_global", "C_beta", "seed_C_beta",
                            "C_T", "seed_C_T", "C_I", "seed_C_I", "margin", "n_ranked")
                if c in shown.columns]  # fmt: skip
        lines += [
            "",
            f"## Controller comparison at {first!r}, axis {axis} (Table 2.1 analogue)",
            "",
            "Best global cost per structure, normalized across structures (eqs. 2.30–2.31), "
            "next to the seed's printed Table 2.1 (`seed_*`; its model parameters differ, so "
            "the comparison is in kind and order, not digit for digit). A structure with no "
            "ranked set shows —.",
            "",
            *_markdown(shown[cols]),
            "",
            *ranking_statement(comparison),
            *grid_edges(comparison, spec),
        ]
    figures: list[Path] = []
    for s in spec.structures:
        if len(s.grids) == 2:
            figures += map_figures(results, out, configuration=first, structure=s.name, axis=axis)
    written += figures
    lines += ["", "## Figures", "", *(f"- `{f.name}`" for f in figures)]
    summary = out / "summary.md"
    summary.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return [*written, summary]


def write_schedule_summary(
    check: ScheduleCheck,
    results: StudyResults,
    out_dir: str | Path,
    *,
    structure: str = "admittance",
) -> list[Path]:
    """Write a verified gain schedule: ``schedule.json``, its Fig. 2.14 analogue and
    ``summary.md`` with the fit and the check at every configuration.

    Parameters
    ----------
    check : ScheduleCheck
        From :func:`~compliant.study.verify_gain_schedule`; its ``verified`` schedule is
        written.
    results : StudyResults
        The study the schedule was fitted to.
    out_dir : str or Path
        Folder for the files (created if missing).
    structure : str
        The admittance structure the schedule was fitted to.

    Returns
    -------
    list of Path
        The files written.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    verified = check.verified
    written = [verified.save(out / "schedule.json")]
    figure = compliance_figure(
        results, out, structure=structure, axis=verified.axis, schedule=verified
    )
    written.append(figure)
    table = pd.DataFrame(
        {
            "configuration": check.names,
            "compliance (m/N)": check.compliance,
            "gain (m/(N·s))": check.gain,
            "time constant (s)": check.time_constant,
            "margin": check.margin,
            "margin_lower": check.margin_lower,
            "complementary stable": np.where(check.stable, "yes", "NO"),
            "largest stable factor": check.required,
        }
    )
    lo, hi = verified.compliance_range
    backoff = (
        "no back-off was needed: the schedule as fitted is complementary stable everywhere it "
        "was checked"
        if check.backoff == 1.0
        else f"the gain is backed off by the factor {check.backoff:g}, the smallest that makes "
        "every checked configuration complementary stable"
    )
    tau = (
        f"m_v/c_v = {verified.time_constant:.4g} s, constant (evaluated by the study at every "
        "configuration)"
        if verified.time_constant_slope == 0
        else f"m_v/c_v = {verified.time_constant:.4g} s "
        f"{'−' if verified.time_constant_slope < 0 else '+'} "
        f"{abs(verified.time_constant_slope):.4g} s·N/m × C"
    )
    lines = [
        f"# Gain schedule of study {results.spec.name!r} (§2.6.1, Fig. 2.14 analogue)",
        "",
        f"β_o/c_v = {verified.backoff:g} × ({verified.intercept:.6g} "
        f"{'−' if verified.slope < 0 else '+'} {abs(verified.slope):.6g} C) m/(N·s), "
        f"with C the Cartesian compliance along {verified.axis} (m/N, eq. 2.36, K_θ = I), "
        f"fitted to {len(verified.fit_configurations)} optima (R² = {verified.r_squared:.4f}); "
        f"{tau}; valid for C in [{lo:.6g}, {hi:.6g}] m/N.",
        "",
        f"Verified with the certified margin (eq. 2.11, all frequencies) at each configuration "
        f"of the study and halfway (in joint space) between successive ones: {backoff}.",
        "",
        *_markdown(table),
        "",
        "## Figures",
        "",
        f"- `{figure.name}`",
    ]
    summary = out / "summary.md"
    summary.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return [*written, summary]
