"""Figures of seed 001's chapters 6 and 7 (Figs. 6-2 … 6-7, 6-9 … 6-11, 7-6).

They draw what the reproduction computed (its designs and observers); nothing is designed here.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from compliant.plotting.frequency import plot_matrix_magnitude, plot_singular_values, save_figure

if TYPE_CHECKING:
    from compliant.design.impedance_design import ImpedanceDesign
    from compliant.reproduce.kazerooni import KazerooniReproduction

#: Compliance units of the seed's examples.
COMPLIANCE = "ft/lbf"


def _targets(
    designs: list[ImpedanceDesign], titles: list[str], w: NDArray, title: str, path: Path
) -> Path:
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(designs), figsize=(5.5 * len(designs), 4.2), squeeze=False)
    for ax, d, t in zip(axes[0], designs, titles, strict=True):
        plot_matrix_magnitude(
            w, d.target.frequency_response(w), ax=ax, label="G_t ", units=COMPLIANCE
        )
        ax.set_title(t)
        ax.legend(fontsize=8)
    fig.suptitle(title)
    return save_figure(fig, path)


def _closed_loop_and_robustness(
    design: ImpedanceDesign, w: NDArray, title: str, path: Path, bound: NDArray | None
) -> Path:
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
    plot_matrix_magnitude(
        w, design.compliance_response(w), ax=a, label="Jc G_cl ", units=COMPLIANCE
    )
    a.set_prop_cycle(None)
    plot_matrix_magnitude(
        w, design.target.frequency_response(w), ax=a, label="G_t ", linestyle=":", units=COMPLIANCE
    )
    a.set_title("a: closed-loop compliance Jc G_cl(jω) (dotted: target)")
    a.legend(fontsize=7, ncol=2)
    plot_singular_values(w, design.robustness_singular_values(w), ax=b, label="G_o", bound=bound)
    b.set_title("b: σ of G_o(jω) = I + [G(jωI − A)⁻¹B]⁻¹")
    b.legend(fontsize=8)
    fig.suptitle(title)
    return save_figure(fig, path)


def _figure_6_3(rep: KazerooniReproduction, w: NDArray, e: NDArray, path: Path) -> Path:
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for alpha, key in ((5.0, "6.1 case 1"), (10.0, "6.1 case 1, α = 10")):
        d = rep.designs[key]
        plot_singular_values(w, d.robustness_singular_values(w), ax=ax, label=f"α = {alpha:g}")
    ax.loglog(w, e, color="k", linestyle=":", label="e(ω)")
    ax.set_title("Fig. 6-3: σ_max, σ_min of G_o(jω), Example 6.1 case 1")
    ax.legend(fontsize=8)
    return save_figure(fig, path)


def _figure_7_6(rep: KazerooniReproduction, w: NDArray, path: Path) -> Path:
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    target = None
    for (m3, m4), obs in rep.observers.items():
        recovered, target = obs.loop_singular_values(w)
        (line,) = ax.loglog(w, recovered[:, 0], label=f"K G_p, μ₃,₄ = {m3:g}, {m4:g}")
        ax.loglog(w, recovered[:, -1], color=line.get_color(), linestyle="--")
    ax.loglog(w, target[:, 0], color="k", linewidth=2, label="G(sI − A)⁻¹B")
    ax.loglog(w, target[:, -1], color="k", linewidth=2, linestyle="--")
    ax.set_xlabel("ω (rad/s)")
    ax.set_ylabel("singular value (–)")
    ax.set_title("Fig. 7-6: σ_max (solid), σ_min (dashed) of K(jω)G_p(jω)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return save_figure(fig, path)


def kazerooni_figures(
    rep: KazerooniReproduction, out: Path, omega: NDArray, bound: Callable[[NDArray], NDArray]
) -> list[Path]:
    """Draw the reproduced figures of seed 001 into ``out`` as PNG files."""
    import matplotlib

    matplotlib.use("Agg")
    w = omega[(omega >= 1e-1) & (omega <= 1e4)]
    e = bound(w)
    d = rep.designs
    paths = [
        _targets(
            [d["6.1 case 1"], d["6.1 case 2"]],
            ["a: case 1", "b: case 2"],
            w,
            "Fig. 6-2: target dynamics G_t(jω), Example 6.1",
            out / "fig_6_2.png",
        ),
        _figure_6_3(rep, w, e, out / "fig_6_3.png"),
        _closed_loop_and_robustness(
            d["6.1 case 1"], w, "Fig. 6-4: Example 6.1 case 1, α = 5", out / "fig_6_4.png", e
        ),
        _closed_loop_and_robustness(
            d["6.1 case 2"].without_feedforward(),
            w,
            "Fig. 6-5: Example 6.1 case 2, α = 100, G_d = 0",
            out / "fig_6_5.png",
            e,
        ),
        _closed_loop_and_robustness(
            d["6.1 case 3"],
            w,
            "Fig. 6-6: Example 6.1 case 3, fast actuators",
            out / "fig_6_6.png",
            e,
        ),
        _closed_loop_and_robustness(
            d["6.1 case 4"],
            w,
            "Fig. 6-7: Example 6.1 case 4, fast actuators, J of (5.41)",
            out / "fig_6_7.png",
            e,
        ),
        _targets(
            [d["6.2 case 1"], d["6.2 case 2"]],
            ["a: case 1", "b: case 2"],
            w,
            "Fig. 6-9: target dynamics G_t(jω), Example 6.2",
            out / "fig_6_9.png",
        ),
        _closed_loop_and_robustness(
            d["6.2 case 1"], w, "Fig. 6-10: Example 6.2 case 1, α = 3", out / "fig_6_10.png", None
        ),
        _closed_loop_and_robustness(
            d["6.2 case 2"], w, "Fig. 6-11: Example 6.2 case 2, α = 3", out / "fig_6_11.png", None
        ),
        _figure_7_6(rep, np.logspace(-2, 3, 400), out / "fig_7_6.png"),
    ]
    return paths
