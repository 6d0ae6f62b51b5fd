"""Every public callable documents its parameters; docstring examples run."""

import dataclasses
import doctest
import importlib
import inspect

import pytest

import compliant

PUBLIC = [
    getattr(compliant, name) for name in compliant.__all__ if callable(getattr(compliant, name))
]


def _documented_names(obj):
    if dataclasses.is_dataclass(obj):
        return [f.name for f in dataclasses.fields(obj)]
    return [p for p in inspect.signature(obj).parameters if p not in ("self", "cls")]


@pytest.mark.parametrize("obj", PUBLIC, ids=lambda o: o.__name__)
def test_public_parameters_are_documented(obj):
    doc = inspect.getdoc(obj) or ""
    assert doc, f"{obj.__name__} has no docstring"
    missing = [p for p in _documented_names(obj) if p not in doc]
    assert not missing, f"{obj.__name__} does not document {missing}"


@pytest.mark.parametrize(
    "module",
    ["compliant.impedance", "compliant.design.robustness"],
)
def test_docstring_examples_run(module):
    result = doctest.testmod(importlib.import_module(module), optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0
