"""Every public callable of the packages documents its parameters (and its methods theirs).

Docstring examples of every public module run in ``tests/test_doctests.py``.
"""

import dataclasses
import inspect

import pytest

import compliant
from compliant import simulate, study

PACKAGES = (compliant, study, simulate)
PUBLIC = [
    getattr(pkg, name)
    for pkg in PACKAGES
    for name in pkg.__all__
    if callable(getattr(pkg, name)) and not isinstance(getattr(pkg, name), type(compliant))
]


def _parameters(obj) -> list[str]:
    try:
        signature = inspect.signature(obj)
    except (TypeError, ValueError):
        return []
    return [
        p.name
        for p in signature.parameters.values()
        if p.name not in ("self", "cls") and p.kind not in (p.VAR_KEYWORD, p.VAR_POSITIONAL)
    ]


def _documented_names(obj) -> list[str]:
    if getattr(obj, "_is_protocol", False):  # an interface, not built by callers
        return []
    if dataclasses.is_dataclass(obj):
        return [f.name for f in dataclasses.fields(obj) if f.init and not f.name.startswith("_")]
    return _parameters(obj)


@pytest.mark.parametrize("obj", PUBLIC, ids=lambda o: f"{o.__module__}.{o.__name__}")
def test_public_parameters_are_documented(obj):
    doc = inspect.getdoc(obj) or ""
    assert doc, f"{obj.__name__} has no docstring"
    missing = [p for p in _documented_names(obj) if p not in doc]
    assert not missing, f"{obj.__name__} does not document {missing}"


@pytest.mark.parametrize(
    "obj", [o for o in PUBLIC if inspect.isclass(o)], ids=lambda o: f"{o.__module__}.{o.__name__}"
)
def test_public_methods_are_documented(obj):
    for name, member in inspect.getmembers(obj, inspect.isfunction):
        if name.startswith("_") or member.__qualname__.split(".")[0] != obj.__name__:
            continue
        doc = inspect.getdoc(member) or ""
        assert doc, f"{obj.__name__}.{name} has no docstring"
        missing = [p for p in _parameters(member) if p not in doc]
        assert not missing, f"{obj.__name__}.{name} does not document {missing}"
