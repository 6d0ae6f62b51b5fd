"""The simulate package's public API: documented parameters, running examples, the report."""

import dataclasses
import doctest
import importlib
import inspect

import pytest

import compliant.simulate as simulate

PUBLIC = [getattr(simulate, name) for name in simulate.__all__ if callable(getattr(simulate, name))]


def _documented_names(obj):
    if dataclasses.is_dataclass(obj):
        return [f.name for f in dataclasses.fields(obj) if f.init and not f.name.startswith("_")]
    try:
        signature = inspect.signature(obj)
    except (TypeError, ValueError):
        return []
    return [
        p.name
        for p in signature.parameters.values()
        if p.name not in ("self", "cls") and p.kind not in (p.VAR_KEYWORD, p.VAR_POSITIONAL)
    ]


@pytest.mark.parametrize("obj", PUBLIC, ids=lambda o: o.__name__)
def test_public_parameters_are_documented(obj):
    doc = inspect.getdoc(obj) or ""
    assert doc, f"{obj.__name__} has no docstring"
    missing = [p for p in _documented_names(obj) if p not in doc]
    assert not missing, f"{obj.__name__} does not document {missing}"


@pytest.mark.parametrize(
    "module",
    [
        "compliant.simulate.contacts",
        "compliant.simulate.friction",
        "compliant.simulate.signals",
        "compliant.simulate.discrete",
        "compliant.simulate.results",
        "compliant.simulate.operator",
    ],
)
def test_docstring_examples_run(module):
    result = doctest.testmod(importlib.import_module(module), optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0


def test_report_writes_figures_and_table(tmp_path):
    path = simulate.write_simulation_report(tmp_path, gains=(0.017,), surfaces=("rubber",))
    text = path.read_text(encoding="utf-8")
    assert "| 0.017 | rubber | settled |" in text
    assert "region 2 | 30.00 | 29.99" in text
    for name in (
        "fig_2_15_impacts.png",
        "fig_2_16_pull_off.png",
        "fig_6_13_impedance_vehicle.png",
        "fig_6_14_positioning_vehicle.png",
        "fig_6_16_table_wall.png",
    ):
        assert (tmp_path / name).stat().st_size > 10_000
