"""Running a small study (``tests/tiny_study.py``): results, reuse of a store, refusal of another
study's store, the command line, Table 2.1 and the gain schedule. Executors, kill and resume
and damaged units: ``test_study_integrity.py``.
"""

from __future__ import annotations

import dataclasses
import io
import re
import shutil

import numpy as np
import pandas as pd
import pytest

from compliant.cli import main
from compliant.controllers import Admittance
from compliant.errors import ScheduleError, StudyIncompleteError, StudyStoreError
from compliant.robust import robust_stability_margin
from compliant.study import (
    GainSchedule,
    LocalExecutor,
    ResultsStore,
    StudyResults,
    StudySpec,
    controller_comparison,
    evaluated_time_constant,
    fit_gain_schedule,
    grid_edges,
    ranking_statement,
    run_study,
    verify_gain_schedule,
)
from compliant.study.results import FLAGS
from compliant.twoport import TwoPort
from compliant.twoport.indices import global_cost
from tests.tiny_study import PLANNED_UNITS, TINY, assert_same_results

# -- the results ----------------------------------------------------------------------------


def test_a_run_evaluates_every_unit_and_reports_progress(reference):
    run, text = reference
    assert (run.reused, run.computed) == (0, run.units)
    assert run.units == len(list((run.store / "units").glob("*.npz")))
    assert f"level 0: {PLANNED_UNITS[0]} units, 0 reused from the store" in text
    n1 = PLANNED_UNITS[1]
    assert re.search(rf"level 1: {n1}/{n1} units, [0-9.]+ units/s, elapsed \S+, ETA \S+", text)
    assert re.search(r"level 0 margins, round 1: \d+ units", text)
    assert run.unit_seconds.shape == (run.units,) and np.all(run.unit_seconds > 0)
    # Every set once in a full or costs unit; each set a pruned evaluation decided once in a
    # screening unit (decided there) or, left open there, once more in a margin unit.
    evaluated = sum(int((ds.evaluated == 1).sum()) for dss in run.results.datasets.values()
                    for ds in dss)  # fmt: skip
    kind = np.array([key.split("-")[-1][0] for key in run.unit_keys])
    assert run.unit_sizes[np.isin(kind, ["k", "c"])].sum() == 2 * 2 * (36 + 8)
    screen = [np.load(run.store / "units" / f"{k}.npz") for k in run.unit_keys[kind == "s"]]
    decided = sum(int(u["evaluated"].sum()) for u in screen)
    certified = int(run.unit_sizes[kind == "m"].sum())
    assert 0 < certified <= run.unit_sizes[kind == "s"].sum() - decided
    assert evaluated - 36 == decided + certified
    assert set(run.stage_seconds) == {
        "configurations",
        "level 0",
        "level 0 margins",
        "level 1",
        "level 1 margins",
        "assembly",
    }


def test_the_datasets_are_labelled(reference, spec_path):
    run, _ = reference
    spec = run.results.spec
    ds = run.results.dataset("admittance")
    assert ds.sizes == {"configuration": 2, "axis": 1, "gain": 6, "time_constant": 6, "joint": 7}
    assert list(ds.configuration.values) == ["fig_2_13", "stiff"]
    np.testing.assert_array_equal(ds.gain, spec.structures[0].grids["gain"].values())
    assert ds.gain.attrs["units"] == "m/(N·s)" and ds.time_constant.attrs["units"] == "s"
    for name in FLAGS:
        assert ds[name].dtype == np.int8
        assert set(np.unique(ds[name].values)) <= {-1, 0, 1}
        assert ds[name].attrs["flag_meanings"] == "not_evaluated false true"
    # The mapped block (first configuration) in full; the other sets say which had a margin.
    assert np.all(ds.evaluated.sel(configuration="fig_2_13").values == 1)
    assert set(np.unique(ds.evaluated.values)) <= {0, 1}
    skipped = ds.evaluated.values == 0
    assert np.all(ds.nominal_stable.values[skipped] == -1)
    coded = (*FLAGS, "capped_by", "verdict")
    for level in run.results.datasets["admittance"]:
        for name, variable in level.data_vars.items():
            # Every variable has units, or is a flag or code with its meanings.
            assert "units" in variable.attrs or (
                name in coded and "flag_meanings" in variable.attrs
            ), name
    assert ds.compliance.attrs["units"] == "m/N"
    attrs = ds.verdict.attrs
    meaning = dict(zip(attrs["flag_values"], attrs["flag_meanings"].split(), strict=True))
    verdicts = {meaning[v] for v in np.unique(ds.verdict.values)}
    assert verdicts <= {
        "complementary_stable",
        "not_complementary_stable",
        "nominally_unstable",
        "not_evaluated_its_costs_cannot_beat_a_verified_optimum",
    }
    np.testing.assert_array_equal(
        ds.complementary_stable.values == 1,
        ds.verdict.values == {m: v for v, m in meaning.items()}["complementary_stable"],
    )
    assert ds.attrs["spec_toml"] == spec_path.read_text(encoding="utf-8")
    assert ds.attrs["spec_digest"] == spec.digest
    robot = spec.robot.build()
    q = ds.joint_angles.sel(configuration="stiff").values
    assert float(ds.compliance.sel(configuration="stiff", axis="z")) == pytest.approx(
        robot.cartesian_compliance(q)[2, 2]
    )
    fine = run.results.dataset("admittance", level=1)
    assert fine.sizes["gain_index"] == 6 and fine.gain.dims == (
        "configuration",
        "axis",
        "gain_index",
    )


def test_admissible_sets_are_the_certified_complementary_stable_ones(reference):
    for level, ds in enumerate(reference[0].results.datasets["admittance"]):
        verified = (
            (ds.nominal_stable == 1) & (ds.certified == 1) & (ds.margin_lower >= 1.0)
        ).values
        np.testing.assert_array_equal(ds.complementary_stable.values == 1, verified)
        assert np.all(np.isnan(ds.global_cost.values[~verified]))
        assert np.all(np.isfinite(ds.global_cost.values[verified]))
        assert verified.any() and (level > 0 or not verified.all())


def _flat(ds, c, name):
    return ds[name].values[c, 0].ravel()


def _grid_values(ds, c, names):
    """The parameter sets of one configuration of a level, flattened in C order."""
    level = int(ds.attrs["level"])
    axes = [ds[k].values if level == 0 else ds[k].values[c, 0] for k in names]
    return [m.ravel() for m in np.meshgrid(*axes, indexing="ij")]


def test_the_optimum_is_the_least_global_cost_over_admissible_sets(reference):
    run, _ = reference
    spec = run.results.spec
    robot = spec.robot.build()
    for c, config in enumerate(run.results.dataset("admittance").configuration.values):
        # eqs. 2.26 and 2.30–2.31 over both structures and both levels, by the indices module
        blocks = [
            (s.name, level, ds)
            for s in spec.structures
            for level, ds in enumerate(run.results.datasets[s.name])
        ]
        costs = {k: [_flat(ds, c, k) for *_, ds in blocks] for k in ("C_beta", "C_T", "C_I")}
        valid = [_flat(ds, c, "complementary_stable") == 1 for *_, ds in blocks]
        totals = global_cost(costs["C_beta"], costs["C_T"], costs["C_I"], spec.cost.weights, valid)
        for s in spec.structures:
            mine = [
                (level, ds, t)
                for (n, level, ds), t in zip(blocks, totals, strict=True)
                if n == s.name
            ]
            best = min(
                (
                    (t[i], level, ds, i)
                    for level, ds, t in mine
                    if np.any(np.isfinite(t))  # a pruned block may hold no verified set
                    for i in [int(np.nanargmin(t))]
                ),
                key=lambda x: x[0],
            )
            total, level, ds, i = best
            row = run.results.optimum.query(
                f"configuration == '{config}' and structure == '{s.name}'"
            ).iloc[0]
            assert row.global_cost == pytest.approx(total, rel=1e-12)
            assert row.level == level
            values = _grid_values(ds, c, list(s.grids))
            assert [row[k] for k in s.grids] == [v[i] for v in values]
            assert row.margin_lower >= 1.0
            assert row.n_ranked == sum(
                int(v.sum()) for (n, *_), v in zip(blocks, valid, strict=True) if n == s.name
            )
        # The admittance optimum is complementary stable by an independent margin call.
        row = run.results.optimum.query(
            f"configuration == '{config}' and structure == 'admittance'"
        ).iloc[0]
        q = run.results.dataset("admittance").joint_angles.values[c]
        regulator = Admittance(gain=row.gain, time_constant=row.time_constant)
        m = robust_stability_margin(
            TwoPort.from_robot(robot, q, regulator_o=regulator),
            spec.operator,
            spec.environment,
            omega=spec.margin_omega,
            axis="z",
        )
        assert m.complementary_stable and m.certified and m.lower >= 1.0
        assert m.margin == pytest.approx(row.margin, rel=1e-5)


def test_the_refined_grid_is_centred_on_the_level_0_optimum(reference):
    run, _ = reference
    spec = run.results.spec
    coarse = {s.name: run.results.datasets[s.name][0] for s in spec.structures}
    for c in range(2):
        # Level 1 is planned from level 0 alone, normalized across the structures.
        names = list(coarse)
        totals = global_cost(
            *([_flat(coarse[n], c, k) for n in names] for k in ("C_beta", "C_T", "C_I")),
            spec.cost.weights,
            [_flat(coarse[n], c, "complementary_stable") == 1 for n in names],
        )
        for name, total in zip(names, totals, strict=True):
            s = spec.structure(name)
            i = int(np.nanargmin(total))
            centre = [v[i] for v in _grid_values(coarse[name], c, list(s.grids))]
            fine = run.results.datasets[name][1]
            for k, value in zip(s.grids, centre, strict=True):
                np.testing.assert_array_equal(
                    fine[k].values[c, 0], s.grids[k].zoomed(float(value), 4.0)
                )


def test_saved_results_load_identically(reference):
    run, _ = reference
    assert_same_results(StudyResults.load(run.store), run.results)


# -- resuming -------------------------------------------------------------------------------


def test_a_rerun_reuses_every_unit(reference, spec_path):
    run, _ = reference
    stream = io.StringIO()
    again = run_study(
        StudySpec.from_toml(spec_path), run.store, executor=LocalExecutor(1), progress=stream
    )
    assert (again.reused, again.computed) == (run.units, 0)
    n0 = PLANNED_UNITS[0]
    assert f"level 0: {n0} units, {n0} reused from the store" in stream.getvalue()
    assert_same_results(again.results, run.results)


def test_lost_units_are_recomputed_identically(reference, spec_path, tmp_path):
    run, _ = reference
    store = tmp_path / "copy"
    shutil.copytree(run.store, store)
    lost = sorted((store / "units").glob("*.npz"))[::7]
    for p in lost:
        p.unlink()
    again = run_study(
        StudySpec.from_toml(spec_path), store, executor=LocalExecutor(1), progress=None
    )
    assert (again.reused, again.computed) == (run.units - len(lost), len(lost))
    assert_same_results(again.results, run.results)


# -- refusals -------------------------------------------------------------------------------


def test_a_store_written_by_another_spec_is_refused(reference, tmp_path):
    run, _ = reference
    before = sorted(p.name for p in (run.store / "units").iterdir())
    other = StudySpec.from_text(TINY.replace("chunk_size = 6", "chunk_size = 4"))
    with pytest.raises(StudyStoreError, match="different study specification"):
        run_study(other, run.store, progress=None)
    assert sorted(p.name for p in (run.store / "units").iterdir()) == before


def test_a_directory_with_other_files_is_refused(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    with pytest.raises(StudyStoreError, match="not a study results store"):
        run_study(StudySpec.from_text(TINY), tmp_path, progress=None)


def test_a_store_in_use_is_refused(reference, spec_path):
    run, _ = reference
    with ResultsStore.lock(run.store), pytest.raises(StudyStoreError, match="another run is using"):
        run_study(StudySpec.from_toml(spec_path), run.store, progress=None)


def test_results_of_an_unfinished_run_are_refused(reference, tmp_path):
    run, _ = reference
    store = tmp_path / "partial"
    shutil.copytree(run.store, store)
    shutil.rmtree(store / "results")
    with pytest.raises(StudyIncompleteError, match=f"{run.units} finished units but no results"):
        StudyResults.load(store)


# -- command line ---------------------------------------------------------------------------


def test_show_prints_the_optimum_table(reference, capsys):
    run, _ = reference
    assert main(["study", "show", str(run.store)]) == 0
    out = capsys.readouterr().out
    assert "study 'tiny'" in out and "complementary-stable" in out
    for config in ("fig_2_13", "stiff"):
        row = run.results.optimum.query(f"configuration == '{config}'").iloc[0]
        line = next(s for s in out.splitlines() if s.strip().startswith(config))
        assert f"{row.gain:.4g}" in line and f"{row.global_cost:.4g}" in line


def test_the_command_line_reports_input_errors_in_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text(TINY.replace("points = 6}", 'points = "6"}', 1), encoding="utf-8")
    assert main(["study", "run", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert f"{bad}:14: structures[0].gain.points: must be an integer, got string" in err
    assert "Traceback" not in err
    assert not (tmp_path / "o").exists()
    assert main(["study", "show", str(tmp_path)]) == 2
    assert "not a study results store" in capsys.readouterr().err


# -- Table 2.1 and the gain schedule --------------------------------------------------------


def test_the_controller_comparison_ranks_the_structures(reference):
    run, _ = reference
    table = controller_comparison(run.results, "stiff", "z")
    assert list(table.index) == sorted(table.index, key=lambda n: table.loc[n, "global_cost"])
    assert set(table.index) == {"admittance", "lead_lag"}
    optimum = run.results.optimum.query("configuration == 'stiff'").set_index("structure")
    for name in table.index:  # the study is normalized across with w = [1, 1, 1] too
        assert table.loc[name, "global_cost"] == pytest.approx(optimum.loc[name, "global_cost"])
        assert table.loc[name, "C_I"] == optimum.loc[name, "C_I"]
    assert table.loc["admittance", "seed_global"] == 0.1606
    only_itae = controller_comparison(run.results, "stiff", "z", weights=(0, 0, 1))
    assert np.all(only_itae.C_I_norm == only_itae.global_cost)


def test_the_ranking_statement_names_order_swaps_and_their_criterion(reference):
    run, _ = reference
    table = controller_comparison(run.results, "stiff", "z")
    lines = ranking_statement(table)
    assert lines[0].startswith("- Ranking computed here") and lines[1].startswith("- Seed 000")
    names = list(table.index)
    assert lines[0].index(names[0]) < lines[0].index(names[1])
    # A made-up table in the seed's order, then with PI and admittance swapped.
    rows = {
        "lead_lag": (0.02, 0.0746, 0.001, 0.02, 0.0002),
        "admittance": (0.1, 0.1606, 0.04, 0.09, 0.00001),
        "pi": (0.3, 0.3527, 0.2, 0.08, 0.05),
    }
    made = pd.DataFrame(
        [(n, g, sg, b, t, i) for n, (g, sg, b, t, i) in rows.items()],
        columns=["structure", "global_cost", "seed_global", "C_beta_norm", "C_T_norm", "C_I_norm"],
    ).set_index("structure")
    assert ranking_statement(made)[-1] == "- The order is the seed's."
    made.loc["pi", ["global_cost", "C_beta_norm"]] = (0.05, 0.001)
    swap = ranking_statement(made.sort_values("global_cost"))
    assert len(swap) == 3 and "pi ranks before admittance" in swap[-1]
    assert swap[-1].endswith("pi gains most on the amplification C_β.")
    # The optimum at the end of a range is reported, a fixed parameter is not.
    edges = grid_edges(table, run.results.spec)
    for s in run.results.spec.structures:
        for name, grid in s.grids.items():
            value = table.loc[s.name, name]
            on_end = grid.points > 1 and (
                np.isclose(value, grid.min) or np.isclose(value, grid.max)
            )
            assert any(f"{s.name} optimum has {name} =" in e for e in edges) == on_end


def test_the_gain_schedule_is_fitted_saved_and_verified(reference, tmp_path):
    run, _ = reference
    schedule = fit_gain_schedule(run.results, axis="z")
    rows = run.results.optimum.query("structure == 'admittance'")
    assert schedule.r_squared == pytest.approx(1.0)  # two configurations: a line through both
    assert schedule.compliance_range == (rows.compliance.min(), rows.compliance.max())
    configs = run.results.spec.configurations.resolve(run.results.spec.robot.build())
    for name, q in configs:
        row = rows.query(f"configuration == '{name}'").iloc[0]
        reg = schedule.regulator_at(q)
        assert float(reg.gain) == pytest.approx(row.gain, rel=1e-9)
    loaded = GainSchedule.load(schedule.save(tmp_path / "schedule.json"))
    assert loaded == schedule
    both = fit_gain_schedule(run.results, axis="z", schedule_time_constant=True)
    for name, q in configs:
        row = rows.query(f"configuration == '{name}'").iloc[0]
        assert float(both.regulator_at(q).time_constant) == pytest.approx(row.time_constant)
    assert GainSchedule.load(both.save(tmp_path / "both.json")) == both
    with pytest.raises(ScheduleError, match="outside the schedule's range of validity"):
        schedule.regulator_at(np.zeros(7))  # stretched upwards: no compliance along z
    check = verify_gain_schedule(schedule, run.results.spec, configs)
    assert check.names == ("fig_2_13", "fig_2_13|stiff", "stiff")
    assert check.stable[0] and check.stable[2]  # the optima themselves are verified


def test_the_scheduled_time_constant_is_one_the_study_evaluated_everywhere(reference):
    run, _ = reference
    rows = run.results.optimum.query("structure == 'admittance'")
    taus = rows.time_constant.to_numpy()
    grid = run.results.spec.structure("admittance").grids["time_constant"]
    tau = fit_gain_schedule(run.results, axis="z").time_constant
    if np.all(taus == taus[0]):
        assert tau == taus[0]
    else:  # the level-0 value nearest the optima's median in log scale
        values = grid.values()
        assert tau in values
        centre = np.median(np.log10(taus))
        assert np.all(np.abs(np.log10(tau) - centre) <= np.abs(np.log10(values) - centre))
    assert evaluated_time_constant(grid, [0.02, 0.02]) == 0.02
    # Two optima that differ: their arithmetic median is evaluated nowhere.
    picked = evaluated_time_constant(grid, [0.115, 0.0138])
    assert picked in grid.values() and picked != pytest.approx(0.0644, rel=0.05)


def test_the_schedule_command_writes_a_verified_schedule(reference, tmp_path, capsys):
    run, _ = reference
    out = tmp_path / "schedule"
    assert main(["study", "schedule", str(run.store), "--out", str(out)]) == 0
    written = capsys.readouterr()
    assert "back-off" in written.err
    for name in ("schedule.json", "admittance_z_compliance.png", "summary.md"):
        assert (out / name).is_file() and str(out / name) in written.out
    loaded = GainSchedule.load(out / "schedule.json")
    expected = verify_gain_schedule(
        fit_gain_schedule(run.results, axis="z"),
        run.results.spec,
        ResultsStore.open(run.store).configurations,
    )
    assert loaded == expected.verified
    text = (out / "summary.md").read_text()
    assert text.startswith("# Gain schedule of study 'tiny'")
    assert "| fig_2_13\\|stiff |" in text and "- `admittance_z_compliance.png`" in text
    assert main(["study", "schedule", str(tmp_path), "--out", str(out)]) == 2
    assert "not a study results store" in capsys.readouterr().err


def test_a_schedule_that_is_too_high_is_backed_off(reference):
    run, _ = reference
    spec = run.results.spec
    configs = spec.configurations.resolve(spec.robot.build())
    fitted = fit_gain_schedule(run.results, axis="z")
    high = dataclasses.replace(fitted, slope=0.0, intercept=0.2, time_constant=0.005)
    check = verify_gain_schedule(high, spec, configs, between=False)
    assert not check.stable.any() and 0 < check.backoff < 1
    assert check.backoff == check.required.min()
    again = verify_gain_schedule(check.verified, spec, configs, between=False)
    assert again.stable.all() and again.backoff == 1.0


def test_a_malformed_schedule_file_is_refused(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": 1, "structure": "admittance"}')
    with pytest.raises(ScheduleError, match="not a readable gain schedule"):
        GainSchedule.load(bad)


def test_figures_are_drawn(reference, tmp_path):
    from compliant.study.figures import compliance_figure, map_figures

    run, _ = reference
    maps = map_figures(run.results, tmp_path, configuration="stiff")
    assert [p.name for p in maps] == [
        f"admittance_stiff_z_{k}.png" for k in ("margin", "C_beta", "C_T", "C_I", "global_cost")
    ]
    schedule = fit_gain_schedule(run.results)
    path = compliance_figure(run.results, tmp_path, schedule=schedule)
    assert all(p.stat().st_size > 10_000 for p in [*maps, path])
    with pytest.raises(ValueError, match="two parameters"):
        map_figures(run.results, tmp_path, configuration="stiff", structure="lead_lag")


def test_the_summary_states_the_optimum_and_embeds_its_figures(reference, tmp_path):
    import pandas as pd

    from compliant.report import write_report
    from compliant.study.summary import write_study_summary

    run, _ = reference
    written = write_study_summary(run.results, tmp_path / "study" / "summary")
    names = {p.name for p in written}
    assert {"summary.md", "optimum.csv"} <= names
    table = pd.read_csv(tmp_path / "study" / "summary" / "optimum.csv")
    pd.testing.assert_frame_equal(
        table[["configuration", "structure"]],
        run.results.optimum[["configuration", "structure"]].reset_index(drop=True),
    )
    text = (tmp_path / "study" / "summary" / "summary.md").read_text(encoding="utf-8")
    best = run.results.optimum.iloc[0]
    assert f"{best['global_cost']:.4g}" in text
    for png in (p for p in written if p.suffix == ".png"):
        assert f"- `{png.name}`" in text
    page = write_report(tmp_path).read_text(encoding="utf-8")
    assert page.count("<img") == sum(p.suffix == ".png" for p in written)
