"""The command line: version, the report command, and one-line errors with exit code 2."""

from __future__ import annotations

from pathlib import Path

import numpy as np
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
    # the measured quantities and the rule are printed next to the label
    assert "\n  measured, pressing: F_o: r = " in out and ", σ " in out
    assert "\n  rule: bound = 5 % of the force scale; divergent: " in out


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
        "margin.png", "nyquist.png", "summary.md", "twoport.png"
    ]  # fmt: skip
    summary = (tmp_path / "f" / "summary.md").read_text()
    assert summary.startswith("# Robot analysis: arm.urdf") and "- `margin.png`" in summary
    # The folder goes into the report, given itself or its parent.
    for folder in (tmp_path / "f", tmp_path):
        assert main(["report", "--out", str(folder)]) == 0
        assert "Robot analysis: arm.urdf" in (folder / "report.html").read_text()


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


def test_analyze_takes_the_library_s_boxes_amplification_and_structures(tmp_path, capsys):
    base = [*_robot_files(tmp_path), "--q", "0,0.5,0,-1.4,0,1.2,0"]
    wide = "m=0.1:2,c=1:20,k=1:100"
    assert main([*base, "--structure", "pi", "--kp", "0.01", "--ki", "0.02",
                 "--operator", wide, "--amplification", "3"]) == 0  # fmt: skip
    out = capsys.readouterr().out
    assert "regulator PI (kp = 0.01, ki = 0.02), amplification 3" in out
    assert "operator UncertainImpedance(m=(0.1, 2.0), c=(1.0, 20.0), k=(1.0, 100.0)" in out
    assert main([*base, "--structure", "lead_lag", "--gain", "0.02", "--zero", "2",
                 "--pole", "20"]) == 0  # fmt: skip
    assert "regulator LeadLag (gain = 0.02, zero = 2, pole = 20)" in capsys.readouterr().out
    # A rotational axis needs rotational boxes, named in one line.
    assert main([*base, "--axis", "rx"]) == 2
    assert "axis 'rx' needs a rotational one" in capsys.readouterr().err
    rotational = "m=0.01:0.1,c=0.01:1,k=0.1:10"
    assert main([*base, "--axis", "rx", "--operator", rotational,
                 "--environment", "m=0.01:0.1,c=1:10,k=100:1000"]) == 0  # fmt: skip
    assert "motion='rotational'" in capsys.readouterr().out
    assert main([*base, "--operator", "m=1:2,c=3"]) == 2
    assert "m=LO:HI,c=LO:HI,k=LO:HI" in capsys.readouterr().err


def test_an_unknown_top_level_option_is_named(capsys):
    assert main(["--frobnicate"]) == 2
    assert "unknown option '--frobnicate'" in capsys.readouterr().err


def test_each_analyze_warning_is_printed_once_in_the_cli_s_words(tmp_path):
    """The stretched-up KUKA pose is singular: each warning appears once in the report, and not
    again as a raw Python warning with a source path (a real process, default warning filters)."""
    import os
    import subprocess
    import sys

    argv = [*_robot_files(tmp_path), "--q", "0,0,0,0,0,0,0"]
    env = {k: v for k, v in os.environ.items() if k != "PYTHONWARNINGS"} | {"MPLBACKEND": "Agg"}
    done = subprocess.run(
        [sys.executable, "-m", "compliant.cli", *argv], capture_output=True, text=True, env=env
    )
    text = done.stdout + done.stderr
    assert "Warning:" not in text and ".py:" not in text, done.stderr
    singular = [line for line in text.splitlines() if "is singular for" in line]
    assert len(singular) == 2  # the end-effector and the wrist-centre Jacobians, each once
    assert len({line.split("frame")[1] for line in singular}) == 2


def test_analyze_figures_explain_the_margin(tmp_path, monkeypatch):
    """A regulator with κ* < 1 (β_o/c_v = 0.1 on the KUKA at this pose): κ(ω) is drawn densely
    enough that its lowest point sits on the margin line, and the two-port's band covers ω*. A
    capped regulator: the margin figure says what limits it instead of staying blank."""
    import compliant.plotting.frequency as frequency
    from compliant.analyze import analyze_robot, load_joint_data

    figures = {}
    save = frequency.save_figure

    def keep(fig, path):
        figures[Path(path).name] = fig
        return save(fig, path)

    monkeypatch.setattr(frequency, "save_figure", keep)
    files = _robot_files(tmp_path)
    joints = load_joint_data(Path(files[3]))
    q = [0.0, 0.5, 0.0, -1.4, 0.0, 1.2, 0.0]
    kw = dict(handle="lwr_operator_sensor", tool="lwr_ee_sensor", out=tmp_path / "f")
    res = analyze_robot(Path(files[1]), joints, q, gain=0.1, time_constant=0.005, **kw).margin
    assert res.upper < 1 and res.capped_by == ""
    ax = figures["margin.png"].axes[0]
    kappa = ax.lines[0].get_ydata()
    assert np.nanmin(kappa) == pytest.approx(float(res.margin), rel=0.01)
    twoport = figures["twoport.png"].axes[0]
    assert max(twoport.lines[0].get_xdata()) >= float(res.critical_frequency)
    capped = analyze_robot(Path(files[1]), joints, q, gain=0.017, time_constant=0.005, **kw)
    assert capped.margin.capped_by == "mass"
    texts = " ".join(t.get_text() for t in figures["margin.png"].axes[0].texts)
    assert "is at least 1.05 at every frequency analysed" in texts and "mass" in texts
    for name in ("margin.png", "twoport.png", "nyquist.png"):
        assert not _overlapping_tick_labels(figures[name]), name
    # The check sees overlaps where there are some: 60 labelled ticks on a small axis.
    from matplotlib.figure import Figure

    crowded = Figure(figsize=(2, 2))
    ax = crowded.add_subplot()
    ax.set_xticks(np.arange(60))
    assert _overlapping_tick_labels(crowded)


def _overlapping_tick_labels(fig) -> list[tuple[str, str]]:
    """Pairs of visible tick labels of one axis whose drawn boxes overlap."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    renderer = canvas.get_renderer()
    pairs = []
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            labels = [
                t for t in axis.get_ticklabels(which="both") if t.get_visible() and t.get_text()
            ]
            boxes = [(t.get_text(), t.get_window_extent(renderer)) for t in labels]
            for i, (a, box_a) in enumerate(boxes):
                for b, box_b in boxes[i + 1 :]:
                    if box_a.overlaps(box_b):
                        pairs.append((a, b))
    return pairs


def test_analyze_help_states_every_default(capsys):
    with pytest.raises(SystemExit):
        main(["analyze", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    for expected in ("default: human", "default: stiff_environment", "default: 5",
                     "default: 0.017", "default: 0.005", "default: admittance", "default: z",
                     "else 8", "else 0.7", "else 0.5", "else 100"):  # fmt: skip
        assert expected in text, expected


def test_the_pole_placement_parameters_come_from_the_file_and_the_command_line(tmp_path, capsys):
    base = [*_robot_files(tmp_path), "--q", "0,0.5,0,-1.4,0,1.2,0"]

    def kp() -> str:
        out = capsys.readouterr().out
        return next(line for line in out.splitlines() if line.strip().startswith("KP ="))

    assert main(base) == 0
    default = kp()
    assert main([*base, "--slow-pair-hz", "4"]) == 0
    slower = kp()
    assert slower != default
    (tmp_path / "joints.toml").write_text(JOINTS + "[design]\nslow_pair_hz = 4\n")
    assert main(base) == 0
    assert kp() == slower


def test_simulate_montecarlo_prints_the_counts(capsys):
    """0.033 (margin < 1): the reported pair oscillates, its image on the box diverges."""
    args = ["simulate", "montecarlo", "--gain", "0.033", "--samples", "0", "--no-vertices"]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "robust margin 0.686" in out
    rows = [line.split() for line in out.splitlines() if line.startswith("destabilizing")]
    assert rows == [
        ["destabilizing", "1", "0", "1", "0", "0"],
        ["destabilizing", "on", "the", "box", "1", "0", "0", "1", "0"],
    ]
    assert main(["simulate", "montecarlo", "--samples", "-3"]) == 2
    assert "samples must be an integer >= 0" in capsys.readouterr().err
