"""Frequency-response plots: matrix entries and singular values against ω."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

if TYPE_CHECKING:
    from pathlib import Path

    from matplotlib.axes import Axes
    from matplotlib.figure import Figure


def save_figure(fig: Figure, path: Path) -> Path:
    """Lay out ``fig``, write it to ``path`` as a 120-dpi image, close it, return ``path``."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def _axes(ax: Axes | None) -> Axes:
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    return plt.figure().add_subplot()


def plot_matrix_magnitude(
    omega: ArrayLike,
    response: ArrayLike,
    *,
    ax: Axes | None = None,
    label: str = "",
    linestyle: str = "-",
    units: str = "",
    **kwargs: Any,
) -> Axes:
    """Plot |H_ij(jω)| of every entry on log-log axes.

    Parameters
    ----------
    omega : array_like, shape (n_omega,)
        Frequencies (rad/s).
    response : array_like, shape (n_omega, p, m)
        Frequency response.
    ax : matplotlib Axes, optional
        Axes to draw on; a new figure if omitted.
    label : str
        Prefix of the legend entries, followed by the entry's "(i,j)" (1-based, as the seed).
    linestyle : str
        Line style of every entry.
    units : str
        Units of the magnitude, for the y-axis label.
    **kwargs
        Passed to ``Axes.loglog``.
    """
    ax = _axes(ax)
    w = np.asarray(omega)
    H = np.asarray(response)
    for i in range(H.shape[1]):
        for j in range(H.shape[2]):
            mag = np.abs(H[:, i, j])
            if np.all(mag == 0):
                continue
            ax.loglog(w, mag, linestyle=linestyle, label=f"{label}({i + 1},{j + 1})", **kwargs)
    ax.set_xlabel("ω (rad/s)")
    ax.set_ylabel(f"magnitude ({units})" if units else "magnitude")
    ax.grid(True, which="both", alpha=0.3)
    return ax


def plot_singular_values(
    omega: ArrayLike,
    singular_values: ArrayLike,
    *,
    ax: Axes | None = None,
    label: str = "",
    bound: ArrayLike | None = None,
    **kwargs: Any,
) -> Axes:
    """Plot σ_max and σ_min against ω, with an optional bound e(ω) to stay above.

    Parameters
    ----------
    omega : array_like, shape (n_omega,)
        Frequencies (rad/s).
    singular_values : array_like, shape (n_omega, m)
        Singular values, largest first.
    ax : matplotlib Axes, optional
    label : str
        Legend prefix.
    bound : array_like, shape (n_omega,), optional
        Uncertainty bound e(ω), drawn dashed in black.
    **kwargs
        Passed to ``Axes.loglog``.
    """
    ax = _axes(ax)
    w = np.asarray(omega)
    sv = np.asarray(singular_values)
    (line,) = ax.loglog(w, sv[:, 0], label=f"{label} σ_max", **kwargs)
    ax.loglog(w, sv[:, -1], linestyle="--", color=line.get_color(), label=f"{label} σ_min")
    if bound is not None:
        ax.loglog(w, np.asarray(bound), color="k", linestyle=":", label="e(ω)")
    ax.set_xlabel("ω (rad/s)")
    ax.set_ylabel("singular value (–)")
    ax.grid(True, which="both", alpha=0.3)
    return ax
