"""Figures of the seed-000 two-port study (pose, Y entries, Z-width, cost, margin and μ maps)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from compliant.plotting.frequency import save_figure
from compliant.reproduce.amplification import (
    COST_UNITS,
    MU_OMEGA,
    margin_classes,
    verified_complementary_stable,
)
from compliant.reproduce.classical import REGIONS
from compliant.twoport import transmitted_impedance_max, transmitted_impedance_min
from compliant.uncertainty import UncertainImpedance

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from compliant.reproduce.amplification import AmplificationStudy, CostMinimum

_ENTRIES = (("Y_oo", 0, 0), ("Y_oe", 0, 1), ("Y_eo", 1, 0), ("Y_ee", 1, 1))


def _pose(study: AmplificationStudy, trajectory: NDArray, path: Path) -> Path:
    import matplotlib.pyplot as plt

    robot = study.robot
    fig = plt.figure(figsize=(6, 6))
    ax = fig.add_subplot(projection="3d")
    p = robot.joint_positions(study.q)
    ax.plot(
        p[:, 0], p[:, 1], p[:, 2], "o-", color="0.3", linewidth=3, label="links (joint origins)"
    )
    for frame, marker, label in (
        (robot.frames.operator, "s", "operator sensor"),
        (robot.frames.end_effector, "^", "end-effector sensor"),
        (robot.frames.wrist_center, "x", "wrist centre"),
    ):
        x = robot.frame_position(study.q, frame)
        ax.scatter(*x, marker=marker, s=60, label=label)
    ee = np.array([robot.frame_position(q, robot.frames.end_effector) for q in trajectory])
    ax.plot(ee[:, 0], ee[:, 1], ee[:, 2], ".", color="C3", label="Fig. 2.13 path (20 poses)")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.set_box_aspect((1, 1, 1))
    lim = 0.6
    ax.set_xlim(-0.2, 2 * lim - 0.2)
    ax.set_ylim(-lim, lim)
    ax.set_zlim(0, 2 * lim)
    ax.set_title("KUKA LWR 4+ in pose fig_2_13")
    ax.legend(fontsize=7, loc="upper left")
    return save_figure(fig, path)


def _entries(study: AmplificationStudy, path: Path) -> Path:
    import matplotlib.pyplot as plt

    w = study.omega
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2), sharey=True)
    for ax, axis in zip(axes, ("x", "y", "z"), strict=True):
        Y = study.responses[axis]
        Ys = study.sampled_responses[axis]
        for k, (name, i, j) in enumerate(_ENTRIES):
            ax.loglog(w, np.abs(Y[:, i, j]), color=f"C{k}", label=f"|{name}|")
            ax.loglog(w, np.abs(Ys[:, i, j]), color=f"C{k}", linestyle=":")
        ax.set_title(f"{axis} axis (dotted: 1 kHz outer loop)")
        ax.set_xlabel("ω (rad/s)")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("magnitude (m/(N·s))")
    axes[0].legend(fontsize=8)
    fig.suptitle("Per-axis two-port entries, admittance β_o/c_v = 0.017, m_v/c_v = 0.005 s")
    return save_figure(fig, path)


def _z_width(study: AmplificationStudy, path: Path) -> Path:
    import matplotlib.pyplot as plt

    w = study.omega
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for k, axis in enumerate(("x", "y", "z")):
        Y = study.responses[axis]
        ax.loglog(w, np.abs(transmitted_impedance_min(Y)), color=f"C{k}", label=f"|Z_t,min| {axis}")
        ax.loglog(
            w,
            np.abs(transmitted_impedance_max(Y)),
            color=f"C{k}",
            linestyle="--",
            label=f"|Z_t,max| {axis}",
        )
    ax.set_xlabel("ω (rad/s)")
    ax.set_ylabel("impedance (N·s/m)")
    ax.set_title("Transmitted impedance range (eqs. 2.19–2.20)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return save_figure(fig, path)


def _not_stable_overlay(
    ax: Axes, gains: NDArray, time_constants: NDArray, admissible: NDArray
) -> None:
    """Hatch the grid points that are not complementary stable."""
    from matplotlib.colors import ListedColormap

    excluded = np.ma.masked_where(admissible, np.ones(admissible.shape))
    ax.pcolor(
        gains,
        time_constants,
        excluded.T,
        shading="auto",
        cmap=ListedColormap(["none"]),
        hatch="//",
        edgecolor="0.35",
        linewidth=0.0,
    )


def _cost_map(
    costs: NDArray,
    gains: NDArray,
    time_constants: NDArray,
    minimum: CostMinimum,
    admissible: NDArray,
    quantity: tuple[str, str],
    title: str,
    path: Path,
) -> Path:
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm
    from matplotlib.patches import Patch

    fig, ax = plt.subplots(figsize=(6.8, 4.8))
    positive = costs[costs > 0]
    mesh = ax.pcolormesh(
        gains,
        time_constants,
        costs.T,
        shading="auto",
        norm=LogNorm(vmin=positive.min(), vmax=positive.max()),
    )
    _not_stable_overlay(ax, gains, time_constants, admissible)
    i, j = minimum.index
    (dot,) = ax.plot(
        gains[i],
        time_constants[j],
        "r.",
        markersize=12,
        label="minimum over the complementary-stable points",
    )
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("β_o/c_v (m/(N·s))")
    ax.set_ylabel("m_v/c_v (s)")
    ax.set_title(title)
    hatch = Patch(facecolor="none", edgecolor="0.35", hatch="//", label="not complementary stable")
    ax.legend(handles=[dot, hatch], fontsize=8, loc="lower left")
    name, unit = quantity
    fig.colorbar(mesh, ax=ax, label=f"{name} ({unit})")
    return save_figure(fig, path)


def _margin_map(
    study: AmplificationStudy, gains: NDArray, time_constants: NDArray, path: Path
) -> Path:
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    m = study.margins
    margin = np.asarray(m.margin, dtype=float)
    classes = margin_classes(m)
    cap = float(np.max(margin[classes == 4])) if np.any(classes == 4) else float("nan")
    colours = ("0.25", "#fdae6b", "#e7298a", "#9ecae1", "#2171b5")
    labels = (
        "nominally unstable",
        "nominally stable, κ* < 1 (colour bar)",
        "undecided: κ* ≥ 1, certified lower bound < 1",
        "complementary stable, 1 ≤ κ* < cap",
        f"κ* ≥ {cap:.3g}: at least {cap:.3g}, limited by the human mass range",
    )
    fig, ax = plt.subplots(figsize=(7.4, 5.0))
    ax.pcolormesh(
        gains,
        time_constants,
        np.ma.masked_where(classes == 1, classes).T,
        shading="auto",
        cmap=ListedColormap(list(colours)),
        vmin=-0.5,
        vmax=len(colours) - 0.5,
    )
    below = np.ma.masked_where(classes != 1, margin)
    mesh = ax.pcolormesh(
        gains, time_constants, below.T, shading="auto", cmap="Oranges_r", vmin=0.0, vmax=1.0
    )
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("β_o/c_v (m/(N·s))")
    ax.set_ylabel("m_v/c_v (s)")
    ax.set_title("Certified robust stability margin κ*, z (Fig. 2.7 analogue)")
    handles = [
        Patch(color=c, label=f"{label} ({np.sum(classes == k)})")
        for k, (c, label) in enumerate(zip(colours, labels, strict=True))
    ]
    ax.legend(handles=handles, fontsize=6.5, loc="lower left", framealpha=0.9)
    fig.colorbar(mesh, ax=ax, label="margin κ* (–), nominally stable points with κ* < 1")
    return save_figure(fig, path)


def _classical_map(
    study: AmplificationStudy, gains: NDArray, time_constants: NDArray, path: Path
) -> Path:
    """The regions of the classical tests and of the certified margin on the map (§2.1)."""
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    comparison = study.classical
    regions = comparison.regions
    colours = ("#08519c", "#3182bd", "#9ecae1", "#c7e9c0", "0.8")
    fig, ax = plt.subplots(figsize=(7.4, 5.0))
    ax.pcolormesh(
        gains,
        time_constants,
        regions.T,
        shading="auto",
        cmap=ListedColormap(list(colours)),
        vmin=-0.5,
        vmax=len(colours) - 0.5,
    )
    bad = [c["index"] for c in comparison.contradictions]
    if bad:
        i, j = np.array(bad).T
        ax.plot(gains[i], time_constants[j], "rx", ms=5, label="classical test accepts, κ* < 1")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("β_o/c_v (m/(N·s))")
    ax.set_ylabel("m_v/c_v (s)")
    lo, hi = comparison.band
    ax.set_title(
        f"Classical tests (on [{lo:.3g}, {hi:.3g}] rad/s) and the certified margin, z", fontsize=10
    )
    handles = [
        Patch(color=c, label=f"{label} ({np.sum(regions == k)})")
        for k, (c, label) in enumerate(zip(colours, REGIONS, strict=True))
    ]
    ax.legend(handles=handles, fontsize=7, loc="lower left", framealpha=0.9)
    return save_figure(fig, path)


def _mu_curve(study: AmplificationStudy, path: Path) -> Path:
    import matplotlib.pyplot as plt

    mu, ex = study.mu_example, study.exact_example
    fig, ax = plt.subplots(figsize=(7.0, 4.6))
    w = mu.omega
    ax.loglog(w, mu.mu_upper, label="μ upper bound (ab13md)")
    ax.loglog(w, mu.mu_lower, linestyle="--", label="μ lower bound")
    with np.errstate(divide="ignore"):
        ax.loglog(
            ex.omega, 1.0 / ex.per_frequency, "k.", markersize=4, label="exact 1/κ(ω) (reported)"
        )
    ax.axhline(1.0, color="0.5", linewidth=0.8)
    ax.axhline(
        1.0 / ex.margin,
        color="C3",
        linewidth=0.8,
        linestyle=":",
        label=f"1/(certified margin {ex.margin:.4f}) at ω* = {ex.critical_frequency:.1f} rad/s",
    )
    ax.axvline(ex.critical_frequency, color="C3", linewidth=0.8, linestyle=":")
    cap = min(
        UncertainImpedance.human().mass_limit, UncertainImpedance.stiff_environment().mass_limit
    )
    ax.axhline(
        1.0 / cap, color="0.3", linewidth=0.8, linestyle="-.", label="1/cap (no dot: κ(ω) ≥ cap)"
    )
    ax.axvspan(MU_OMEGA[0], MU_OMEGA[-1], color="0.9", zorder=0, label="seed-style 60-point band")
    ax.set_xlabel("ω (rad/s)")
    ax.set_ylabel("μ (–)")
    ax.set_title(
        "μ bounds and the exact curve, z axis\n"
        f"grid: {w.size} frequencies in [{w[0]:g}, {w[-1]:g}] rad/s (both methods)"
    )
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    return save_figure(fig, path)


def amplification_figures(
    study: AmplificationStudy,
    trajectory: NDArray,
    gains: NDArray,
    time_constants: NDArray,
    out: Path,
) -> list[Path]:
    """Draw the seed-000 two-port figures into ``out`` as PNG files.

    Parameters
    ----------
    study : AmplificationStudy
        Results of :func:`compliant.reproduce.amplification.amplification_study`.
    trajectory : ndarray, shape (n_poses, 7)
        Joint configurations of the Fig. 2.13 path (rad).
    gains, time_constants : ndarray
        The grid of the cost and margin maps: β_o/c_v (m/(N·s)) and m_v/c_v (s).
    out : Path
        Existing output directory.

    Returns
    -------
    list of Path
        The files written.
    """
    import matplotlib

    matplotlib.use("Agg")
    admissible = verified_complementary_stable(study.margins)
    maps = (
        ("C_beta", "Amplification cost C_β, z (Fig. 2.8 analogue)", "cost_amplification.png"),
        ("C_T", "Transparency cost C_T, z (Fig. 2.9 analogue)", "cost_transparency.png"),
        ("C_I", "ITAE cost C_I, z (Fig. 2.10 analogue)", "cost_itae.png"),
    )
    return [
        _pose(study, trajectory, out / "robot_pose.png"),
        _entries(study, out / "twoport_entries.png"),
        _z_width(study, out / "transmitted_impedance.png"),
        *(
            _cost_map(
                study.costs[name],
                gains,
                time_constants,
                study.cost_minima[name],
                admissible,
                COST_UNITS[name],
                title,
                out / file,
            )
            for name, title, file in maps
        ),
        _margin_map(study, gains, time_constants, out / "stability_margin.png"),
        _classical_map(study, gains, time_constants, out / "classical_tests.png"),
        _mu_curve(study, out / "mu_bounds.png"),
    ]
