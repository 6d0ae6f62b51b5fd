"""Plots of analysis results: margin maps, κ(ω) with μ bounds, two-port entries, Nyquist.

Every function takes result objects or arrays (never a reproduction) and draws on a given
axes or a new figure; it returns the figure.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from compliant._frequency import det2
from compliant.errors import ShapeError

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from compliant.robust import RobustStabilityMargin

__all__ = [
    "characteristic_locus",
    "plot_margin_curve",
    "plot_margin_map",
    "plot_nyquist",
    "plot_twoport_entries",
]

_PORTS = ("o", "e")


def _figure_axes(ax: Axes | None) -> tuple[Figure, Axes]:
    if ax is not None:
        return ax.figure, ax
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    return fig, ax


def plot_margin_map(
    result: RobustStabilityMargin,
    x: ArrayLike,
    y: ArrayLike,
    *,
    x_label: str,
    y_label: str,
    ax: Axes | None = None,
) -> Figure:
    """Margin over a 2-D regulator grid, nominally unstable points drawn apart.

    Parameters
    ----------
    result : RobustStabilityMargin
        Margins of a grid of shape (len(y), len(x)) (rows: ``y``).
    x, y : array_like
        Grid coordinates (log-spaced parameters are drawn on log axes).
    x_label, y_label : str
        Axis labels with units.
    ax : Axes, optional

    Returns
    -------
    Figure
        Colour: the margin κ* (log scale); grey: nominally unstable (no margin);
        the black line is κ* = 1, the complementary-stability boundary (eq. 2.11).
    """
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    margin = np.asarray(result.margin, dtype=float)
    if margin.shape != (y.size, x.size):
        raise ShapeError(
            f"the result's batch shape {margin.shape} does not match (len(y), len(x)) = "
            f"({y.size}, {x.size})"
        )
    from matplotlib.colors import LogNorm

    fig, ax = _figure_axes(ax)
    stable = np.asarray(result.nominal_stable, dtype=bool) & np.isfinite(margin) & (margin > 0)
    shown = np.where(stable, margin, np.nan)
    finite = shown[np.isfinite(shown)]
    norm = LogNorm(vmin=finite.min(), vmax=finite.max()) if finite.size else None
    mesh = ax.pcolormesh(x, y, shown, shading="nearest", norm=norm, cmap="viridis")
    unstable = np.where(stable, np.nan, 1.0)
    if np.any(~stable):
        ax.pcolormesh(x, y, np.ma.masked_invalid(unstable), cmap="Greys", vmin=0, vmax=3,
                      shading="nearest")  # fmt: skip
    if finite.size and finite.min() < 1.0 < finite.max():
        ax.contour(x, y, np.where(stable, margin, 0.0), levels=[1.0], colors="black")
    for values, setter in ((x, ax.set_xscale), (y, ax.set_yscale)):
        if values.size > 2 and np.all(values > 0):
            ratios = values[1:] / values[:-1]
            if np.allclose(ratios, ratios[0], rtol=1e-6) and ratios[0] != 1.0:
                setter("log")
    ax.set_xlabel(x_label)
    ax.set_ylabel(y_label)
    cbar = fig.colorbar(mesh, ax=ax)
    cbar.set_label("robust-stability margin κ* (≥ 1: complementary stable)")
    ax.set_title("grey: nominally unstable; line: κ* = 1")
    return fig


#: What limits a capped margin (``capped_by``), in words for the figure.
_LIMITS = {
    "mass": "the mass cap (a mass of the scaled boxes reaches zero there)",
    "zero frequency": "a real closed-loop pole crossing s = 0",
    "infinite frequency": "closed-loop roots escaping through s = ∞",
}


def plot_margin_curve(
    result: RobustStabilityMargin,
    index: tuple[int, ...] = (),
    *,
    ax: Axes | None = None,
    curve: RobustStabilityMargin | None = None,
) -> Figure:
    """κ(ω) of one two-port with its margin, and the μ bounds when computed.

    Parameters
    ----------
    result : RobustStabilityMargin
    index : tuple of int
        Which two-port of a batch (``()`` for a single one).
    ax : Axes, optional
    curve : RobustStabilityMargin, optional
        κ(ω) to draw instead of ``result``'s own: the same two-port on a denser grid (e.g.
        around the critical frequency, where the certified search found the margin between
        the grid's points), for a single two-port.

    Returns
    -------
    Figure
        κ(ω) = smallest box scale with a zero at jω (exact) and 1/μ_upper, 1/μ_lower (μ
        method) on the analysed grid; the horizontal line is the margin. Where κ(ω) reaches
        the cap at every frequency (nothing to draw), the figure says so and what sets the cap.
    """
    fig, ax = _figure_axes(ax)
    source = curve if curve is not None else result
    w = np.asarray(source.omega)
    values = np.asarray(source.per_frequency)[index if curve is None else ()]
    finite = np.isfinite(values)
    ax.loglog(w, np.where(finite, values, np.nan), label=f"κ(ω) ({result.method})")
    if result.mu_upper is not None and result.mu_lower is not None:
        with np.errstate(divide="ignore"):
            ax.loglog(w, 1.0 / np.asarray(result.mu_upper)[index], "--", label="1/μ upper")
            ax.loglog(w, 1.0 / np.asarray(result.mu_lower)[index], ":", label="1/μ lower")
    margin = float(np.asarray(result.margin)[index])
    capped = str(np.asarray(result.capped_by)[index])
    reason = f" ({capped})" if capped else ""
    ax.axhline(margin, color="black", lw=0.8, label=f"margin {margin:.4g}{reason}")
    if not finite.any():
        ax.set_xlim(w[0], w[-1])
        ax.set_ylim(margin / 10.0, margin * 10.0)
        ax.text(
            0.5,
            0.75,
            f"κ(ω) is at least {margin:.4g} at every frequency analysed:\nthe margin is "
            f"limited by {_LIMITS.get(capped, capped or 'the cap')},\nnot by a destabilizing pair",
            transform=ax.transAxes,
            ha="center",
            fontsize="small",
        )
    critical = float(np.asarray(result.critical_frequency)[index])
    if np.isfinite(critical) and critical > 0:
        ax.axvline(critical, color="grey", lw=0.8, ls="--", label=f"ω* = {critical:.4g} rad/s")
    shown = values[finite]
    if shown.size and shown.max() < 10.0 * min(shown.min(), margin):
        # A narrow range of κ reads better on a linear axis (no crowded "9 × 10⁻¹" labels).
        ax.set_yscale("linear")
    ax.set_xlabel("ω (rad/s)")
    ax.set_ylabel("box scale κ")
    ax.legend(fontsize="small")
    return fig


def plot_twoport_entries(omega: ArrayLike, Y: ArrayLike) -> Figure:
    """Magnitude and phase of the four entries of a 2×2 two-port.

    Parameters
    ----------
    omega : array_like, shape (n_omega,)
        Frequencies (rad/s).
    Y : array_like, shape (n_omega, 2, 2)
        [[Y_oo, Y_oe], [Y_eo, Y_ee]] (m/(N·s)).

    Returns
    -------
    Figure
        Top: |Y_ij| (log-log); bottom: phase (degrees).
    """
    import matplotlib.pyplot as plt

    w = np.asarray(omega, dtype=float)
    Y = np.asarray(Y)
    if Y.shape != (w.size, 2, 2):
        raise ShapeError(f"Y must have shape ({w.size}, 2, 2), got {Y.shape}")
    fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(6.4, 6.0))
    for i in range(2):
        for j in range(2):
            label = f"Y_{_PORTS[i]}{_PORTS[j]}"
            top.loglog(w, np.abs(Y[:, i, j]), label=label)
            bottom.semilogx(w, np.degrees(np.unwrap(np.angle(Y[:, i, j]))), label=label)
    top.set_ylabel("|Y| (m/(N·s))")
    bottom.set_ylabel("phase (°)")
    bottom.set_xlabel("ω (rad/s)")
    top.legend(fontsize="small")
    return fig


def characteristic_locus(
    omega: ArrayLike,
    Y: ArrayLike,
    operator: tuple[float, float, float],
    environment: tuple[float, float, float],
) -> NDArray:
    """det(I + Y diag(Z_o, Z_e)) at jω for one operator and one environment (eq. 2.11).

    Parameters
    ----------
    omega : array_like, shape (n_omega,)
        Positive frequencies (rad/s).
    Y : array_like, shape (n_omega, 2, 2)
    operator, environment : tuple of float
        (m, c, k) of Z = m s + c + k/s.

    Returns
    -------
    ndarray, shape (n_omega,), complex
    """
    w = np.asarray(omega, dtype=float)
    Y = np.asarray(Y)
    if Y.shape != (w.size, 2, 2):
        raise ShapeError(f"Y must have shape ({w.size}, 2, 2), got {Y.shape}")
    s = 1j * w
    z_o, z_e = (m * s + c + k / s for m, c, k in (operator, environment))
    det_y = det2(Y)
    return 1.0 + Y[:, 0, 0] * z_o + Y[:, 1, 1] * z_e + det_y * z_o * z_e


def plot_nyquist(
    omega: ArrayLike,
    Y: ArrayLike,
    operator: tuple[float, float, float],
    environment: tuple[float, float, float],
    *,
    ax: Axes | None = None,
) -> Figure:
    """Nyquist curve of det(I + Y diag(Z_o, Z_e)) for chosen impedances.

    The curve for ω > 0 and its mirror image for ω < 0; with a stable two-port, the coupled
    loop is stable when the closed curve does not encircle the origin (net, after the
    contributions of the impedances' pole at s = 0).

    Parameters
    ----------
    omega, Y, operator, environment
        As for :func:`characteristic_locus`.
    ax : Axes, optional

    Returns
    -------
    Figure
    """
    f = characteristic_locus(omega, Y, operator, environment)
    fig, ax = _figure_axes(ax)
    ax.plot(f.real, f.imag, label="ω > 0")
    ax.plot(f.real, -f.imag, ls="--", label="ω < 0")
    ax.plot([0.0], [0.0], "r+", markersize=12, label="origin")
    ax.set_xscale("symlog", linthresh=1.0)
    ax.set_yscale("symlog", linthresh=1.0)
    ax.set_xlabel("Re det(I + Y Z)")
    ax.set_ylabel("Im det(I + Y Z)")
    (mo, co, ko), (me, ce, ke) = operator, environment
    ax.set_title(f"Z_o: m={mo:g}, c={co:g}, k={ko:g}; Z_e: m={me:g}, c={ce:g}, k={ke:g}")
    ax.legend(fontsize="small")
    return fig
