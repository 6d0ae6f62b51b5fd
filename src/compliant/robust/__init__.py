"""Exact and μ-based robust (complementary) stability margins (seed 000, §2.4, app. 2.9.2)."""

from compliant.robust.classical import ClassicalTests, classical_tests
from compliant.robust.exact import Rectangle, zero_in_rectangles, zero_witness
from compliant.robust.margin import (
    complementary_stability,
    destabilizing_grid_frequency,
    robust_stability_margin,
)
from compliant.robust.nominal import nominal_stability
from compliant.robust.result import CappedBy, RobustStabilityMargin, Verdict, margin_verdict

__all__ = [
    "CappedBy",
    "ClassicalTests",
    "Rectangle",
    "RobustStabilityMargin",
    "Verdict",
    "classical_tests",
    "complementary_stability",
    "destabilizing_grid_frequency",
    "margin_verdict",
    "nominal_stability",
    "robust_stability_margin",
    "zero_in_rectangles",
    "zero_witness",
]
