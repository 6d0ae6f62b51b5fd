"""Every public callable of compliant.study documents its parameters."""

import dataclasses
import inspect

import pytest

from compliant import study

PUBLIC = [getattr(study, name) for name in study.__all__ if callable(getattr(study, name))]


def _documented_names(obj):
    if getattr(obj, "_is_protocol", False):  # an interface, not built by callers
        return []
    if dataclasses.is_dataclass(obj):
        return [f.name for f in dataclasses.fields(obj)]
    return [p for p in inspect.signature(obj).parameters if p not in ("self", "cls")]


@pytest.mark.parametrize("obj", PUBLIC, ids=lambda o: o.__name__)
def test_public_parameters_are_documented(obj):
    doc = inspect.getdoc(obj) or ""
    assert doc, f"{obj.__name__} has no docstring"
    missing = [p for p in _documented_names(obj) if p not in doc]
    assert not missing, f"{obj.__name__} does not document {missing}"


@pytest.mark.parametrize("obj", [o for o in PUBLIC if inspect.isclass(o)], ids=lambda o: o.__name__)
def test_public_methods_are_documented(obj):
    for name, member in inspect.getmembers(obj, inspect.isfunction):
        if name.startswith("_") or member.__qualname__.split(".")[0] != obj.__name__:
            continue
        doc = inspect.getdoc(member) or ""
        assert doc, f"{obj.__name__}.{name} has no docstring"
        params = [p for p in inspect.signature(member).parameters if p not in ("self", "cls")]
        missing = [p for p in params if p not in doc]
        assert not missing, f"{obj.__name__}.{name} does not document {missing}"
