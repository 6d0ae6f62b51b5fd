"""Typed exceptions raised by :mod:`compliant`.

Every error raised on bad input is a subclass of :class:`ValueError`, so callers that
only care about "the input was wrong" can catch ``ValueError``; callers that want to
react to a specific problem catch the specific class.
"""

from __future__ import annotations

__all__ = [
    "CompliantError",
    "ConfigurationError",
    "CorruptUnitError",
    "DefectiveImpedanceError",
    "DependentEigenvectorsError",
    "EigenvalueAssignmentError",
    "FrameNotFoundError",
    "GridLimitedWarning",
    "ImproperRegulatorError",
    "InputTypeError",
    "NoSetPointError",
    "NonFiniteError",
    "NotPositiveDefiniteError",
    "ParameterError",
    "PoleCollisionError",
    "RecoveryNotGuaranteedWarning",
    "ReportInputError",
    "ScheduleError",
    "ShapeError",
    "SimulationError",
    "SingularConfigurationWarning",
    "SingularEigenvectorMatrixError",
    "SingularMatrixError",
    "StudyIncompleteError",
    "StudySpecError",
    "StudyStoreError",
    "URDFNotFoundError",
    "URDFParseError",
    "UncontrollableError",
    "UnknownPoseError",
    "UnobservableError",
    "UnreachableTargetError",
    "UnstableModelError",
    "UnstableNominalLoopError",
    "UnstableTargetError",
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


class NotPositiveDefiniteError(ParameterError):
    """A matrix that must be symmetric positive definite is not.

    Raised for an inertia matrix (M of seed 001, eq. 4.11; J of eq. 2.2 where app. B needs
    it) that is not symmetric within the stated relative tolerance or has an eigenvalue
    ≤ 0: kinetic energy ½ Θ̇ᵀ M Θ̇ must be positive for every non-zero velocity.
    """


class UnstableTargetError(ParameterError):
    """A target impedance J s² + C s + K has an eigenvalue outside the open left half-plane.

    The target is the behaviour the controller is designed to reproduce (seed 001, eq. 2.2);
    an unstable target makes the designed closed loop unstable (ch. 3.3).
    """


class EigenvalueAssignmentError(CompliantError):
    """The computed closed loop does not have the eigenvalues that were assigned to it.

    Raised after an eigenstructure assignment (seed 001, eq. 5.26) when the eigenvalues of
    A − BG differ from the assigned set by more than the stated tolerance or leave the open
    left half-plane: the design is numerically unreliable and is not returned.
    """


class UnstableModelError(CompliantError):
    """A model that an analysis needs asymptotically stable has a pole with Re s ≥ 0
    (e.g. the balanced truncation of a two-port, seed 000, app. 2.9.2)."""


class InputTypeError(CompliantError, TypeError):
    """An argument is of the wrong kind: a number where a regulator is expected, a tuple where
    an :class:`~compliant.uncertainty.UncertainImpedance` is expected, a complex or
    non-numeric array where a real one is. Also a :class:`TypeError`."""


class UnknownPoseError(CompliantError, KeyError):
    """A named configuration (pose) is not among the robot's named poses.

    Also a :class:`KeyError`, so mapping code that expects one keeps working; the message
    names the pose asked for and lists the known ones.
    """

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


class URDFNotFoundError(CompliantError, FileNotFoundError):
    """A robot description (URDF) was given as a path that is not a file.

    Also a :class:`FileNotFoundError`.
    """


class URDFParseError(CompliantError):
    """A robot description (URDF) is not well-formed XML or not a valid URDF model."""


class UnreachableTargetError(CompliantError):
    """Inverse kinematics or a configuration search found no configuration that meets its
    target (a frame pose, a Cartesian compliance) within tolerance and the joint limits."""


class StudySpecError(CompliantError):
    """A study specification (a TOML file or a :class:`~compliant.study.StudySpec`) is
    malformed: a syntax error, an unknown or missing field, a value of the wrong type or out of
    range.

    Attributes
    ----------
    field : str or None
        Dotted path of the offending field in the file, e.g. ``"structures[0].gain.points"``.
    line : int or None
        1-based line of that field in the file (of its table when the field is missing);
        ``None`` for a specification built in Python.
    source : str or None
        The file the specification was read from.
    """

    def __init__(
        self,
        message: str,
        *,
        field: str | None = None,
        line: int | None = None,
        source: str | None = None,
    ) -> None:
        self.reason = message
        self.field = field
        self.line = line
        self.source = source
        if source is not None:
            where = source if line is None else f"{source}:{line}"
        else:
            where = "" if line is None else f"line {line}"
        text = f"{field}: {message}" if field else message
        super().__init__(f"{where}: {text}" if where else text)


class StudyStoreError(CompliantError):
    """A results directory cannot hold a study's results: it was written by a different
    specification, is not a study store, or another run is using it."""


class CorruptUnitError(StudyStoreError):
    """A finished unit's file in a results store cannot be used: it is empty, truncated, not an
    archive, lacks its checksum, or its content differs from what was written (a checksum
    mismatch, or other parameter sets than the study plans).

    Attributes
    ----------
    key : str
        The unit's key.
    reason : str
        What is wrong, in a few words.
    """

    def __init__(self, key: str, reason: str) -> None:
        super().__init__(f"unit {key}: {reason}")
        self.key = key
        self.reason = reason


class StudyIncompleteError(StudyStoreError):
    """A study's results are asked for before every unit of the study has finished."""


class NoSetPointError(ParameterError):
    """A step response has no finite steady state to measure the ITAE error against (seed 000,
    eqs. 2.22 and 2.25): a pole at s = 0 that no zero cancels (integral action makes an open
    two-port's velocity ramp under a constant force), or a pole on the imaginary axis or in
    the right half-plane. The message names the poles or the ramp's slope."""


class SingularConfigurationWarning(UserWarning):
    """A robot configuration is (near) singular for a port: a port Jacobian has lost a
    direction of motion, so the two-port along that direction is not to be trusted."""


class ScheduleError(CompliantError):
    """A gain schedule cannot be fitted, read or applied: too few configurations with an
    optimum, a malformed schedule file, or a configuration outside the schedule's range of
    validity."""


class SimulationError(CompliantError, RuntimeError):
    """A time-domain simulation cannot continue: the state became non-finite, or a contact
    switched more often within one controller sample than allowed (chattering). The message
    names the time, the contact and what to change (a smaller step, more contact damping).
    Also a :class:`RuntimeError`."""


class ReportInputError(CompliantError):
    """An output directory cannot be reported: it does not exist, holds no result folder
    with a ``summary.md``, or a summary names a figure that is not there."""
