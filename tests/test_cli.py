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
