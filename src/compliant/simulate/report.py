"""Write the simulation figures and a Markdown summary of their outcomes into a directory.

:func:`write_simulation_report` runs the impact tests and the pull-off (seed 000, §2.6.2), the
tethered vehicle under both controllers and the table against the wall (seed 001,
§6.3–6.4), saves the Figs. 2.15, 2.16, 6-13, 6-14 and 6-16 analogues and ``summary.md``
with the nine impact outcomes (each class next to the measured quantities it rests on) beside
the robust margins and the seed's statements, the ablations of the explained outcomes (the
suspected cause changed, the cause the runs support computed from them) and the table's
stability limit for the simulated plant, checked by the simulator, against the contact damping.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import TextIO

import numpy as np

from compliant.progress import Stages
from compliant.simulate.impacts import (
    GAINS,
    RULE,
    SEED_STATEMENTS,
    SURFACES,
    HandAblation,
    ImpactStudy,
    firm_operator,
    hand_ablation,
    impact_study,
    pull_off,
    pull_off_ablation,
)
from compliant.simulate.montecarlo import MonteCarloResult, monte_carlo
from compliant.simulate.table import (
    LBF_PER_IN,
    OneAxisTable,
    contact_stability_bands,
    design_table_impedance,
    simulated_stability_limit,
    wall_scenario,
)
from compliant.simulate.units import FOOT, POUND_FORCE
from compliant.simulate.vehicle import (
    LBF_PER_FT,
    LimitCycleAblation,
    TetheredVehicle,
    cable_tension_scenario,
    limit_cycle_ablation,
    positioning_scenario,
)

__all__ = [
    "damping_table",
    "hand_table",
    "impact_table",
    "limit_cycle_table",
    "write_simulation_report",
]

#: Contact dampings of the table's stability-limit study (N·s/m).
DAMPINGS = (0.0, 25.0, 50.0, 100.0, 150.0, 175.0, 200.0)
#: Contact stiffnesses searched for stable bands (N/m).
SEARCH = (1.0, 1e7)


def _margin_text(study: ImpactStudy, gain: float) -> str:
    m = study.margins[gain]
    if str(m.capped_by) == "mass":
        return f"≥ {float(m.margin):.3g} (mass cap)"
    return f"{float(m.margin):.3g}"


def _stability(s: complex) -> str:
    """'stable' or 'unstable' from the sign of a continuous-time eigenvalue's real part."""
    return "stable" if s.real < 0 else "unstable"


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


def hand_table(ablation: HandAblation) -> str:
    """The impact runs of one gain with the two hands as a Markdown table.

    Parameters
    ----------
    ablation : HandAblation

    Returns
    -------
    str
        One row per surface: the class and its evidence with each hand.
    """
    a, b = ablation.masses
    lines = [
        f"| surface | {a:g} kg hand | measured | {b:g} kg hand | measured |",
        "|---|---|---|---|---|",
    ]
    for s in ablation.surfaces():
        x, y = ablation.outcomes[(a, s)], ablation.outcomes[(b, s)]
        lines.append(
            f"| {s} | {x.classification} | {x.evidence} | {y.classification} | {y.evidence} |"
        )
    return "\n".join(lines)


def limit_cycle_table(ablation: LimitCycleAblation) -> str:
    """The runs of the vehicle's limit-cycle ablation as a Markdown table.

    Parameters
    ----------
    ablation : LimitCycleAblation

    Returns
    -------
    str
        One row per run: sampling, saturation, the sampled taut-loop eigenvalue and its
        stability, the measured motion and the tension range.
    """
    lines = [
        "| run | sampling (Hz) | thrust saturation | taut-loop eigenvalue (1/s) | measured motion "
        "(last 40 s) | tension (lbf) |",
        "|---|---|---|---|---|---|",
    ]
    for r in ablation.runs:
        s = r.contact_eigenvalue
        lo, hi = r.tension_range
        lines.append(
            f"| {r.name} | {1 / r.sample_time:.0f} | {'on' if r.saturation else 'off'} "
            f"| {s.real:.3f} {s.imag:+.1f}j ({_stability(s)}) | {r.describe()} "
            f"| {lo / POUND_FORCE:.0f}–{hi / POUND_FORCE:.0f} |"
        )
    return "\n".join(lines)


def damping_table(
    table: OneAxisTable, dampings: tuple[float, ...] = DAMPINGS, sample_time: float = 0.01
) -> str:
    """The stable contact-stiffness bands of the table for several contact dampings.

    Parameters
    ----------
    table : OneAxisTable
    dampings : tuple of float
        Contact dampings c (N·s/m), ≥ 0.
    sample_time : float
        Controller period (s).

    Returns
    -------
    str
        A Markdown table: c, the stable bands of
        :func:`~compliant.simulate.table.contact_stability_bands` (amplifier included) in
        lbf/in searched over :data:`SEARCH`, or "none".
    """
    design = design_table_impedance(table)
    low, high = SEARCH
    lines = [
        f"| contact damping (N·s/m) | stable contact stiffness (lbf/in; searched "
        f"{low:g} to {high:.0e} N/m) |",
        "|---|---|",
    ]
    for c in dampings:
        bands = contact_stability_bands(
            table, design, sample_time, damping=c, stiffness_range=SEARCH
        )
        text = ", ".join(
            f"up to {b / LBF_PER_IN:.4g}"
            if a == low
            else f"{a / LBF_PER_IN:.4g} to {b / LBF_PER_IN:.4g}"
            for a, b in bands
        )
        lines.append(f"| {c:g} | {text or 'none'} |")
    return "\n".join(lines)


#: Uniform samples per gain of the report's Monte Carlo (the 64 vertices come on top).
MONTE_CARLO_SAMPLES = 100
#: Gains of the report's Monte Carlo: the certified optimum and the uncertified high gain.
MONTE_CARLO_GAINS = (0.017, 0.033)


def write_simulation_report(
    out: str | Path,
    *,
    gains: tuple[float, ...] = GAINS,
    surfaces: tuple[str, ...] = tuple(SURFACES),
    ablations: bool = True,
    progress: TextIO | None = None,
    monte_carlo_samples: int = MONTE_CARLO_SAMPLES,
    monte_carlo_gains: tuple[float, ...] = MONTE_CARLO_GAINS,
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
    ablations : bool
        Also run each explained outcome with its suspected cause changed and state the cause
        the runs support: the highest gain with another hand
        (:func:`~compliant.simulate.impacts.hand_ablation`), the pull-off with softened joint
        control (:func:`~compliant.simulate.impacts.pull_off_ablation`), the vehicle's limit
        cycle at 200 Hz and without thrust saturation
        (:func:`~compliant.simulate.vehicle.limit_cycle_ablation`).
    progress : text stream, optional
        Where the scenarios are announced as they run (none by default).
    monte_carlo_samples : int
        Uniform samples per gain of the Monte Carlo section
        (:func:`~compliant.simulate.montecarlo.monte_carlo`), ≥ 0.
    monte_carlo_gains : tuple of float
        β_o/c_v of the Monte Carlo section (m/(N·s)).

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
    stages = Stages("simulation", 10 if ablations else 7, progress)
    with stages.stage(f"KUKA impact tests ({len(gains)} gains × {len(surfaces)} surfaces)"):
        study = impact_study(gains=gains, surfaces=surfaces)
    if ablations:
        with stages.stage(f"KUKA impact tests at {max(gains):g} with another hand"):
            hands = hand_ablation(study, gain=max(gains))
    with stages.stage("KUKA stiction pull-off"):
        pull = pull_off()
    if ablations:
        with stages.stage("KUKA stiction pull-off with softened joint control"):
            pull_ablation = pull_off_ablation(pull)
    with stages.stage("tethered vehicle, impedance control"):
        tension = cable_tension_scenario()
    with stages.stage("tethered vehicle, positioning control"):
        positioning = positioning_scenario()
    if ablations:
        with stages.stage("tethered vehicle, limit cycle at 200 Hz and without saturation"):
            cycle = limit_cycle_ablation()
    with stages.stage("one-axis table against a wall"):
        wall = wall_scenario()
    with stages.stage("one-axis table, stability limit by simulation"):
        design = design_table_impedance(wall.table)
        ideal = contact_stability_bands(wall.table, design, 0.01, amplifier=False)
        ideal_limit = next(b for a, b in ideal if a <= wall.table.contact.stiffness <= b)
        simulated = simulated_stability_limit(
            wall.table, design, (0.9 * wall.stability_limit, 1.1 * wall.stability_limit)
        )
        dampings = damping_table(wall.table)
    with stages.stage(
        f"Monte Carlo against the certificate ({monte_carlo_samples} samples + 64 vertices "
        f"× {len(monte_carlo_gains)} gains)"
    ):
        carlo = [monte_carlo(g, monte_carlo_samples) for g in monte_carlo_gains]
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
    vehicle = positioning.run.controller
    limits = TetheredVehicle.recon().thrust_limit
    capacity = np.cos(vehicle.heading) * limits[0] + np.sin(vehicle.heading) * limits[1]
    hand_section = pull_section = cycle_section = ""
    if ablations:
        hand_section = f"""
### Ablation: another hand in the box

The same runs at β_o/c_v = {hands.gain:g} with a {hands.masses[1]:g} kg hand instead of
{hands.masses[0]:g} kg (damping, stiffness and push unchanged):

{hand_table(hands)}

{hands.cause()}
"""
        pull_section = f"""
### Ablation: softer joint position control

The same pull-off with the joint gains K_P × {pull_ablation.gain_scale:g} (K_D ×
{np.sqrt(pull_ablation.gain_scale):.3g}): lift-off delay
{1e3 * pull_ablation.softened.stiction_time:.1f} ms, extra tool force
{pull_ablation.softened.extra_tool_force:.2f} N, difference of the operator's force
{pull_ablation.softened.operator_force_difference:.2f} N. {pull_ablation.cause()}
"""
        cycle_section = f"""
### Ablation: 200 Hz sampling and no thrust saturation

{limit_cycle_table(cycle)}

{cycle.cause()}
"""
    k_table = wall.table.contact.stiffness
    hand = firm_operator()
    beyond_fraction = positioning.beyond_tension / capacity
    text = f"""# Time-domain simulations (seeds 000 §2.6.2 and 001 §6.3–6.4)

Method and parameters: `docs/simulate.md`. All scenarios ran in {elapsed:.1f} s here.

## Impact tests (Fig. 2.15 analogue, `fig_2_15_impacts.png`)

KUKA LWR 4+ model at the `stiff` pose (z-compliance 0.2 m/N), operator m = {hand.mass:g} kg,
c = 30 N·s/m, k = 10 N/m pushing 20 N down, amplification 5, m_v/c_v = 0.005 s, 1 kHz loop.
Classes and metrics as defined in `compliant.simulate.impacts` (pressing window 0.9–2.05 s,
free window 2.4–3.0 s after the release); residuals r are half peak-to-peak, σ the envelope
growth rate with the R² of its exponential fit. Rule: {RULE}. Robust margin: certified, human
and stiff-environment boxes of §2.5.2, z axis, continuous loop, same pose.

{impact_table(study)}

{hand_section}
## Pull-off (Fig. 2.16 analogue, `fig_2_16_pull_off.png`)

β_o/c_v = {GAINS[0]:g} on rubber, 100 N pressed, the operator reversing to 15 N up in 0.05 s;
joint friction at the link outputs (Coulomb 1.5 % of each torque limit, breakaway 1.3 times
that, 0.5 N·m·s/rad): lift-off delay {1e3 * pull.stiction_time:.1f} ms, extra tool force
{pull.extra_tool_force:.2f} N, difference of the operator's force
{pull.operator_force_difference:.2f} N (seed: 0.15 s stiction, 4 N extra, unfelt by the
operator).

{pull_section}
## Tethered vehicle, impedance control (Fig. 6-13 analogue, `fig_6_13_impedance_vehicle.png`)

| region | K × offset (lbf) | simulated tension (lbf) | error |
|---|---|---|---|
{regions}

Impact peak {tension.impact_peak / POUND_FORCE:.0f} lbf when the cable becomes taut; without
the force feedforward the same state feedback gives a static X stiffness of
{tension.static_stiffness_without_feedforward / LBF_PER_FT:.2f} lbf/ft instead of 10 lbf/ft.
Sampled loop with the taut cable linearized: least stable eigenvalue
{s_imp.real:.3f} {s_imp.imag:+.3f}j 1/s ({_stability(s_imp)}).

## Tethered vehicle, positioning controller (Fig. 6-14 analogue, `fig_6_14_positioning_vehicle.png`)

Command {positioning.offset * 1e3:.0f} mm beyond the cable's slack length, measured over
{positioning.window[0]:.0f}–{positioning.window[1]:.0f} s: sway cycle with period
{c.period:.3f} s (± {c.period_spread:.3f} s over {c.cycles} cycles), sway amplitude
{c.amplitude * 1e3:.0f} mm ({c.amplitude / FOOT:.3f} ft) about the anchor line, X amplitude
{positioning.surge_amplitude * 1e3:.1f} mm ({positioning.surge_amplitude / FOOT:.3f} ft);
tension between {lo / POUND_FORCE:.0f} and {hi / POUND_FORCE:.0f} lbf,
{positioning.onsets_per_second:.1f} cable impacts per second. Sampled loop with the taut
cable linearized: {s_pos.real:.3f} {s_pos.imag:+.3f}j 1/s ({_stability(s_pos)}). With the
command 3 ft beyond the cable: steady tension {positioning.beyond_tension / POUND_FORCE:.1f} lbf,
{100 * beyond_fraction:.1f} % of the X force the saturated surge and sway thrusts give at
the heading ({capacity / POUND_FORCE:.1f} lbf).

{cycle_section}
## Table against the wall (Fig. 6-16 analogue, `fig_6_16_table_wall.png`)

K = 3.5 lbf/in, 4 Hz, ζ = 1.1, sampled at 0.01 s, the command 1.5 in beyond the wall at its
peak; contact stiffness {k_table / LBF_PER_IN:.0f} lbf/in. In contact the force
differs from K (command − wall) by at most {100 * wall.stiffness_error:.1f} % of its peak and from
the series prediction K k/(K + k) (command − wall) by {100 * wall.series_error:.2f} %; peak force
{wall.peak_force / POUND_FORCE:.2f} lbf. Sampled contact loop (the simulated plant linearized:
1 kHz amplifier, contact damping, viscous slide friction): spectral radius
{wall.contact_radius:.3f} ({"stable" if wall.contact_radius < 1 else "unstable"}).

### Stability limit of the simulated plant

Largest stable contact stiffness of the sampled loop: {wall.stability_limit / LBF_PER_IN:.1f} lbf/in
({wall.stability_limit:.4g} N/m) with the amplifier's lag; {ideal_limit / LBF_PER_IN:.1f} lbf/in
with an ideal amplifier. Simulator, bisection on the contact stiffness (pressed on the wall,
Coulomb friction removed; stable when the force envelope decays): stable at
{simulated.stable / LBF_PER_IN:.2f} lbf/in, growing at {simulated.unstable / LBF_PER_IN:.2f}
lbf/in ({len(simulated.runs)} runs); the z-plane limit lies
{"inside" if simulated.stable <= wall.stability_limit <= simulated.unstable else "outside"}
that bracket. The limit depends on the contact damping assumed (sampled loop, amplifier
included):

{dampings}
"""
    text += _monte_carlo_section(carlo)
    path = directory / "summary.md"
    path.write_text(text, encoding="utf-8")
    return path


def _monte_carlo_section(results: list[MonteCarloResult]) -> str:
    """The Monte Carlo section of ``summary.md``: the certificate and the counts per class."""
    parts = [
        "\n## Monte Carlo against the certificate (`compliant simulate montecarlo`)\n\n"
        "Impact runs of the set-up above with the operator (m_o, c_o, k_o) and the surface "
        "(m_e at the tool, Kelvin–Voigt c_e, k_e) drawn from the human and stiff-environment "
        "boxes of §2.5.2: uniform samples (seed 0), the 64 vertices and, for a margin κ below "
        "1, the destabilizing pair the margin reports and its image on the box (the nominal "
        "plus the pair's deviation over κ); classes as above. Counts of these "
        "runs only (method and what they do not show: `docs/simulate.md`).\n"
    ]
    for result in results:
        m = result.margin
        margin = float(m.margin)
        if margin < 1.0:
            pair = ", ".join(f"{k} = {float(v):.4g}" for k, v in m.destabilizing.items())
            head = f"robust margin {margin:.3g} < 1, reported destabilizing pair {pair}"
        else:
            certified = "certified" if bool(m.certified) else "not certified"
            capped = f", capped by the {m.capped_by} limit" if str(m.capped_by) else ""
            head = f"robust margin ≥ {margin:.3g}{capped} ({certified})"
        parts.append(
            f"\nβ_o/c_v = {result.gain:g} m/(N·s): {head}; {result.samples} samples.\n\n"
            f"{result.markdown()}\n"
        )
    return "".join(parts)
