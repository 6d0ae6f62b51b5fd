"""Figures. The only package that imports matplotlib, and only when a function is called."""

from compliant.plotting.frequency import plot_matrix_magnitude, plot_singular_values
from compliant.plotting.results import (
    characteristic_locus,
    plot_margin_curve,
    plot_margin_map,
    plot_nyquist,
    plot_twoport_entries,
)

__all__ = [
    "characteristic_locus",
    "plot_margin_curve",
    "plot_margin_map",
    "plot_matrix_magnitude",
    "plot_nyquist",
    "plot_singular_values",
    "plot_twoport_entries",
]
