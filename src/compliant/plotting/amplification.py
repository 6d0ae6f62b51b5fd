"""Figures of the seed-000 two-port study (robot pose, Y entries, Z-width, cost maps)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from compliant.plotting.frequency import save_figure
from compliant.twoport import transmitted_impedance_max, transmitted_impedance_min

if TYPE_CHECKING:
    from compliant.reproduce.amplification import AmplificationStudy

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


def _cost_map(
    costs: NDArray, gains: NDArray, time_constants: NDArray, title: str, path: Path
) -> Path:
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm

    fig, ax = plt.subplots(figsize=(6.5, 4.8))
    mesh = ax.pcolormesh(
        gains,
        time_constants,
        costs.T,
        shading="auto",
        norm=LogNorm(vmin=costs.min(), vmax=costs.max()),
    )
    i, j = np.unravel_index(np.argmin(costs), costs.shape)
    ax.plot(gains[i], time_constants[j], "r.", markersize=12, label="minimum")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("β_o/c_v (m/(N·s))")
    ax.set_ylabel("m_v/c_v (s)")
    ax.set_title(title)
    ax.legend(fontsize=8)
    fig.colorbar(mesh, ax=ax)
    return save_figure(fig, path)


def _margin_map(
    study: AmplificationStudy, gains: NDArray, time_constants: NDArray, path: Path
) -> Path:
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap

    margin = np.asarray(study.margins.margin, dtype=float)
    shown = np.ma.masked_where(margin < 1.0, margin)
    fig, ax = plt.subplots(figsize=(6.5, 4.8))
    ax.pcolormesh(
        gains,
        time_constants,
        np.ones_like(margin).T,
        shading="auto",
        cmap=ListedColormap(["white"]),
    )
    mesh = ax.pcolormesh(
        gains, time_constants, shown.T, shading="auto", vmin=1.0, vmax=float(np.nanmax(margin))
    )
    ax.contour(gains, time_constants, margin.T, levels=[1.0], colors="k", linewidths=1)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("β_o/c_v (m/(N·s))")
    ax.set_ylabel("m_v/c_v (s)")
    ax.set_title("Robust stability margin, z (Fig. 2.7 analogue; white: < 1)")
    fig.colorbar(mesh, ax=ax, label="margin (–)")
    return save_figure(fig, path)


def _mu_curve(study: AmplificationStudy, path: Path) -> Path:
    import matplotlib.pyplot as plt

    mu, ex = study.mu_example, study.exact_example
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    w = mu.omega
    ax.semilogx(w, mu.mu_upper, label="μ upper bound (ab13md)")
    ax.semilogx(w, mu.mu_lower, linestyle="--", label="μ lower bound (destabilizing Δ)")
    with np.errstate(divide="ignore"):
        ax.semilogx(ex.omega, 1.0 / ex.per_frequency, "k.", markersize=4, label="exact 1/κ(ω)")
    ax.axhline(1.0, color="0.5", linewidth=0.8)
    ax.set_xlabel("ω (rad/s)")
    ax.set_ylabel("μ (–)")
    ax.set_title("Per-frequency μ bounds and the exact curve, z axis")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return save_figure(fig, path)


def amplification_figures(
    study: AmplificationStudy,
    trajectory: NDArray,
    gains: NDArray,
    time_constants: NDArray,
    out: Path,
) -> list[Path]:
    """Draw the seed-000 two-port figures into ``out`` as PNG files."""
    import matplotlib

    matplotlib.use("Agg")
    c = study.costs
    return [
        _pose(study, trajectory, out / "robot_pose.png"),
        _entries(study, out / "twoport_entries.png"),
        _z_width(study, out / "transmitted_impedance.png"),
        _cost_map(
            c["C_beta"],
            gains,
            time_constants,
            "Amplification cost C_β, z (Fig. 2.8 analogue)",
            out / "cost_amplification.png",
        ),
        _cost_map(
            c["C_T"],
            gains,
            time_constants,
            "Transparency cost C_T, z (Fig. 2.9 analogue)",
            out / "cost_transparency.png",
        ),
        _cost_map(
            c["C_I"],
            gains,
            time_constants,
            "ITAE cost C_I, z (Fig. 2.10 analogue)",
            out / "cost_itae.png",
        ),
        _margin_map(study, gains, time_constants, out / "stability_margin.png"),
        _mu_curve(study, out / "mu_bounds.png"),
    ]
