"""Figures of the simulations (analogues of seed 000 Figs. 2.15–2.16, seed 001 Figs. 6-13–6-16).

matplotlib is imported when a function is called, never at import time. Each function
returns the :class:`matplotlib.figure.Figure` it drew; the caller owns saving and styling.
Seed-001 figures use the seed's units (ft, lbf, in).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import xarray as xr

from compliant.simulate.units import FOOT, INCH, POUND_FORCE

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from compliant.simulate.impacts import ImpactStudy, PullOff
    from compliant.simulate.table import WallScenario
    from compliant.simulate.vehicle import CableTensionScenario, PositioningScenario

__all__ = [
    "plot_cable_tension",
    "plot_impact_grid",
    "plot_positioning",
    "plot_pull_off",
    "plot_series",
    "plot_wall",
]


def plot_series(
    data: xr.Dataset,
    names: Sequence[str],
    *,
    ax: Axes | None = None,
    select: dict[str, object] | None = None,
    scale: float = 1.0,
    units: str | None = None,
) -> Axes:
    """Plot data variables of a simulation Dataset against time, labelled with their units.

    Parameters
    ----------
    data : xarray.Dataset
        From a simulation run (``time`` coordinate in s).
    names : sequence of str
        Variables to draw on the same axes.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; a new figure otherwise.
    select : dict, optional
        ``DataArray.sel`` keys for vector variables (e.g. ``{"axis": "z"}``).
    scale : float
        Factor applied to the values (e.g. 1/POUND_FORCE for lbf).
    units : str, optional
        Unit label after scaling; the variables' ``units`` attribute by default.

    Returns
    -------
    matplotlib.axes.Axes
    """
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots()
    for name in names:
        da = data[name]
        if select:
            da = da.sel({k: v for k, v in select.items() if k in da.dims})
        ax.plot(data.time.values, da.values * scale, label=da.attrs.get("long_name", name), lw=0.9)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(units if units is not None else data[names[0]].attrs.get("units", ""))
    ax.legend(fontsize=7)
    return ax


def plot_impact_grid(study: ImpactStudy) -> Figure:
    """Fig. 2.15 analogue: contact force and 5 × operator force, gains × surfaces.

    The best response per surface (:func:`~compliant.simulate.impacts.best_per_surface`) has
    a shaded background; each panel is titled with its class.

    Parameters
    ----------
    study : ImpactStudy
    """
    import matplotlib.pyplot as plt

    gains = sorted({g for g, _ in study.outcomes})
    surfaces = list(dict.fromkeys(s for _, s in study.outcomes))
    fig, axes = plt.subplots(
        len(gains),
        len(surfaces),
        figsize=(4.2 * len(surfaces), 2.8 * len(gains)),
        squeeze=False,
        sharex=True,
    )
    for i, g in enumerate(gains):
        for j, s in enumerate(surfaces):
            ax = axes[i, j]
            o = study.outcomes[(g, s)]
            d = o.run.data
            t = d.time.values
            ax.plot(t, 5.0 * -d.operator_force.values[:, 2], lw=0.8, label="5 F_o (operator)")
            ax.plot(t, d.contact_force.values, lw=0.8, label="F_e (surface)")
            ax.set_ylim(-50.0, 300.0)
            if study.best.get(s) == g:
                ax.set_facecolor("0.9")
            ax.set_title(f"β_o/c_v = {g:g}, {s}: {o.classification}", fontsize=8)
            if j == 0:
                ax.set_ylabel("force (N)")
            if i == len(gains) - 1:
                ax.set_xlabel("time (s)")
    axes[0, 0].legend(fontsize=7, loc="upper right")
    fig.suptitle("Impact tests, operator force amplified 5 times (shaded: best per surface)")
    fig.tight_layout()
    return fig


def plot_pull_off(result: PullOff) -> Figure:
    """Fig. 2.16 analogue: a quick pull-off with and without joint friction.

    Parameters
    ----------
    result : PullOff
    """
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(7, 7), sharex=True)
    for run, label in (
        (result.with_friction, "with friction"),
        (result.without_friction, "without"),
    ):
        d = run.data
        t = d.time.values
        axes[0].plot(t, d.contact_force.values, label=label, lw=0.9)
        axes[1].plot(t, -d.operator_force.values[:, 2], label=label, lw=0.9)
        axes[2].plot(t, 1e3 * d.tool_height.values, label=label, lw=0.9)
    axes[0].set_ylabel("tool force F_e (N)")
    axes[1].set_ylabel("operator force (N, down +)")
    axes[2].set_ylabel("tool height (mm)")
    axes[2].set_xlabel("time (s)")
    for ax in axes:
        ax.axvline(result.pull_start, color="0.6", lw=0.6)
        ax.legend(fontsize=7)
    axes[0].set_xlim(result.pull_start - 0.2, result.pull_start + 0.5)
    fig.suptitle(
        f"Pull-off: lift-off delay {1e3 * result.stiction_time:.1f} ms, extra tool force "
        f"{result.extra_tool_force:.1f} N, operator force difference "
        f"{result.operator_force_difference:.1f} N",
        fontsize=9,
    )
    fig.tight_layout()
    return fig


def plot_cable_tension(scenario: CableTensionScenario) -> Figure:
    """Fig. 6-13 analogue: command, cable tension and position under impedance control.

    Parameters
    ----------
    scenario : CableTensionScenario
    """
    import matplotlib.pyplot as plt

    d = scenario.run.data
    t = d.time.values
    fig, axes = plt.subplots(3, 1, figsize=(7, 7), sharex=True)
    axes[0].plot(t, d.command.sel(axis="x").values / FOOT, lw=0.9)
    axes[0].set_ylabel("a: command X (ft)")
    axes[1].plot(t, d.tension.values / POUND_FORCE, lw=0.9)
    for r in scenario.regions:
        axes[1].hlines(r.expected / POUND_FORCE, *r.window, colors="k", linestyles=":", lw=1.0)
    axes[1].set_ylim(-5.0, 100.0)
    axes[1].set_ylabel("b: tension (lbf)")
    axes[2].plot(t, d.position.sel(axis="x").values / FOOT, lw=0.9)
    axes[2].axhline(d.attrs["cable_length_m"] / FOOT, color="0.6", lw=0.6)
    axes[2].set_ylabel("c: position X (ft)")
    axes[2].set_xlabel("time (s)")
    fig.suptitle("Vehicle under impedance control (dotted: K × command offset)", fontsize=9)
    fig.tight_layout()
    return fig


def plot_positioning(scenario: PositioningScenario) -> Figure:
    """Fig. 6-14 analogue: command and position under the positioning controller.

    Parameters
    ----------
    scenario : PositioningScenario
    """
    import matplotlib.pyplot as plt

    d = scenario.run.data
    t = d.time.values
    L = d.attrs["cable_length_m"]
    fig, axes = plt.subplots(4, 1, figsize=(7, 8.5), sharex=True)
    axes[0].plot(t, d.command.sel(axis="x").values / FOOT, lw=0.9)
    axes[0].set_ylabel("a: command X (ft)")
    axes[1].plot(t, d.position.sel(axis="x").values / FOOT, lw=0.9)
    axes[1].axhline(L / FOOT, color="0.6", lw=0.6)
    axes[1].set_ylabel("b: position X (ft)")
    axes[2].plot(t, d.position.sel(axis="y").values / INCH, lw=0.9)
    axes[2].set_ylabel("position Y (in)")
    axes[3].plot(t, d.tension.values / POUND_FORCE, lw=0.5)
    axes[3].set_ylabel("tension (lbf)")
    axes[3].set_xlabel("time (s)")
    c = scenario.sway_cycle
    fig.suptitle(
        f"Positioning controller on the cable: limit cycle, period {c.period:.2f} s, "
        f"sway amplitude {c.amplitude / INCH:.1f} in",
        fontsize=9,
    )
    fig.tight_layout()
    return fig


def plot_wall(scenario: WallScenario) -> Figure:
    """Fig. 6-16 analogue: periodic ramp command beyond the wall and the contact force.

    Parameters
    ----------
    scenario : WallScenario
    """
    import matplotlib.pyplot as plt

    d = scenario.run.data
    t = d.time.values
    fig, axes = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
    axes[0].plot(t, d.command.values / INCH, lw=0.9, label="command")
    axes[0].plot(t, d.position.values / INCH, lw=0.9, label="platform")
    axes[0].axhline(d.attrs["wall_m"] / INCH, color="0.6", lw=0.6)
    axes[0].set_ylabel("a: position (in)")
    axes[0].legend(fontsize=7)
    axes[1].plot(t, d.force.values / POUND_FORCE, lw=0.9, label="contact force")
    axes[1].plot(
        t, d.stiffness_force.values / POUND_FORCE, "--", lw=0.9, label="K (command − wall)"
    )
    axes[1].set_ylabel("b: force (lbf)")
    axes[1].set_xlabel("time (s)")
    axes[1].legend(fontsize=7)
    fig.tight_layout()
    return fig
