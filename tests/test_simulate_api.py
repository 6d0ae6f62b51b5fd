"""The simulate package's report of every scenario."""

import compliant.simulate as simulate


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
