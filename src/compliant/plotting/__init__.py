"""Figures. The only package that imports matplotlib, and only when a function is called."""

from compliant.plotting.frequency import plot_matrix_magnitude, plot_singular_values

__all__ = ["plot_matrix_magnitude", "plot_singular_values"]
