"""The command line: version, the report command, and one-line errors with exit code 2."""

from __future__ import annotations

import pytest

from compliant import __version__
from compliant.cli import main


def test_version(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["--version"])
    assert exit_.value.code == 0
    assert capsys.readouterr().out.strip() == f"compliant {__version__}"


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["report", "--out", "{tmp}/missing"], "compliant report: error: output directory"),
        (["report", "--out", "{tmp}"], "compliant report: error: "),
        (["reproduce", "kazerooni", "--out", "{tmp}/file.txt"], "compliant reproduce: error: "),
        (["study", "show", "{tmp}"], "compliant study show: error: "),
    ],
)
def test_errors_are_one_line_with_exit_code_2(tmp_path, capsys, argv, expected):
    (tmp_path / "file.txt").write_text("not a directory")
    code = main([a.format(tmp=tmp_path) for a in argv])
    err = capsys.readouterr().err
    assert code == 2
    assert err.startswith(expected)
    assert err.count("\n") == 1 and "Traceback" not in err


def test_report_writes_the_page_of_a_study_summary_one_level_down(tmp_path, capsys):
    folder = tmp_path / "study" / "summary"
    folder.mkdir(parents=True)
    (folder / "summary.md").write_text("# Study\n\n| a | ok |\n|---|---|\n| 1 | yes |\n")
    assert main(["report", "--out", str(tmp_path)]) == 0
    page = (tmp_path / "report.html").read_text(encoding="utf-8")
    assert capsys.readouterr().out.strip() == str(tmp_path / "report.html")
    assert 'id="study-summary"' in page and 'class="pass"' in page


def test_simulate_impact_prints_the_classified_outcome(capsys):
    assert main(["simulate", "impact", "--gain", "0.0115", "--surface", "rubber"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("β_o/c_v = 0.0115 on rubber: ")
    assert any(word in out for word in ("settled", "sustained oscillation", "divergent"))


JOINTS = """stiffness = [14960, 14960, 8500, 8500, 8500, 3230, 3230]
damping = [7.3, 7.7, 3.1, 3.1, 0.42, 0.21, 0.078]
rotor_inertia = [3.1, 3.0, 2.01, 1.92, 0.776, 0.391, 0.399]
wrist_center = "lwr_wrist_center"
"""


def _robot_files(tmp_path, joints=JOINTS):
    from compliant.robots.kuka_lwr4 import kuka_lwr4_urdf

    (tmp_path / "arm.urdf").write_text(kuka_lwr4_urdf(), encoding="utf-8")
    (tmp_path / "joints.toml").write_text(joints, encoding="utf-8")
    return ["analyze", str(tmp_path / "arm.urdf"), "--joints", str(tmp_path / "joints.toml"),
            "--handle", "lwr_operator_sensor", "--tool", "lwr_ee_sensor"]  # fmt: skip


def test_analyze_reports_checks_indices_and_the_certified_margin(tmp_path, capsys):
    argv = [*_robot_files(tmp_path), "--q", "0,0.5,0,-1.4,0,1.2,0", "--out", str(tmp_path / "f")]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "joint gains designed by pole placement" in out
    assert "(positive definite)" in out
    assert "C_beta = " in out and "C_I = " in out
    assert "Certified over every frequency" in out
    assert sorted(p.name for p in (tmp_path / "f").iterdir()) == [
        "margin.png", "nyquist.png", "twoport.png"
    ]  # fmt: skip


@pytest.mark.parametrize(
    ("joints", "q", "message"),
    [
        (JOINTS.replace("damping", "dumping"), "0,0,0,0,0,0,0", "unknown fields ['dumping']"),
        (JOINTS, "0,zero", "--q must be comma-separated"),
        (JOINTS, "0,0.5,0", "q must have shape (7,)"),
    ],
)
def test_analyze_input_errors_are_one_line(tmp_path, capsys, joints, q, message):
    assert main([*_robot_files(tmp_path, joints), "--q", q]) == 2
    err = capsys.readouterr().err
    assert err.startswith("compliant analyze: error: ") and message in err
    assert err.count("\n") == 1
