"""The results store of a study: a directory that survives a killed run.

Layout of the directory::

    manifest.json      format, the spec's digest and TOML, the resolved configurations
    spec.toml          the study file as given
    units/<key>.npz    one file per finished unit (its parameter sets and results)
    results/           the assembled results (written when every unit has finished)

Every file is written to a temporary name in its folder and renamed into place
(:func:`os.replace`), so a run killed at any instant leaves only whole files; a temporary file
of a killed run is removed when the store is opened again. The manifest binds the store to one
specification: opening it with another raises :class:`~compliant.errors.StudyStoreError`.
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import json
import os
import tempfile
from collections.abc import Callable, Iterator
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from compliant.errors import StudySpecError, StudyStoreError
from compliant.study.spec import StudySpec
from compliant.study.units import Unit

__all__ = ["STORE_FORMAT", "ResultsStore"]

#: Version of the directory layout.
STORE_FORMAT = 1
_MANIFEST = "manifest.json"
_PARAMETER = "parameter:"


def _package_version() -> str:
    try:
        return version("compliant")
    except PackageNotFoundError:
        return "unknown"


def atomic_write(path: Path, write: Callable[[io.BufferedWriter], None]) -> None:
    """Write a file through ``write`` under a temporary name, then rename it into place.

    Parameters
    ----------
    path : Path
        Final name.
    write : callable
        Called with the open binary file.
    """
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


class ResultsStore:
    """The directory holding a study's finished units and results.

    Open it with :meth:`create` (to run a study) or :meth:`open` (to read one).

    Attributes
    ----------
    root : Path
        The directory.
    manifest : dict
        Its parsed ``manifest.json``.
    """

    def __init__(self, root: Path, manifest: dict[str, Any]) -> None:
        self.root = root
        self.manifest = manifest

    # -- opening --------------------------------------------------------------------------

    @classmethod
    def create(
        cls,
        root: str | Path,
        spec: StudySpec,
        resolve: Callable[[], list[tuple[str, NDArray]]],
    ) -> ResultsStore:
        """Open the store for ``spec``, creating it (and resolving the configurations) if new.

        Parameters
        ----------
        root : str or Path
            The directory; created if missing, and it must then be empty or a store.
        spec : StudySpec
            The study.
        resolve : callable
            Returns the configurations (name, q in rad); called only for a new store. An
            existing store keeps the configurations it was created with, so a resumed run
            evaluates exactly the same ones.

        Raises
        ------
        StudyStoreError
            If the directory holds another study's results (a different digest), or files
            but no manifest. Hold :meth:`lock` around the call and the run.
        """
        path = Path(root)
        path.mkdir(parents=True, exist_ok=True)
        manifest_path = path / _MANIFEST
        if manifest_path.is_file():
            store = cls.open(path)
            theirs = store.manifest["spec_digest"]
            if theirs != spec.digest:
                raise StudyStoreError(
                    f"{path} holds the results of a different study specification (digest "
                    f"{theirs[:12]}…, this one {spec.digest[:12]}…): give another --out "
                    "directory, or remove this one to start again"
                )
            store._remove_temporary()
            return store
        leftovers = [p.name for p in path.iterdir() if not p.name.startswith(".")]
        if leftovers:
            raise StudyStoreError(
                f"{path} is not a study results store (no {_MANIFEST}) and is not empty "
                f"({', '.join(sorted(leftovers)[:5])}…): give an empty or new directory"
            )
        configurations = resolve()
        manifest = {
            "format": STORE_FORMAT,
            "spec_digest": spec.digest,
            "spec_canonical": spec.to_toml(),
            "spec_source": spec.toml_text,
            "compliant_version": _package_version(),
            "configurations": [
                {"name": name, "q": [float(x) for x in q]} for name, q in configurations
            ],
        }
        (path / "units").mkdir(exist_ok=True)
        atomic_write(path / "spec.toml", lambda f: f.write(spec.toml_text.encode("utf-8")))
        text = json.dumps(manifest, indent=1, ensure_ascii=False) + "\n"
        atomic_write(manifest_path, lambda f: f.write(text.encode("utf-8")))
        return cls(path, manifest)

    @classmethod
    def open(cls, root: str | Path) -> ResultsStore:
        """Open an existing store.

        Parameters
        ----------
        root : str or Path
            The directory.

        Raises
        ------
        StudyStoreError
            If it has no readable manifest of a known format.
        """
        path = Path(root)
        try:
            manifest = json.loads((path / _MANIFEST).read_text(encoding="utf-8"))
        except FileNotFoundError:
            raise StudyStoreError(f"{path} is not a study results store (no {_MANIFEST})") from None
        except (OSError, ValueError) as err:
            raise StudyStoreError(f"{path / _MANIFEST} cannot be read: {err}") from None
        if not isinstance(manifest, dict) or manifest.get("format") != STORE_FORMAT:
            raise StudyStoreError(
                f"{path / _MANIFEST} is not a study manifest of format {STORE_FORMAT}"
            )
        return cls(path, manifest)

    @staticmethod
    @contextlib.contextmanager
    def lock(root: str | Path) -> Iterator[None]:
        """Hold the directory ``root`` for one run; the operating system releases it if the run
        dies (an advisory ``flock`` on ``root/.lock``). ``root`` is created if missing.

        Parameters
        ----------
        root : str or Path
            The results directory.

        Raises
        ------
        StudyStoreError
            If another run holds it.
        """
        import fcntl

        path = Path(root)
        path.mkdir(parents=True, exist_ok=True)
        with open(path / ".lock", "a+b") as f:
            try:
                fcntl.flock(f.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                raise StudyStoreError(
                    f"another run is using {path}; wait for it or use another directory"
                ) from None
            try:
                yield
            finally:
                fcntl.flock(f.fileno(), fcntl.LOCK_UN)

    def _remove_temporary(self) -> None:
        for folder in (self.root, self.root / "units", self.root / "results"):
            if folder.is_dir():
                for p in folder.glob(".*.tmp"):
                    with contextlib.suppress(OSError):
                        p.unlink()

    # -- contents -------------------------------------------------------------------------

    @property
    def spec(self) -> StudySpec:
        """The study the store was created for, with its original TOML as ``source``.

        Raises
        ------
        StudyStoreError
            If the stored specification no longer reads (e.g. written by an incompatible
            version).
        """
        try:
            canonical = StudySpec.from_text(self.manifest["spec_canonical"])
        except StudySpecError as err:
            raise StudyStoreError(f"the study stored in {self.root} does not read: {err}") from None
        return dataclasses.replace(canonical, source=self.manifest["spec_source"])

    @property
    def configurations(self) -> list[tuple[str, NDArray]]:
        """The configurations (name, q in rad) the store was created with."""
        return [(c["name"], np.array(c["q"], dtype=float)) for c in self.manifest["configurations"]]

    def finished(self) -> set[str]:
        """Keys of the finished units."""
        return {p.stem for p in (self.root / "units").glob("*.npz")}

    def save(self, unit: Unit, results: dict[str, NDArray]) -> None:
        """Write a finished unit (its parameter sets and results), atomically.

        Parameters
        ----------
        unit : Unit
            The unit.
        results : dict of str to ndarray
            From :func:`~compliant.study.evaluate_unit`.
        """
        arrays = {**results, **{_PARAMETER + k: v for k, v in unit.parameters.items()}}
        atomic_write(self.root / "units" / f"{unit.key}.npz", lambda f: np.savez(f, **arrays))

    def load(self, unit: Unit) -> dict[str, NDArray]:
        """The results of a finished unit.

        Parameters
        ----------
        unit : Unit
            The unit, as planned.

        Raises
        ------
        StudyStoreError
            If the stored unit holds other parameter sets than planned (the store was
            altered), or it cannot be read.
        """
        path = self.root / "units" / f"{unit.key}.npz"
        try:
            with np.load(path) as data:
                arrays = {k: data[k] for k in data.files}
        except (OSError, ValueError) as err:
            raise StudyStoreError(f"unit file {path} cannot be read: {err}") from None
        for k, v in unit.parameters.items():
            stored = arrays.pop(_PARAMETER + k, None)
            if stored is None or not np.array_equal(stored, v):
                raise StudyStoreError(
                    f"unit file {path} holds other {k} values than the study plans: the store "
                    "was altered; remove the file to recompute it"
                )
        return arrays
