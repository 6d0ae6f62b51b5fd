"""Typed exceptions raised by :mod:`compliant`.

Every error raised on bad input is a subclass of :class:`ValueError`, so callers that
only care about "the input was wrong" can catch ``ValueError``; callers that want to
react to a specific problem catch the specific class.
"""

from __future__ import annotations

__all__ = [
    "CompliantError",
    "ConfigurationError",
    "DefectiveImpedanceError",
    "DependentEigenvectorsError",
    "FrameNotFoundError",
    "GridLimitedWarning",
    "ImproperRegulatorError",
    "NonFiniteError",
    "ParameterError",
    "PoleCollisionError",
    "RecoveryNotGuaranteedWarning",
    "ShapeError",
    "SingularEigenvectorMatrixError",
    "SingularMatrixError",
    "UncontrollableError",
    "UnobservableError",
    "UnstableNominalLoopError",
    "UnsupportedModelError",
]


class CompliantError(ValueError):
    """Base class of every input error raised by :mod:`compliant`."""


class ShapeError(CompliantError):
    """An array has the wrong number of dimensions, is not square, or does not match."""


class NonFiniteError(CompliantError):
    """An array contains NaN or infinite entries."""


class SingularMatrixError(CompliantError):
    """A matrix that must be invertible (J, K, M, Jc, Ts, ...) is singular."""


class DefectiveImpedanceError(CompliantError):
    """A target impedance has no complete set of eigenvectors (seed 001, app. B)."""


class PoleCollisionError(CompliantError):
    """An assigned closed-loop pole coincides with a pole it must differ from.

    Raised when an actuator pole equals a target eigenvalue or an open-loop eigenvalue
    of the plant (seed 001, eq. 5.24 needs ``M s_i^2 + GR`` invertible).
    """


class SingularEigenvectorMatrixError(CompliantError):
    """The closed-loop eigenvector matrix U of eq. 5.26 is singular."""


class UncontrollableError(CompliantError):
    """The pair (A, B) is not controllable."""


class UnobservableError(CompliantError):
    """The pair (A, C) is not observable."""


class DependentEigenvectorsError(CompliantError):
    """The observer's left eigenvectors are linearly dependent (seed 001, eq. 7.45)."""


class RecoveryNotGuaranteedWarning(UserWarning):
    """The plant is non-minimum phase: loop transfer recovery is not guaranteed (seed 001, §7.4)."""


class ParameterError(CompliantError):
    """A physical or controller parameter is out of its admissible range (e.g. K ≤ 0)."""


class FrameNotFoundError(CompliantError):
    """A frame named for an interaction port does not exist in the robot model."""


class ConfigurationError(CompliantError):
    """A joint configuration has the wrong size, is not finite or lies outside the limits."""


class ImproperRegulatorError(CompliantError):
    """Regulator parameters make the structure improper (more zeros than poles) or undefined."""


class UnstableNominalLoopError(CompliantError):
    """The nominal coupled loop is unstable, so no robust-stability margin exists."""


class UnsupportedModelError(CompliantError):
    """A model is of a kind an analysis cannot decide on (e.g. a pure delay where a rational
    model is needed for a certified frequency search)."""


class GridLimitedWarning(UserWarning):
    """A verdict holds only on the frequencies sampled: the input could not be searched
    between or beyond them (a pure frequency response, or a model the certified search
    cannot bound)."""
