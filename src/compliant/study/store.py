"""The results store of a study: a directory that survives a killed run.

Layout of the directory::

    manifest.json      format, the spec's digest and TOML, the resolved configurations
    spec.toml          the study file as given
    units/<key>.npz    one file per finished unit (its parameter sets, results and checksum)
    results/           the assembled results (written when every unit has finished)

Every file is written to a temporary name in its folder and renamed into place
(:func:`os.replace`), so a run killed at any instant leaves only whole files; a temporary file
of a killed run is removed when the store is opened again. The manifest binds the store to one
specification: opening it with another raises :class:`~compliant.errors.StudyStoreError`.

Each unit file carries two SHA-256 checksums computed when it is written: one of its key and
of every array it holds (name, dtype, shape and bytes: the content), stored as an array, and
one of every byte of the archive, stored as the zip comment (which ``numpy.load`` ignores, so a
unit stays an ordinary ``.npz`` file). :meth:`ResultsStore.load` checks both, so a file that
was truncated, emptied, overwritten, had any byte changed or its arrays rewritten after it was
written is refused with :class:`~compliant.errors.CorruptUnitError` (and
:func:`~compliant.study.run_study` computes the unit again) instead of being used.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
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

from compliant.errors import CorruptUnitError, StudySpecError, StudyStoreError
from compliant.study.spec import StudySpec
from compliant.study.units import Unit

__all__ = ["STORE_FORMAT", "ResultsStore"]

#: Version of the directory layout (2: unit files carry a checksum).
STORE_FORMAT = 2
_MANIFEST = "manifest.json"
_PARAMETER = "parameter:"
_CHECKSUM = "checksum:sha256"
#: The zip comment of a unit file: this prefix and the hex SHA-256 of the archive written
#: with an empty comment.
_FILE_CHECKSUM = b"compliant-sha256:"
_COMMENT_SIZE = len(_FILE_CHECKSUM) + 64
#: End-of-central-directory signature; the record is 22 bytes, its last 2 the comment length.
_EOCD = b"PK\x05\x06"
#: File descriptors of the locks this process holds (see :func:`_drop_inherited_locks`).
_HELD_LOCKS: set[int] = set()


def _drop_inherited_locks() -> None:
    """In a child forked while a lock is held: let go of the child's reference to it.

    An ``flock`` belongs to the open file, which a forked child shares; a worker process that
    outlived its run would keep the store locked. The descriptor is pointed at ``/dev/null``
    (not closed, so its number cannot be reused while the parent's file object still names it).
    """
    if not _HELD_LOCKS:
        return
    null = os.open(os.devnull, os.O_RDONLY)
    try:
        for fd in _HELD_LOCKS:
            os.dup2(null, fd)
    finally:
        os.close(null)
    _HELD_LOCKS.clear()


os.register_at_fork(after_in_child=_drop_inherited_locks)


def unit_checksum(key: str, arrays: dict[str, NDArray]) -> str:
    """SHA-256 (hex) of a unit's key and arrays: each array's name, dtype, shape and bytes, in
    sorted name order.

    Parameters
    ----------
    key : str
        The unit's key.
    arrays : dict of str to ndarray
        Its parameters and results, as stored.
    """
    h = hashlib.sha256(key.encode("utf-8"))
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(f"\0{name}\0{a.dtype.str}\0{a.shape}\0".encode())
        h.update(a.tobytes())
    return h.hexdigest()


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
        # A run killed while creating the store leaves spec.toml and an empty units/.
        leftovers = [
            p.name
            for p in path.iterdir()
            if not p.name.startswith(".")
            and not (p.name == "spec.toml" and p.is_file())
            and not (p.name == "units" and p.is_dir() and not any(p.iterdir()))
        ]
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
        dies (an advisory ``flock`` on ``root/.lock``). ``root`` is created if missing. Child
        processes forked while it is held do not hold it (:func:`_drop_inherited_locks`).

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
            _HELD_LOCKS.add(f.fileno())
            try:
                yield
            finally:
                _HELD_LOCKS.discard(f.fileno())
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

    def unit_path(self, unit: Unit) -> Path:
        """The file of a unit."""
        return self.root / "units" / f"{unit.key}.npz"

    def save(self, unit: Unit, results: dict[str, NDArray]) -> None:
        """Write a finished unit (its parameter sets, results and checksum), atomically.

        Parameters
        ----------
        unit : Unit
            The unit.
        results : dict of str to ndarray
            From :func:`~compliant.study.evaluate_unit`.
        """
        arrays = {**results, **{_PARAMETER + k: v for k, v in unit.parameters.items()}}
        arrays[_CHECKSUM] = np.array(unit_checksum(unit.key, arrays))
        buffer = io.BytesIO()
        np.savez(buffer, **arrays)
        data = _with_file_checksum(buffer.getvalue())
        atomic_write(self.unit_path(unit), lambda f: f.write(data))

    def load(self, unit: Unit) -> dict[str, NDArray]:
        """The results of a finished unit, after checking its file.

        Parameters
        ----------
        unit : Unit
            The unit, as planned.

        Raises
        ------
        CorruptUnitError
            If the file is empty, is not an ``.npz`` archive of a unit, does not match its
            file checksum (truncated, a byte changed), does not read, has no content checksum
            or does not match it (its arrays rewritten), or holds other parameter sets than
            planned.
        """
        path = self.unit_path(unit)
        arrays = _read_unit(path, unit.key)
        stored = arrays.pop(_CHECKSUM, None)
        if stored is None or stored.shape != () or stored.dtype.kind != "U":
            raise CorruptUnitError(unit.key, f"{path.name} has no checksum")
        if str(stored) != unit_checksum(unit.key, arrays):
            raise CorruptUnitError(
                unit.key, f"{path.name} does not match its checksum (its content was altered)"
            )
        for k, v in unit.parameters.items():
            planned = arrays.pop(_PARAMETER + k, None)
            if planned is None or not np.array_equal(planned, v):
                raise CorruptUnitError(
                    unit.key, f"{path.name} holds other {k} values than the study plans"
                )
        return arrays

    def discard(self, unit: Unit) -> Path:
        """Move a unit's unusable file aside (``<key>.npz.corrupt``) so that it is computed
        again; returns the new path."""
        path = self.unit_path(unit)
        aside = path.with_name(path.name + ".corrupt")
        os.replace(path, aside)
        return aside


def _with_file_checksum(data: bytes) -> bytes:
    """An archive written with an empty zip comment, with its SHA-256 as the comment."""
    if data[-22:-18] != _EOCD or data[-2:] != b"\x00\x00":
        raise RuntimeError("numpy.savez wrote an archive that does not end with an empty comment")
    digest = hashlib.sha256(data).hexdigest().encode("ascii")
    return data[:-2] + _COMMENT_SIZE.to_bytes(2, "little") + _FILE_CHECKSUM + digest


def _read_unit(path: Path, key: str) -> dict[str, NDArray]:
    """Every array of a unit file, or :class:`CorruptUnitError` saying why it cannot be used."""
    try:
        data = path.read_bytes()
    except OSError as err:
        raise CorruptUnitError(key, f"{path.name} cannot be read: {err.strerror}") from None
    size = len(data)
    if size == 0:
        raise CorruptUnitError(key, f"{path.name} is empty (0 bytes)")
    if not data.startswith(b"PK\x03\x04"):
        raise CorruptUnitError(key, f"{path.name} is not an .npz archive ({size} bytes)")
    comment = data[-_COMMENT_SIZE:]
    if (
        size < _COMMENT_SIZE + 22
        or not comment.startswith(_FILE_CHECKSUM)
        or data[-_COMMENT_SIZE - 2 : -_COMMENT_SIZE] != _COMMENT_SIZE.to_bytes(2, "little")
    ):
        raise CorruptUnitError(
            key,
            f"{path.name} has no file checksum at its end (truncated or rewritten; {size} bytes)",
        )
    original = data[: -_COMMENT_SIZE - 2] + b"\x00\x00"
    if hashlib.sha256(original).hexdigest().encode("ascii") != comment[len(_FILE_CHECKSUM) :]:
        raise CorruptUnitError(
            key, f"{path.name} does not match its file checksum (a byte changed; {size} bytes)"
        )
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as archive:
            return {k: archive[k] for k in archive.files}
    except Exception as err:  # a damaged archive fails in zipfile, zlib or numpy's header
        detail = str(err) or type(err).__name__
        raise CorruptUnitError(
            key, f"{path.name} is damaged ({size} bytes; {type(err).__name__}: {detail})"
        ) from None
