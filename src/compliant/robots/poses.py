"""Named joint configurations of a robot: a read-only mapping with a helpful miss."""

from __future__ import annotations

from collections.abc import Iterator, Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from compliant.errors import ParameterError, UnknownPoseError

__all__ = ["NamedPoses"]


class NamedPoses(Mapping[str, NDArray]):
    """Read-only mapping from pose names to joint configurations (rad).

    Looking up a name that is not there raises :class:`~compliant.errors.UnknownPoseError`
    (also a :class:`KeyError`), which names the pose asked for and lists the known ones.
    The configurations are read-only float arrays.

    Parameters
    ----------
    poses : mapping of str to array_like
        Pose name to joint angles (rad), all of one length.
    robot : str
        Name of the robot, for messages.

    Examples
    --------
    >>> poses = NamedPoses({"zero": [0.0, 0.0]}, robot="arm")
    >>> poses["zero"]
    array([0., 0.])
    >>> "home" in poses
    False
    """

    def __init__(self, poses: Mapping[str, ArrayLike], *, robot: str = "") -> None:
        items: dict[str, NDArray] = {}
        for name, value in poses.items():
            q = np.array(value, dtype=float)
            if q.ndim != 1 or not np.all(np.isfinite(q)):
                raise ParameterError(f"pose {name!r} must be a finite joint vector (rad)")
            q.setflags(write=False)
            items[str(name)] = q
        sizes = {q.size for q in items.values()}
        if len(sizes) > 1:
            raise ParameterError(f"poses have different lengths {sorted(sizes)}")
        self._poses = items
        self._robot = robot

    def __getitem__(self, name: str) -> NDArray:
        try:
            return self._poses[name]
        except (KeyError, TypeError):
            of = f" of {self._robot}" if self._robot else ""
            raise UnknownPoseError(
                f"unknown pose {name!r}{of}; expected one of {sorted(self._poses)}"
            ) from None

    def __iter__(self) -> Iterator[str]:
        return iter(self._poses)

    def __len__(self) -> int:
        return len(self._poses)

    def __repr__(self) -> str:
        return f"NamedPoses({sorted(self._poses)}, robot={self._robot!r})"
