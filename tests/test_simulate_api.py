"""The simulate package's report of every scenario."""

import io

import compliant.simulate as simulate


def test_report_writes_figures_and_table(tmp_path):
    stream = io.StringIO()
    path = simulate.write_simulation_report(
        tmp_path,
        gains=(0.017,),
        surfaces=("rubber",),
        ablations=False,
        progress=stream,
        monte_carlo_samples=0,
        monte_carlo_gains=(0.033,),
    )
    lines = stream.getvalue().splitlines()
    assert len(lines) == 14 and lines[-1].startswith("simulation: 7/7 Monte Carlo")
    assert "done in" in lines[1] and "elapsed" in lines[-1]
    text = path.read_text(encoding="utf-8")
    assert "| 0.017 | rubber | settled |" in text
    assert "region 2 | 30.00 | 29.99" in text
    assert "Ablation" not in text  # the ablations have tests of their own
    assert "Largest stable contact stiffness of the sampled loop: 111.2 lbf/in" in text
    assert "the z-plane limit lies\ninside\nthat bracket" in text
    assert "| 0 | up to 57 |" in text and "| 200 | none |" in text
    # 0.033: the reported pair oscillates, its image on the box diverges; every vertex counted
    assert "| destabilizing | 1 | 0 | 1 | 0 | 0 |" in text
    assert "| destabilizing on the box | 1 | 0 | 0 | 1 | 0 |" in text
    assert "| vertex | 64 |" in text
    for name in (
        "fig_2_15_impacts.png",
        "fig_2_16_pull_off.png",
        "fig_6_13_impedance_vehicle.png",
        "fig_6_14_positioning_vehicle.png",
        "fig_6_16_table_wall.png",
    ):
        assert (tmp_path / name).stat().st_size > 10_000
