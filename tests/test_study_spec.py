"""Study specifications: the TOML format, its errors (field and line), the canonical form."""

from __future__ import annotations

import dataclasses
import re
import tomllib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from compliant.errors import CompliantError, StudySpecError
from compliant.study import (
    ConfigurationsSpec,
    FrequencyGrid,
    ParameterGrid,
    RobotSpec,
    StructureSpec,
    StudySpec,
)
from compliant.study._lines import format_path, key_lines, parse_path
from compliant.study._reader import dump_toml
from compliant.uncertainty import UncertainImpedance
from tests.arm4 import four_dof_urdf

ROOT = Path(__file__).resolve().parents[1]

BASE = """\
[study]
name = "t"
axes = ["z"]

[robot]
model = "kuka_lwr4"

[configurations]
poses = ["fig_2_13"]

[[structures]]
type = "admittance"
gain = {min = 0.001, max = 0.3, points = 3}
time_constant = {min = 0.005, max = 0.2, points = 3}
"""


def _write(tmp_path: Path, text: str, name: str = "spec.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_the_base_file_reads(tmp_path):
    spec = StudySpec.from_toml(_write(tmp_path, BASE))
    assert spec.axes == ("z",)
    assert spec.structures[0].shape == (3, 3)
    assert spec.operator == UncertainImpedance.human()
    assert spec.environment == UncertainImpedance.stiff_environment()
    assert spec.cost.frequency == FrequencyGrid(min=1e-2, max=1e2, points=200)
    assert spec.min_time_constant == 0.005
    np.testing.assert_allclose(
        spec.structures[0].grids["gain"].values(), [0.001, 0.3**0.5 * 0.001**0.5, 0.3]
    )


@pytest.mark.parametrize("name", ["demo.toml", "full.toml"])
def test_the_shipped_studies_read_and_round_trip(name):
    spec = StudySpec.from_toml(ROOT / "studies" / name)
    again = StudySpec.from_text(spec.to_toml())
    assert again == spec
    assert again.digest == spec.digest


def test_the_full_study_is_the_issue_s_study():
    spec = StudySpec.from_toml(ROOT / "studies" / "full.toml")
    assert spec.axes == ("x", "y", "z")
    assert [s.type for s in spec.structures] == ["admittance", "pi", "lead_lag"]
    assert [s.shape for s in spec.structures] == [(50, 50), (50, 50), (20, 20, 20)]
    assert spec.refinement.levels == 1
    assert spec.configurations.trajectory == "fig_2_13"
    assert spec.cost.normalization == "across"


def test_digest_ignores_formatting_comments_presets_and_description(tmp_path):
    a = StudySpec.from_toml(_write(tmp_path, BASE, "a.toml"))
    text = BASE.replace('name = "t"', 'name = "t"   # same\ndescription = "other words"')
    text += "\n[uncertainty.operator]\nm = [0.1, 4.1]\nc = [0.01, 41.0]\nk = [1, 401]\n"
    b = StudySpec.from_toml(_write(tmp_path, text, "b.toml"))
    assert a.digest == b.digest
    assert a.source != b.source
    c = StudySpec.from_toml(_write(tmp_path, BASE + "\n[execution]\nchunk_size = 7\n", "c.toml"))
    assert c.digest != a.digest


def test_a_urdf_robot_reads_relative_to_the_file(tmp_path):
    (tmp_path / "arm.urdf").write_text(four_dof_urdf(), encoding="utf-8")
    text = """\
[robot]
model = "urdf"
urdf = "arm.urdf"
stiffness = [2000, 2000, 2000, 2000]
damping = [2, 2, 2, 2]
rotor_inertia = [0.5, 0.5, 0.3, 0.1]
[robot.gains]
KP = [400, 400, 300, 100]
KD = [40, 40, 30, 10]
KT = [0.5, 0.5, 0.5, 0.5]
KS = [0.002, 0.002, 0.002, 0.002]
[robot.frames]
operator = "operator_sensor"
end_effector = "ee_sensor"
wrist_center = "wrist"


[configurations.joints]
bent = [0.3, 0.6, -0.9, 0.2]

[[structures]]
type = "lead_lag"
gain = {min = 0.001, max = 0.01, points = 2}
zero = {min = 1, max = 1, points = 1}
pole = {min = 0, max = 10, points = 3, scale = "linear"}
"""
    spec = StudySpec.from_toml(_write(tmp_path, text))
    assert spec.robot.urdf == four_dof_urdf()
    assert spec.robot.build().n == 4
    assert StudySpec.from_text(spec.to_toml()) == spec
    np.testing.assert_array_equal(spec.structures[0].grids["pole"].values(), [0.0, 5.0, 10.0])
    ((name, q),) = spec.configurations.resolve(spec.robot.build())
    assert name == "bent" and q.tolist() == [0.3, 0.6, -0.9, 0.2]


def test_an_ik_path_resolves_to_configurations_on_the_line(tmp_path):
    text = BASE.replace(
        'poses = ["fig_2_13"]',
        "path = {start = [0.5, 0.0, 0.2], end = [0.6, 0.0, 0.2], points = 3, "
        'initial_guess = "fig_2_13", rotation = [[1, 0, 0], [0, -1, 0], [0, 0, -1]]}',
    )
    spec = StudySpec.from_toml(_write(tmp_path, text))
    robot = spec.robot.build()
    configs = spec.configurations.resolve(robot)
    assert [n for n, _ in configs] == ["path/00", "path/01", "path/02"]
    for (_, q), x in zip(configs, [0.5, 0.55, 0.6], strict=True):
        np.testing.assert_allclose(
            robot.frame_position(q, robot.frames.end_effector), [x, 0, 0.2], atol=1e-9
        )


def test_the_fig_2_13_path_gives_20_named_configurations(tmp_path):
    spec = StudySpec.from_toml(
        _write(tmp_path, BASE.replace('poses = ["fig_2_13"]', 'trajectory = "fig_2_13"'))
    )
    configs = spec.configurations.resolve(spec.robot.build())
    assert len(configs) == 20
    assert configs[0][0] == "fig_2_13/00" and configs[-1][0] == "fig_2_13/19"


# -- malformed files: each case marks the expected line with "#!" ----------------------------


def _replace(old: str, new: str) -> str:
    assert old in BASE
    return BASE.replace(old, new)


MALFORMED = {
    "unknown table": (BASE + "[hardwar] #!\nmin_time_constant = 0.005\n", "hardwar"),
    "unknown key": (_replace('name = "t"', 'name = "t"\nnmae = "x" #!'), "study.nmae"),
    "unknown structure key": (
        _replace('type = "admittance"', 'type = "admittance"\ngian = 1 #!'),
        "structures[0].gian",
    ),
    "unknown grid key": (
        _replace("points = 3}\ntime", "points = 3, step = 2} #!\ntime"),
        "structures[0].gain.step",
    ),
    "string for an integer": (
        _replace("max = 0.3, points = 3}", 'max = 0.3, points = "3"} #!'),
        "structures[0].gain.points",
    ),
    "float for an integer": (
        _replace("max = 0.3, points = 3}", "max = 0.3, points = 3.0} #!"),
        "structures[0].gain.points",
    ),
    "bool for a number": (
        _replace('name = "t"', 'name = "t"\namplification = true #!'),
        "study.amplification",
    ),
    "negative amplification": (
        _replace('name = "t"', 'name = "t"\namplification = -5 #!'),
        "study.amplification",
    ),
    "number for a string": (_replace('name = "t"', "name = 3 #!"), "study.name"),
    "missing grid": (
        _replace("[[structures]]", "[[structures]] #!").replace(
            "time_constant = {min = 0.005, max = 0.2, points = 3}\n", ""
        ),
        "structures[0].time_constant",
    ),
    "missing model": (
        _replace('[robot]\nmodel = "kuka_lwr4"', "[robot] #!\nstiffness = [1, 2]"),
        "robot.model",
    ),
    "unknown model": (_replace('model = "kuka_lwr4"', 'model = "kuka" #!'), "robot.model"),
    "urdf for the kuka": (
        _replace('model = "kuka_lwr4"', 'model = "kuka_lwr4"\nurdf = "<robot/>" #!'),
        "robot.urdf",
    ),
    "stiffness of the wrong length": (
        _replace('model = "kuka_lwr4"', 'model = "kuka_lwr4"\nstiffness = [1, 2, 3] #!'),
        "robot.stiffness",
    ),
    "negative damping": (
        _replace('model = "kuka_lwr4"', 'model = "kuka_lwr4"\ndamping = [1, 1, -1, 1, 1, 1, 1] #!'),
        "robot.damping[2]",
    ),
    "unknown structure": (_replace('type = "admittance"', 'type = "pid" #!'), "structures[0].type"),
    "unknown pose": (
        _replace('poses = ["fig_2_13"]', 'poses = ["nowhere"] #!'),
        "configurations.poses[0]",
    ),
    "pose listed twice": (
        _replace('poses = ["fig_2_13"]', 'poses = ["fig_2_13", "fig_2_13"] #!'),
        "configurations.poses",
    ),
    "unknown trajectory": (
        _replace('poses = ["fig_2_13"]', 'trajectory = "fig_9" #!'),
        "configurations.trajectory",
    ),
    "no configurations": (
        _replace('[configurations]\nposes = ["fig_2_13"]', "[configurations] #!"),
        "configurations",
    ),
    "joints of the wrong length": (
        _replace('poses = ["fig_2_13"]', "joints = {a = [0.1, 0.2]} #!"),
        "configurations.joints.a",
    ),
    "joints outside the limits": (
        _replace('poses = ["fig_2_13"]', "joints = {a = [0, 0, 0, 3.0, 0, 0, 0]} #!"),
        "configurations.joints.a",
    ),
    "unknown initial pose of a path": (
        _replace(
            'poses = ["fig_2_13"]',
            "path = {start = [0.5, 0, 0.2], end = [0.6, 0, 0.2], points = 3, "
            'initial_guess = "x"} #!',
        ),
        "configurations.path.initial_guess",
    ),
    "rotation not orthonormal": (
        _replace(
            'poses = ["fig_2_13"]',
            "[configurations.path]\nstart = [0.5, 0, 0.2]\nend = [0.6, 0, 0.2]\npoints = 3\n"
            'initial_guess = "fig_2_13"\nrotation = [[1, 0, 0], [0, 2, 0], [0, 0, 1]] #!',
        ),
        "configurations.path.rotation",
    ),
    "unknown axis": (_replace('axes = ["z"]', 'axes = ["z", "w"] #!'), "study.axes[1]"),
    "axis twice": (_replace('axes = ["z"]', 'axes = ["z", "z"] #!'), "study.axes"),
    "below the hardware limit": (
        _replace(
            "time_constant = {min = 0.005, max = 0.2, points = 3}",
            "time_constant = {min = 0.002, max = 0.2, points = 3} #!",
        ),
        "structures[0].time_constant.min",
    ),
    "log scale from zero": (
        _replace(
            "gain = {min = 0.001, max = 0.3, points = 3}",
            "gain = {min = 0.0, max = 0.3, points = 3} #!",
        ),
        "structures[0].gain.min",
    ),
    "max below min": (
        _replace(
            "gain = {min = 0.001, max = 0.3, points = 3}",
            "gain = {min = 0.5, max = 0.3, points = 3} #!",
        ),
        "structures[0].gain.max",
    ),
    "one point, two values": (
        _replace(
            "gain = {min = 0.001, max = 0.3, points = 3}",
            "gain = {min = 0.001, max = 0.3, points = 1} #!",
        ),
        "structures[0].gain.points",
    ),
    "two structures named alike": (
        BASE + '[[structures]] #!\ntype = "admittance"\n'
        "gain = {min = 0.001, max = 0.3, points = 3}\n"
        "time_constant = {min = 0.005, max = 0.2, points = 3}\n",
        "structures[1].name",
    ),
    "lead/lag pole beyond the hardware limit": (
        BASE + '[[structures]]\ntype = "lead_lag"\ngain = {min = 0.001, max = 0.3, points = 3}\n'
        "zero = {min = 1, max = 10, points = 3}\npole = {min = 1, max = 500, points = 3} #!\n",
        "structures[1].pole.max",
    ),
    "PI that reaches zero": (
        BASE
        + '[[structures]]\ntype = "pi"\nkp = {min = 0, max = 1, points = 3, scale = "linear"}\n'
        'ki = {min = 0, max = 1, points = 3, scale = "linear"} #!\n',
        "structures[1].ki.min",
    ),
    "no structures": (
        "structures = [] #!\n" + BASE[: BASE.index("[[structures]]")],
        "structures",
    ),
    "structures not tables": (
        "structures = 3 #!\n" + BASE[: BASE.index("[[structures]]")],
        "structures",
    ),
    "weights of the wrong length": (BASE + "[cost]\nweights = [1, 1] #!\n", "cost.weights"),
    "zero weights": (BASE + "[cost]\nweights = [0, 0, 0] #!\n", "cost.weights"),
    "weights not numbers": (BASE + '[cost]\nweights = [1, "a", 1] #!\n', "cost.weights[1]"),
    "unknown normalization": (BASE + '[cost]\nnormalization = "global" #!\n', "cost.normalization"),
    "frequency band reversed": (
        BASE + "[cost]\nfrequency = {min = 10, max = 1, points = 20} #!\n",
        "cost.frequency.max",
    ),
    "one ITAE sample": (BASE + "[cost]\nitae_samples = 1 #!\n", "cost.itae_samples"),
    "unknown ITAE reference": (
        BASE + '[cost]\nitae_reference = "ramp" #!\n',
        "cost.itae_reference",
    ),
    "box low above high": (
        BASE + "[uncertainty.operator]\nm = [4, 1] #!\nc = [0, 1]\nk = [0, 1]\n",
        "uncertainty.operator.m",
    ),
    "box missing a range": (
        BASE + "[uncertainty.environment] #!\nm = [0.1, 1]\nc = [50, 300]\n",
        "uncertainty.environment.k",
    ),
    "unknown preset": (
        BASE + '[uncertainty.environment]\npreset = "wall" #!\n',
        "uncertainty.environment.preset",
    ),
    "unknown search": (BASE + '[margin]\nsearch = "exhaustive" #!\n', "margin.search"),
    "extend not a bool": (BASE + "[margin]\nextend = 1 #!\n", "margin.extend"),
    "zoom of one": (BASE + "[refinement]\nlevels = 1\nzoom = 1 #!\n", "refinement.zoom"),
    "negative levels": (BASE + "[refinement]\nlevels = -1 #!\n", "refinement.levels"),
    "chunk of zero": (BASE + "[execution]\nchunk_size = 0 #!\n", "execution.chunk_size"),
    "hardware limit zero": (
        BASE + "[hardware]\nmin_time_constant = 0 #!\n",
        "hardware.min_time_constant",
    ),
    "error after a multi-line string": (
        _replace(
            'name = "t"',
            'name = "t"\ndescription = """\n[fake]\nx = 1\n"""\nbogus = 1 #!',
        ),
        "study.bogus",
    ),
    "syntax: unterminated string": (_replace('name = "t"', 'name = "t #!'), "name"),
    "syntax: key defined twice": (_replace('name = "t"', 'name = "t"\nname = "u" #!'), "name"),
}


@pytest.mark.parametrize("case", list(MALFORMED), ids=list(MALFORMED))
def test_a_malformed_file_names_the_field_and_its_line(tmp_path, case):
    text, field = MALFORMED[case]
    marked = [i + 1 for i, line in enumerate(text.split("\n")) if "#!" in line]
    assert len(marked) == 1
    line = marked[0]
    path = _write(tmp_path, text)
    with pytest.raises(StudySpecError) as info:
        StudySpec.from_toml(path)
    err = info.value
    assert isinstance(err, CompliantError) and isinstance(err, ValueError)
    assert err.field == field, str(err)
    assert err.line == line, str(err)
    assert str(err).startswith(f"{path}:{line}: {field}: "), str(err)


@pytest.mark.parametrize(
    ("text", "field", "message"),
    [
        (
            _replace("gain = {", "gian = {"),
            "structures[0].gian",
            "unknown field; did you mean 'gain'?",
        ),
        (_replace('name = "t"', 'nmae = "t"'), "study.nmae", "unknown field; did you mean 'name'?"),
        (
            BASE + "[execution]\nchunk_sise = 4\n",
            "execution.chunk_sise",
            "unknown field; did you mean 'chunk_size'?",
        ),
    ],
    ids=["a required key misspelt", "an optional key misspelt", "an execution key misspelt"],
)
def test_a_misspelt_key_is_named_as_unknown_with_the_nearest_known_key(
    tmp_path, text, field, message
):
    with pytest.raises(StudySpecError) as info:
        StudySpec.from_toml(_write(tmp_path, text))
    assert info.value.field == field
    assert info.value.reason == message


def test_a_study_above_the_parameter_set_limit_is_refused_with_its_size_and_time(tmp_path):
    # 1 configuration × 1 axis × 3,000 × 3,000 sets × 2 levels = 18 M sets.
    big = BASE.replace("points = 3}", "points = 3000}") + "[refinement]\nlevels = 1\n"
    with pytest.raises(StudySpecError) as info:
        StudySpec.from_toml(_write(tmp_path, big))
    assert info.value.field == "execution.parameter_set_limit"
    assert "18,000,000 parameter sets" in info.value.reason
    assert re.search(r"about [\d.]+ h on the \d+ cores", info.value.reason)
    assert "parameter_set_limit = 18000000 if that is intended" in info.value.reason
    intended = StudySpec.from_toml(
        _write(tmp_path, big + "[execution]\nparameter_set_limit = 18000000\n", "ok.toml")
    )
    assert intended.parameter_sets == 18_000_000
    assert intended.digest == dataclasses.replace(intended, parameter_set_limit=10**9).digest


def test_a_missing_top_level_table_is_named_without_a_line(tmp_path):
    path = _write(tmp_path, _replace('[robot]\nmodel = "kuka_lwr4"\n', ""))
    with pytest.raises(StudySpecError) as info:
        StudySpec.from_toml(path)
    assert info.value.field == "robot" and info.value.line is None
    assert str(info.value) == f"{path}: robot: is required (missing)"


def test_an_unreadable_file_is_a_spec_error(tmp_path):
    with pytest.raises(StudySpecError, match="cannot read the study file"):
        StudySpec.from_toml(tmp_path / "absent.toml")


def test_a_missing_urdf_file_names_the_field(tmp_path):
    text = _replace('model = "kuka_lwr4"', 'model = "urdf"\nurdf = "absent.urdf"')
    with pytest.raises(StudySpecError) as info:
        StudySpec.from_toml(_write(tmp_path, text))
    assert info.value.field == "robot.urdf" and info.value.line == 7


def test_a_urdf_frame_that_does_not_exist_names_the_frames(tmp_path):
    (tmp_path / "arm.urdf").write_text(four_dof_urdf(), encoding="utf-8")
    text = _replace(
        'model = "kuka_lwr4"',
        'model = "urdf"\nurdf = "arm.urdf"\nstiffness = [1, 1, 1, 1]\ndamping = [0, 0, 0, 0]\n'
        "rotor_inertia = [1, 1, 1, 1]\n"
        "gains = {KP = [1, 1, 1, 1], KD = [0, 0, 0, 0], KT = [0, 0, 0, 0], KS = [0, 0, 0, 0]}\n"
        'frames = {operator = "nowhere", end_effector = "ee_sensor", wrist_center = "wrist"}',
    ).replace('poses = ["fig_2_13"]', "joints = {a = [0, 0, 0, 0]}")
    with pytest.raises(StudySpecError) as info:
        StudySpec.from_toml(_write(tmp_path, text))
    assert info.value.field == "robot.frames" and info.value.line == 12


# -- the objects built in Python -------------------------------------------------------------


def _admittance(name="", **kw):
    grids = {
        "gain": ParameterGrid(min=1e-3, max=0.3, points=3),
        "time_constant": ParameterGrid(min=0.005, max=0.2, points=3),
    }
    grids.update(kw)
    return StructureSpec(type="admittance", grids=grids, name=name)


@pytest.mark.parametrize(
    ("build", "field"),
    [
        (lambda: ParameterGrid(min=1, max=2, points=2.5), "points"),
        (lambda: ParameterGrid(min=True, max=2, points=2), "min"),
        (lambda: ParameterGrid(min=1, max=2, points=2, scale="cubic"), "scale"),
        (lambda: ParameterGrid(min=1, max=1, points=3), "points"),
        (lambda: FrequencyGrid(min=0, max=1, points=5), "min"),
        (lambda: StructureSpec(type="admittance", grids={}), "gain"),
        (lambda: _admittance(zero=ParameterGrid(min=1, max=2, points=2)), "zero"),
        (lambda: StructureSpec(type="admittance", grids={"gain": 1, "time_constant": 2}), "gain"),
        (lambda: RobotSpec(model="urdf"), "urdf"),
        (lambda: ConfigurationsSpec(), ""),
        (lambda: ConfigurationsSpec(poses="fig_2_13"), "poses"),
        (
            lambda: StudySpec(
                robot=RobotSpec(),
                configurations=ConfigurationsSpec(poses=("fig_2_13",)),
                structures=(),
            ),
            "structures",
        ),
        (
            lambda: StudySpec(
                robot=RobotSpec(),
                configurations=ConfigurationsSpec(poses=("fig_2_13",)),
                structures=(_admittance(),),
                axes=("rx",),
            ),
            "study.axes[0]",
        ),
    ],
)
def test_objects_built_in_python_are_validated(build, field):
    with pytest.raises(StudySpecError) as info:
        build()
    assert (info.value.field or "") == field
    assert info.value.line is None


def test_a_spec_built_in_python_writes_a_file_that_reads_back():
    spec = StudySpec(
        robot=RobotSpec(),
        configurations=ConfigurationsSpec(poses=("stiff",), joints={"zero": (0.0,) * 7}),
        structures=(_admittance(), _admittance(name="other")),
        axes=("y", "z"),
        description='quotes " and newlines\n and # and [brackets]',
    )
    again = StudySpec.from_text(spec.to_toml())
    assert again == spec
    assert spec.toml_text == spec.to_toml()
    assert dataclasses.replace(spec, chunk_size=3).digest != spec.digest


def test_grids_zoom_inside_their_range():
    g = ParameterGrid(min=1e-3, max=1e-1, points=5)
    np.testing.assert_allclose(g.values(), np.logspace(-3, -1, 5))
    z = g.zoomed(1e-2, 4.0)
    np.testing.assert_allclose(np.log10(z), np.linspace(-2.25, -1.75, 5))
    edge = g.zoomed(1e-3, 4.0)  # centred at the edge: shifted inside
    assert edge[0] == 1e-3 and np.isclose(np.log10(edge[-1]), -2.5)
    lin = ParameterGrid(min=0, max=10, points=3, scale="linear")
    np.testing.assert_allclose(lin.zoomed(10.0, 2.0), [5.0, 7.5, 10.0])


# -- the line scanner and the writer ----------------------------------------------------------

_keys = st.text(alphabet='ab_-. x"#=[', min_size=1, max_size=5)
_scalars = st.one_of(
    st.integers(-1000, 1000),
    st.floats(allow_nan=False, allow_infinity=False, width=64),
    st.booleans(),
    st.text(alphabet="ab \"\\\n#[]={},'é", max_size=8),
)
_values = st.one_of(_scalars, st.lists(_scalars, max_size=3))


@st.composite
def _documents(draw):
    tables = draw(st.dictionaries(_keys, st.dictionaries(_keys, _values, max_size=4), max_size=3))
    doc = {name: dict(table) for name, table in tables.items()}
    arrays = draw(st.lists(st.dictionaries(_keys, _values, min_size=1, max_size=3), max_size=2))
    if arrays:
        doc["arr"] = arrays
    return doc


def _leaf_paths(value, path=()):
    if isinstance(value, dict):
        for k, v in value.items():
            yield (*path, k)
            yield from _leaf_paths(v, (*path, k))
    elif isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
        for i, v in enumerate(value):
            yield (*path, i)
            yield from _leaf_paths(v, (*path, i))


@settings(max_examples=60, deadline=None)
@given(_documents())
def test_written_documents_read_back_and_every_key_has_its_line(doc):
    text = dump_toml(doc)
    assert tomllib.loads(text) == doc
    lines = key_lines(text)
    rows = text.split("\n")
    for path in _leaf_paths(doc):
        assert path in lines, path
        last = path[-1]
        if isinstance(last, str):
            from compliant.study._reader import _key

            assert _key(last) in rows[lines[path] - 1], (path, rows[lines[path] - 1])


def test_paths_format_and_parse():
    path = ("structures", 0, "gain", "points")
    assert format_path(path) == "structures[0].gain.points"
    assert parse_path(format_path(path)) == path
    assert parse_path("") == ()


def test_quoted_keys_with_escapes_have_their_lines():
    text = '[a]\n"k\\u00e9y" = 1\n"x\\"y" = 2\ns = """\nmulti \\\nline"""\n\'lit.key\' = 3\n'
    assert tomllib.loads(text)["a"] == {"kéy": 1, 'x"y': 2, "s": "multi line", "lit.key": 3}
    lines = key_lines(text)
    assert lines[("a", "kéy")] == 2 and lines[("a", 'x"y')] == 3
    assert lines[("a", "s")] == 4 and lines[("a", "lit.key")] == 7
