"""The benchmark harness: medians over repeats and ratios against the case's baseline (no speed asserted)."""

import itertools
from pathlib import Path

import numpy as np
import pytest

from mrptmd.bench import harness


def test_time_call_warms_up_then_reports_the_median_of_the_repeats(monkeypatch):
    clock = itertools.count(0.0, 0.5)  # each perf_counter call advances half a second
    monkeypatch.setattr(harness.time, "perf_counter", lambda: next(clock))
    calls = []
    timing = harness.time_call(lambda: calls.append(1) or len(calls), repeat=5, warmup=2)
    assert len(calls) == 7 and timing.result == 7
    assert timing.median_s == timing.min_s == timing.max_s == pytest.approx(0.5)


def test_ratios_are_against_the_baseline_of_the_same_case():
    table = harness.Table(log=lambda *_: None)
    table.add("sweep", "fast", "n", harness.Timing(0.5, 0.4, 0.6, None), 1e-4)
    table.add("sweep", "slow", "n", harness.Timing(10.0, 9.0, 11.0, None), 1e-5, baseline=True)
    table.add("alone", "only", "n", harness.Timing(2.0, 2.0, 2.0, None))
    frame = table.frame()
    assert tuple(frame.columns[: len(harness.COLUMNS)]) == harness.COLUMNS
    ratios = dict(zip(frame["implementation"], frame["ratio_vs_baseline"], strict=True))
    assert ratios["fast"] == pytest.approx(20.0) and ratios["slow"] == 1.0
    assert ratios["only"] != ratios["only"]  # NaN: no baseline in that case


@pytest.mark.parametrize("repeat", ["0", "51", "-3"])
def test_a_repeat_outside_its_bound_is_refused_before_anything_runs(repeat, tmp_path, capsys):
    from mrptmd.cli import main

    assert main(["bench", "--repeat", repeat, "--out", str(tmp_path / "out")]) == 2
    assert f"--repeat {repeat}: allowed 1-50" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_a_bad_record_is_refused_before_any_case_is_timed(tmp_path, records_folder, monkeypatch, capsys):
    import shutil
    import time

    from mrptmd.bench import cases
    from mrptmd.cli import main

    folder = tmp_path / "records"
    shutil.copytree(records_folder, folder)
    (folder / "mexico_sct_1985_ns_ew_v.txt").write_text("not a record\n")
    timed = []
    monkeypatch.setattr(cases, "device_cases", lambda *args: timed.append(args))
    out = tmp_path / "out"
    out.mkdir()
    (out / "bench.csv").write_text("an earlier run\n")
    started = time.perf_counter()
    assert main(["bench", "--records", str(folder), "--out", str(out), "--quick"]) == 2
    assert time.perf_counter() - started < 10 and timed == []
    assert "mexico_sct_1985_ns_ew_v.txt" in capsys.readouterr().err
    assert (out / "bench.csv").read_text() == "an earlier run\n" and sorted(p.name for p in out.iterdir()) == [
        ".mrptmd-output.json",
        "bench.csv",
    ]


def test_outputs_replace_the_earlier_ones_only_when_all_are_written(tmp_path, monkeypatch):
    from mrptmd.bench import cases

    out = tmp_path / "out"
    out.mkdir()
    for name in cases.OUTPUTS:
        (out / name).write_text("an earlier run\n")
    one_case = harness.Timing(1.0, 1.0, 1.0, None)
    monkeypatch.setattr(cases, "device_cases", lambda table, *_: table.add("case", "one", "n", one_case))
    monkeypatch.setattr(cases, "design_cases", lambda *_: None)
    monkeypatch.setattr(cases, "law_step_cases", lambda *_: None)
    monkeypatch.setattr(cases, "law_cases", lambda *_: None)  # its own test below; here only the outputs' swap

    def interrupted(folder, *_args):
        (folder / "scaling.csv").write_text("half")
        raise KeyboardInterrupt

    monkeypatch.setattr(cases, "scaling", interrupted)
    with pytest.raises(KeyboardInterrupt):
        cases.run(out, None, repeat=1, quick=True, commands=False, log=lambda *_: None)
    assert {p.name: p.read_text() for p in out.iterdir()} == dict.fromkeys(cases.OUTPUTS, "an earlier run\n")


def test_setup_runs_before_every_run_and_is_not_timed(monkeypatch):
    clock = itertools.count(0.0, 0.5)
    monkeypatch.setattr(harness.time, "perf_counter", lambda: next(clock))
    events = []
    timing = harness.time_call(lambda: events.append("run"), repeat=3, warmup=1, setup=lambda: events.append("setup"))
    assert events == ["setup", "run"] * 4
    assert timing.median_s == pytest.approx(0.5)  # one clock step per run: setup read no clock


def test_the_design_bench_searches_the_example_config_with_only_its_population_changed(tmp_path):
    from dataclasses import fields

    from mrptmd.bench import cases
    from mrptmd.validation.design.config import load_design

    path = tmp_path / "bench_design.toml"
    path.write_text(cases.DESIGN_CONFIG.format(population=cases.DESIGN_POPULATION))
    ours, example = load_design(path), load_design(Path(__file__).resolve().parents[2] / "examples" / "design.toml")
    assert ours.population == cases.DESIGN_POPULATION > cases.QUICK_DESIGN_POPULATION == example.population
    for field in fields(example):
        if field.name not in ("path", "population"):
            assert getattr(ours, field.name) == getattr(example, field.name), field.name


def test_the_design_bench_times_the_loop_beside_the_workers_and_closes_its_cluster():
    import multiprocessing

    from mrptmd.bench import cases

    before = set(multiprocessing.active_children())
    table = harness.Table(log=lambda *_: None)
    passive_only = cases.DESIGN_CONFIG.replace('["passive", "amplitude_aware"]', '["passive"]')  # cheap candidates
    cases.design_cases(
        table, repeat=1, quick=True, log=lambda *_: None, config_text=passive_only, population=2, worker_counts=(2,)
    )
    frame = table.frame()
    loop, workers = "evaluate in a loop, one process (no Dask)", "Dask LocalCluster, 2 workers"
    assert list(frame["implementation"]) == [loop, workers]
    assert list(frame["size"]) == ["2 candidates x 3 motions"] * 2
    assert (frame["max_error"] == 0.0).all() and (frame["evals_per_s"] > 0).all()
    # Each row's ratio is the first row's (the baseline's) median over its own: the table's arithmetic, row by row.
    expected = frame["median_s"].iloc[0] / frame["median_s"]
    assert np.allclose(frame["ratio_vs_baseline"], expected, rtol=1e-12) and (frame["median_s"] > 0).all()
    assert frame["startup_s"].iloc[1:].gt(0).all() and frame["warmup_s"].iloc[1:].gt(0).all()
    assert frame["fresh"].eq(cases.DESIGN_FRESH).all() and (frame["evaluate_s"] > 0).all()
    assert set(multiprocessing.active_children()) <= before  # every worker process ended


def test_the_generation_devices_are_seeded_buildable_and_inside_the_design_bounds():
    from mrptmd.bench import cases
    from mrptmd.validation.design.space import COIL_GAP_M, DEVICE_VARIABLES, VARIABLES, allowed_gears

    devices = cases.generation_devices(12)
    assert devices == cases.generation_devices(12) != cases.generation_devices(12, seed=cases.LAW_SEED + 1)
    for device in devices:
        drawn = [n for n in DEVICE_VARIABLES if n != "c_GB"]  # the gearbox's own damping kept
        assert all(VARIABLES[n].low <= device[n] <= VARIABLES[n].high for n in drawn) and "c_GB" not in device
        assert device["r_o"] - device["r_i"] >= COIL_GAP_M and (device["N_S"], device["N_R"]) in allowed_gears()


def test_the_law_bench_times_the_loop_beside_the_batches_with_the_same_answers(monkeypatch):
    from mrptmd.bench import cases

    once = harness.time_call  # no warm-up run: the answers, not the timings, are checked here
    monkeypatch.setattr(cases, "time_call", lambda function, repeat, **_: once(function, repeat, warmup=0))
    table = harness.Table(log=lambda *_: None)
    cases.law_cases(table, repeat=1, quick=True, log=lambda *_: None, count=2, grid=((0.0, 1.0, 2.0, 3.0), (2.0, 10.0)))
    frame = table.frame()
    assert list(frame["implementation"]) == [
        "law_for_device in a loop (amplitude by amplitude)",
        "laws_for_devices, one device a call",
        "laws_for_devices, the generation in one call",
    ]
    assert (frame["max_error"] == 0.0).all() and (frame["law_max_diff_a"] == 0.0).all()
    assert frame["ratio_vs_baseline"].iloc[0] == 1.0 and (frame["laws_per_s"] > 0).all()


def test_the_law_step_bench_times_the_buffered_law_beside_the_array_path_with_equal_runs():
    from mrptmd.bench import cases

    table = harness.Table(log=lambda *_: None)
    cases.law_step_cases(table, repeat=1, quick=True, log=lambda *_: None)
    frame = table.frame()
    assert list(frame["implementation"]) == ["one number a call, buffered", "every call through arrays (before)"]
    assert frame["max_error"].iloc[0] == 0.0  # the same run to the bit, whichever path the law is asked through
    assert frame["ratio_vs_baseline"].iloc[1] == 1.0 and frame["size"].iloc[0] == "3000 samples"


def test_the_posterior_bench_times_one_point_at_a_time_beside_the_batch_with_equal_likelihoods(records_folder):
    from mrptmd.bench import cases

    table = harness.Table(log=lambda *_: None)
    cases.posterior_cases(table, records_folder, repeat=1, quick=True, log=lambda *_: None)
    frame = table.frame()
    assert list(frame["implementation"]) == ["one point at a time, no rig cache", "one batched call (rig and building)"]
    assert frame["max_error"].iloc[1] < 1e-9  # the batch is the same likelihood, not an approximation of it
    assert (frame["evaluations_per_s"] > 0).all() and frame["size"].iloc[0] == f"{cases.QUICK_POSTERIOR_POINTS} points"


@pytest.mark.skipif(
    __import__("shutil").which("cc") is None, reason="no C compiler (cc): the exported step cannot be built"
)
def test_the_rths_step_case_times_the_exported_c_beside_the_python_step_and_agrees_with_it():
    from mrptmd.bench import cases

    table = harness.Table(log=lambda *_: None)
    cases.rths_step_cases(table, repeat=1, log=lambda *_: None)
    frame = table.frame().set_index("implementation")
    assert list(frame.index) == [
        "exported C, its harness (cc -O2)",
        "Python: CasADi Function (VM), buffered",
        "Python: the same step compiled, buffered",
    ]
    assert (frame["max_error"] < 1e-9).all() and (frame["step_us"] > 0).all()
    assert frame.loc["Python: CasADi Function (VM), buffered", "ratio_vs_baseline"] == 1.0
    assert np.allclose(frame["budget_share"], frame["median_s"] * 4096)
