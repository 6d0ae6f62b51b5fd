"""The package's top level: cheap to import, every public name reachable."""

import subprocess
import sys

import compliant


def test_import_loads_no_heavy_dependency():
    code = (
        "import sys, compliant; "
        "print(' '.join(m for m in ('control', 'pinocchio', 'scipy', 'matplotlib', 'xarray') "
        "if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


def test_the_two_port_loads_neither_python_control_nor_plotting():
    """python-control (with scipy.signal and matplotlib) costs about 2 s to import; the two-port
    and its indices build no python-control model until one is asked for."""
    code = (
        "import sys\n"
        "from compliant import TwoPort, UncertainImpedance, robust_stability_margin\n"
        "from compliant.controllers import Admittance\n"
        "from compliant.twoport import performance_costs\n"
        "heavy = ('control', 'scipy.signal', 'matplotlib', 'scipy.optimize', 'scipy.linalg')\n"
        "print(' '.join(m for m in heavy if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    loaded = set(out.stdout.split())
    assert not {"control", "scipy.signal", "matplotlib", "scipy.optimize"} & loaded


def test_every_public_name_resolves_to_its_module():
    names = set(compliant.__all__) - {"__version__", "errors"}
    assert names == set(compliant._EXPORTS)
    for name in names:
        obj = getattr(compliant, name)
        assert obj.__module__.startswith(compliant._EXPORTS[name]), name
    assert set(compliant.__all__) <= set(dir(compliant))


def test_an_unknown_name_is_an_attribute_error():
    try:
        compliant.NotAThing  # noqa: B018
    except AttributeError as exc:
        assert "NotAThing" in str(exc)
    else:
        raise AssertionError("no AttributeError")
