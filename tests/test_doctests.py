"""The docstring Examples of every public module of ``compliant`` run as tests.

A module is public when no component of its dotted name starts with an underscore. Each
docstring with examples becomes one test; examples are compared with ``ELLIPSIS`` and
``NORMALIZE_WHITESPACE``. An example known to fail in a module owned elsewhere is listed in
``KNOWN_FAILURES`` with the reason; the mark is strict, so the entry must be removed as soon
as the example is fixed.
"""

from __future__ import annotations

import doctest
import importlib
import os
from pathlib import Path

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")  # plotting modules: no display

import compliant

OPTIONS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE

#: Docstring examples that fail today, by doctest name (module.object), with the reason
#: naming the module; e.g. ``{"compliant.x.f": "compliant.x: f's example prints ..."}``.
KNOWN_FAILURES: dict[str, str] = {}


def _public_module_names() -> list[str]:
    """Public module names, from the package's files.

    Read from the file tree rather than with ``pkgutil``: ``compliant.reproduce`` has no
    ``__init__.py`` (a namespace package), which ``pkgutil.walk_packages`` does not enter.
    """
    root = Path(compliant.__file__).parent
    names = []
    for path in root.rglob("*.py"):
        parts = path.relative_to(root.parent).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        if not any(p.startswith("_") for p in parts):
            names.append(".".join(parts))
    return sorted(names)


MODULES = _public_module_names()


def _collect() -> list[doctest.DocTest]:
    finder = doctest.DocTestFinder(exclude_empty=True)
    tests = []
    for name in MODULES:
        module = importlib.import_module(name)
        tests += [t for t in finder.find(module, name) if t.examples]
    return sorted(tests, key=lambda t: t.name)


DOCTESTS = _collect()


def _param(t: doctest.DocTest) -> object:
    marks = []
    if t.name in KNOWN_FAILURES:
        marks.append(pytest.mark.xfail(reason=KNOWN_FAILURES[t.name], strict=True))
    return pytest.param(t, id=t.name, marks=marks)


def test_every_public_module_is_collected():
    assert {"compliant", "compliant.uncertainty", "compliant.reproduce.kazerooni"} <= set(MODULES)
    assert "compliant.plotting.kazerooni" in MODULES
    assert len(MODULES) >= 20
    assert len(DOCTESTS) >= 5


def test_known_failures_name_existing_examples():
    names = {t.name for t in DOCTESTS}
    assert set(KNOWN_FAILURES) <= names


@pytest.mark.parametrize("test", [_param(t) for t in DOCTESTS])
def test_docstring_examples(test: doctest.DocTest) -> None:
    runner = doctest.DocTestRunner(optionflags=OPTIONS)
    output: list[str] = []
    result = runner.run(test, out=output.append, clear_globs=True)
    assert result.attempted == len(test.examples)
    if result.failed:
        pytest.fail(f"{result.failed} of {result.attempted} examples failed:\n" + "".join(output))
