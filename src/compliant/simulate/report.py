"""Write the simulation figures and a Markdown summary of their outcomes into a directory.

:func:`write_simulation_report` runs the impact tests and the pull-off (seed 000, §2.6.2), the
tethered vehicle under both controllers and the table against the wall (seed 001,
§6.3–6.4), saves the Figs. 2.15, 2.16, 6-13, 6-14 and 6-16 analogues and ``summary.md``
with the nine impact outcomes next to the robust margins and the seed's statements.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import TextIO

import numpy as np

from compliant.progress import Stages
from compliant.simulate.impacts import (
    GAINS,
    SEED_STATEMENTS,
    SURFACES,
    ImpactStudy,
    impact_study,
    pull_off,
)
from compliant.simulate.table import LBF_PER_IN, wall_scenario
from compliant.simulate.units import FOOT, POUND_FORCE
from compliant.simulate.vehicle import LBF_PER_FT, cable_tension_scenario, positioning_scenario

__all__ = ["impact_table", "write_simulation_report"]


def _margin_text(study: ImpactStudy, gain: float) -> str:
    m = study.margins[gain]
    if str(m.capped_by) == "mass":
        return f"≥ {float(m.margin):.3g} (mass cap)"
    return f"{float(m.margin):.3g}"


def _seconds(value: float) -> str:
    return "–" if not np.isfinite(value) else f"{value:.3f}"


def impact_table(study: ImpactStudy) -> str:
    """The impact outcomes as a Markdown table, one row per run.

    Parameters
    ----------
    study : ImpactStudy

    Returns
    -------
    str
        Columns: gain, surface, class (pressing / after release), the measured quantities
        the class rests on (:attr:`~compliant.simulate.impacts.ImpactOutcome.evidence`),
        settling time, residual oscillation of the contact and operator forces when pressing,
        peak contact force, amplification, robust margin of the gain, the seed's statement,
        best on the surface.
    """
    lines = [
        "| β_o/c_v (m/(N·s)) | surface | class | pressing / after release | measured "
        "| settling (s) | residual F_e / F_o (N) | peak F_e (N) | F_e/F_o | robust margin "
        "| seed (§2.6.2) | best |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for (g, s), o in study.outcomes.items():
        press = o.contact_phase
        residual = (
            "–"
            if press is None
            else f"{press.residual_environment:.2f} / {press.residual_operator:.2f}"
        )
        ratio = "–" if not np.isfinite(o.mean_ratio) else f"{o.mean_ratio:.3f}"
        lines.append(
            f"| {g:g} | {s} | {o.classification} | {o.contact_class} / {o.release_class} "
            f"| {o.evidence} | {_seconds(o.settling_time)} | {residual} "
            f"| {o.peak_force:.0f} | {ratio} "
            f"| {_margin_text(study, g)} | {SEED_STATEMENTS.get((g, s), '')} "
            f"| {'yes' if study.best.get(s) == g else ''} |"
        )
    return "\n".join(lines)


def write_simulation_report(
    out: str | Path,
    *,
    gains: tuple[float, ...] = GAINS,
    surfaces: tuple[str, ...] = tuple(SURFACES),
    progress: TextIO | None = None,
) -> Path:
    """Run every scenario and write its figures and ``summary.md`` into ``out``.

    Parameters
    ----------
    out : str or Path
        Output directory (created if missing).
    gains : tuple of float
        β_o/c_v of the impact tests (m/(N·s)).
    surfaces : tuple of str
        Surfaces of the impact tests (keys of :data:`~compliant.simulate.impacts.SURFACES`).
    progress : text stream, optional
        Where the scenarios are announced as they run (none by default).

    Returns
    -------
    Path
        The written ``summary.md``.
    """
    import matplotlib.pyplot as plt

    from compliant.simulate.plotting import (
        plot_cable_tension,
        plot_impact_grid,
        plot_positioning,
        plot_pull_off,
        plot_wall,
    )

    directory = Path(out)
    directory.mkdir(parents=True, exist_ok=True)
    clock = time.perf_counter()
    stages = Stages("simulation", 5, progress)
    with stages.stage(f"KUKA impact tests ({len(gains)} gains × {len(surfaces)} surfaces)"):
        study = impact_study(gains=gains, surfaces=surfaces)
    with stages.stage("KUKA stiction pull-off"):
        pull = pull_off()
    with stages.stage("tethered vehicle, impedance control"):
        tension = cable_tension_scenario()
    with stages.stage("tethered vehicle, positioning control"):
        positioning = positioning_scenario()
    with stages.stage("one-axis table against a wall"):
        wall = wall_scenario()
    elapsed = time.perf_counter() - clock
    figures = {
        "fig_2_15_impacts.png": plot_impact_grid(study),
        "fig_2_16_pull_off.png": plot_pull_off(pull),
        "fig_6_13_impedance_vehicle.png": plot_cable_tension(tension),
        "fig_6_14_positioning_vehicle.png": plot_positioning(positioning),
        "fig_6_16_table_wall.png": plot_wall(wall),
    }
    for name, fig in figures.items():
        fig.savefig(directory / name, dpi=120)
        plt.close(fig)
    regions = "\n".join(
        f"| {r.name} | {r.expected / POUND_FORCE:.2f} | {r.measured / POUND_FORCE:.3f} | "
        + ("–" if not r.expected else f"{100 * r.relative_error:.3f} %")
        + " |"
        for r in tension.regions
    )
    c = positioning.sway_cycle
    lo, hi = positioning.tension_range
    s_imp, s_pos = tension.contact_eigenvalue, positioning.contact_eigenvalue
    text = f"""# Time-domain simulations (seeds 000 §2.6.2 and 001 §6.3–6.4)

Method and parameters: `docs/simulate.md`. All scenarios ran in {elapsed:.1f} s here.

## Impact tests (Fig. 2.15 analogue, `fig_2_15_impacts.png`)

KUKA LWR 4+ model at the `stiff` pose (z-compliance 0.2 m/N), operator m = 3 kg,
c = 30 N·s/m, k = 10 N/m pushing 20 N down, amplification 5, m_v/c_v = 0.005 s, 1 kHz loop.
Classes and metrics as defined in `compliant.simulate.impacts` (pressing window 0.9–2.05 s,
free window 2.4–3.0 s after the release); residuals are half peak-to-peak on the pressing
window; robust margin: certified, human and stiff-environment boxes of §2.5.2, z axis,
continuous loop, same pose.

{impact_table(study)}

## Pull-off (Fig. 2.16 analogue, `fig_2_16_pull_off.png`)

β_o/c_v = {GAINS[0]:g} on rubber, 100 N pressed, the operator reversing to 15 N up in 0.05 s;
joint friction at the link outputs (Coulomb 1.5 % of each torque limit, breakaway 1.3 times
that, 0.5 N·m·s/rad): lift-off delay {1e3 * pull.stiction_time:.1f} ms, extra tool force
{pull.extra_tool_force:.2f} N, difference of the operator's force
{pull.operator_force_difference:.2f} N (seed: 0.15 s stiction, 4 N extra, unfelt by the
operator).

## Tethered vehicle, impedance control (Fig. 6-13 analogue, `fig_6_13_impedance_vehicle.png`)

| region | K × offset (lbf) | simulated tension (lbf) | error |
|---|---|---|---|
{regions}

Impact peak {tension.impact_peak / POUND_FORCE:.0f} lbf when the cable becomes taut; without
the force feedforward the same state feedback gives a static X stiffness of
{tension.static_stiffness_without_feedforward / LBF_PER_FT:.2f} lbf/ft instead of 10 lbf/ft.
Sampled loop with the taut cable linearized: least stable eigenvalue
{s_imp.real:.3f} {s_imp.imag:+.3f}j 1/s (stable).

## Tethered vehicle, positioning controller (Fig. 6-14 analogue, `fig_6_14_positioning_vehicle.png`)

Command {positioning.offset * 1e3:.0f} mm beyond the cable's slack length, measured over
{positioning.window[0]:.0f}–{positioning.window[1]:.0f} s: limit cycle with period
{c.period:.3f} s (± {c.period_spread:.3f} s over {c.cycles} cycles), sway amplitude
{c.amplitude * 1e3:.0f} mm ({c.amplitude / FOOT:.3f} ft) about the anchor line, X amplitude
{positioning.surge_amplitude * 1e3:.1f} mm ({positioning.surge_amplitude / FOOT:.3f} ft);
tension between {lo / POUND_FORCE:.0f} and {hi / POUND_FORCE:.0f} lbf,
{positioning.onsets_per_second:.1f} cable impacts per second. Sampled loop with the taut
cable linearized: {s_pos.real:.3f} {s_pos.imag:+.3f}j 1/s (unstable). With the command 3 ft
beyond the cable the integrators wind up into thruster saturation and the vehicle rests on
the cable: steady tension {positioning.beyond_tension / POUND_FORCE:.1f} lbf.

## Table against the wall (Fig. 6-16 analogue, `fig_6_16_table_wall.png`)

K = 3.5 lbf/in, 4 Hz, ζ = 1.1, sampled at 0.01 s, the command 1.5 in beyond the wall at its
peak; contact stiffness {wall.table.contact.stiffness / LBF_PER_IN:.0f} lbf/in. In contact the force
differs from K (command − wall) by at most {100 * wall.stiffness_error:.1f} % of its peak and from
the series prediction K k/(K + k) (command − wall) by {100 * wall.series_error:.2f} %; peak force
{wall.peak_force / POUND_FORCE:.2f} lbf. Sampled contact loop: spectral radius
{wall.contact_radius:.3f}; stable up to a contact stiffness of
{wall.stability_limit / LBF_PER_IN:.0f} lbf/in ({wall.stability_limit:.3g} N/m).
"""
    path = directory / "summary.md"
    path.write_text(text, encoding="utf-8")
    return path
