"""The study runner: config checking, task ids, a two-worker in-process Dask cluster, resume, failures, report."""

import io
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from mrptmd.cli import main
from mrptmd.reports import study_report
from mrptmd.validation.building import synthetic_motions
from mrptmd.validation.building.records import load_file
from mrptmd.validation.ensemble import statistics
from mrptmd.validation.ensemble import tasks as ensemble_tasks
from mrptmd.validation.ensemble.config import Ahead, StudyConfigError, load_study, motion_files, tasks
from mrptmd.validation.ensemble.dataset import read_results
from mrptmd.validation.ensemble.runner import run_study

CONFIG = """
[study]
records = "{records}"
scales = [0.5, 1.0]
controllers = ["passive_off", "passive_on", "stft"]
chunk_size = 4

[[families]]
site = "firm"
count = 1
seed = 5
"""


@pytest.fixture
def records_subset(tmp_path, records_folder):
    folder = tmp_path / "records"
    folder.mkdir()
    (folder / "elcentro_1940_ns.dat").write_bytes((records_folder / "elcentro_1940_ns.dat").read_bytes())
    return folder


@pytest.fixture
def config_path(tmp_path, records_subset):
    path = tmp_path / "study.toml"
    path.write_text(CONFIG.format(records=records_subset))
    return path


@pytest.fixture(scope="module")
def client():
    from distributed import Client, LocalCluster

    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None)
    with Client(cluster) as c:
        yield c
    cluster.close()


def test_config_problems_are_reported_together(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(
        '[study]\nscales = [0.0, 1.0]\ncontrollers = ["stf", "passive:7"]\nchunk = 3\n'
        '[[families]]\nsite = "swamp"\n[[variants]]\nname = "x"\ndevice = { k_t = -1.0 }\n'
    )
    with pytest.raises(StudyConfigError) as caught:
        load_study(path)
    text = str(caught.value)
    for piece in (
        "scales = [0.0, 1.0]: 0.0 out of range",
        "'stf'",
        "passive:7",
        "chunk: unknown key; did you mean chunk_size",
        "swamp",
        "k_t",
    ):
        assert piece in text


def test_task_ids_name_the_work_and_not_the_order(config_path, tmp_path):
    config = load_study(config_path)
    files = motion_files(config, tmp_path / "motions")
    first = [t.id for t in tasks(config, files)]
    again = [t.id for t in tasks(config, list(reversed(files)))]
    assert len(first) == 2 * 2 * 3 and len(set(first)) == len(first) and set(first) == set(again)


def test_a_study_runs_on_two_workers_resumes_and_records_failures(config_path, tmp_path, client, monkeypatch):
    config = load_study(config_path)
    out = tmp_path / "out"
    log = []
    first = run_study(config, out, client=client, max_tasks=5, log=log.append, progress_stream=io.StringIO())
    assert (first.tasks_total, first.tasks_run, first.workers) == (12, 5, 2)
    assert len(list((out / "results").glob("part-*.parquet"))) == 2  # chunks of 4: one full, one at the end

    real = ensemble_tasks.simulation.simulate

    def broken_for_stft(record, mode, *args, **kwargs):
        if mode == "semi_active":
            raise FloatingPointError("the semi_active simulation diverged (a test)")
        return real(record, mode, *args, **kwargs)

    monkeypatch.setattr(ensemble_tasks.simulation, "simulate", broken_for_stft)
    second = run_study(config, out, client=client, log=log.append, progress_stream=io.StringIO())
    assert (second.tasks_skipped, second.tasks_run) == (5, 7)
    results = read_results(out)
    per_task = results.drop_duplicates("task_id")
    assert len(per_task) == 12 and set(per_task["task_id"]) == {
        t.id for t in tasks(config, motion_files(config, out / "motions"))
    }
    failed = per_task[per_task["status"] == "failed"]
    assert set(failed["controller"]) <= {"stft"} and len(failed) == second.tasks_failed > 0
    assert failed["reason"].str.contains("diverged").all()

    monkeypatch.setattr(ensemble_tasks.simulation, "simulate", real)
    third = run_study(config, out, client=client, retry_failed=True, log=log.append, progress_stream=io.StringIO())
    assert third.tasks_run == len(failed) and third.tasks_failed == 0
    ok = read_results(out)
    ok = ok[ok["status"] == "ok"]
    assert ok.drop_duplicates("task_id").shape[0] == 12
    row = ok[(ok["controller"] == "passive_off") & (ok["quantity"] == "J_peak_drift_ratio")]
    assert (row["value"] > 0).all() and np.isfinite(ok["value"]).all()
    assert (out / "study.toml").exists() and (out / "provenance.json").exists()

    html, _ = study_report.build_study_report(out, config.drift_threshold, log=lambda *_: None)
    for figure in ("reductions.png", "reduction_vs_pga.png", "fragility.png"):
        assert (html.parent / "figures" / figure).stat().st_size > 1000


def test_reductions_and_fragility_follow_from_the_rows():
    rows = []
    for motion, pga in (("a", 0.1), ("b", 0.4)):
        for controller, value in (("passive_off", 2.0), ("passive_on", 1.5)):
            base = {
                "task_id": motion + controller,
                "motion": motion,
                "source": "record",
                "scale": 1.0,
                "pga_g": pga,
                "controller": controller,
                "variant": "v",
                "status": "ok",
                "reason": "",
            }
            rows.append({**base, "quantity": "rms_disp_mm", "floor": "5", "value": value})
            rows.append(
                {**base, "quantity": "max_peak_drift_ratio", "floor": "all", "value": 0.02 if pga > 0.2 else 0.001}
            )
    results = pd.DataFrame(rows)
    red, baseline = statistics.reductions(results)
    assert baseline == "passive_off"
    rms = red[red["metric"] == "5th-floor RMS displacement"]
    np.testing.assert_allclose(rms["reduction_pct"], 25.0)
    curves = statistics.study_fragility(results, threshold=0.01)
    # one scale: per controller, one of the two motions exceeds, at the median of their scaled PGAs
    assert set(curves["system"]) == {"passive_off", "passive_on"} and (curves["factor"] == 1.0).all()
    assert (curves["share_exceeding"] == 0.5).all() and (curves["exceeding"] == 1).all()
    np.testing.assert_allclose(curves["pga_g"], 0.25)
    two_variants = pd.concat([results, results.assign(variant="w", task_id=results["task_id"] + "w")])
    red, _ = statistics.reductions(two_variants)
    assert set(red["group"]) == {"passive_on | v", "passive_on | w"}


def test_study_cli_refuses_bad_input_with_exit_2(tmp_path, capsys):
    assert main(["study", "--config", str(tmp_path / "missing.toml")]) == 2
    assert "does not exist" in capsys.readouterr().err
    path = tmp_path / "s.toml"
    path.write_text('[[families]]\nsite = "soft"\ncount = 1\n')
    assert main(["study", "--config", str(path), "--workers", "0"]) == 2
    assert "--workers 0" in capsys.readouterr().err
    assert main(["study", "--config", str(path), "--out", str(tmp_path / "none"), "--report"]) == 2
    assert "run the study first" in capsys.readouterr().err
    empty = tmp_path / "empty"
    empty.mkdir()
    no_motions = tmp_path / "no_motions.toml"
    no_motions.write_text(f'[study]\nrecords = "{empty}"\n')
    assert main(["study", "--config", str(no_motions), "--out", str(tmp_path / "o")]) == 2
    assert "no motions" in capsys.readouterr().err
    a_file = tmp_path / "a_file"
    a_file.write_text("")
    assert main(["study", "--config", str(path), "--out", str(a_file)]) == 2
    assert "is a file" in capsys.readouterr().err


def test_examples_run_at_a_small_size(examples):
    """Every example as a user runs it, `python examples/X.py --small --out DIR` (started as the session began)."""
    root = Path(__file__).resolve().parents[2] / "examples"
    assert set(examples) == {p.name for p in root.glob("[a-z]*.py")} and len(examples) >= 4
    for name, job in examples.items():
        code, output = job.result(timeout=300)
        assert code == 0, f"{name}: {output[-2000:]}"
        assert any(p.suffix == ".png" for p in job.out.rglob("*.png")), name


def test_variants_change_the_device_and_the_building(tmp_path, records_subset):
    path = tmp_path / "variants.toml"
    path.write_text(
        f'[study]\nrecords = "{records_subset}"\ncontrollers = ["passive_on"]\n'
        '[[variants]]\nname = "as derived"\n'
        '[[variants]]\nname = "soft damper, damped frame"\nbuilding = { zeta_1 = 0.05 }\n'
        'form = { name = "torque_scale", kappa = 0.2, torque_offset_nm = 0.1 }\n'
    )
    config = load_study(path)
    work = tasks(config, motion_files(config, tmp_path / "motions"))
    assert [t.variant.name for t in work] == ["as derived", "soft damper, damped frame"]
    rows = [ensemble_tasks.run(t, config.building) for t in work]
    assert all((r["status"] == "ok").all() for r in rows)
    rms = [r[(r["quantity"] == "rms_disp_mm") & (r["floor"] == "5")]["value"].iloc[0] for r in rows]
    assert rms[1] < 0.8 * rms[0]  # a softer damper and a more damped frame: a smaller response


def test_a_bad_record_fails_its_tasks_and_not_the_study(tmp_path, records_subset, client):
    (records_subset / "broken.AT2").write_text("not\na\nPEER\nfile\n1 2 3\n")
    path = tmp_path / "s.toml"
    path.write_text(f'[study]\nrecords = "{records_subset}"\ncontrollers = ["passive_off"]\n')
    config = load_study(path)
    log = []
    result = run_study(config, tmp_path / "out", client=client, log=log.append, progress_stream=io.StringIO())
    assert (result.tasks_run, result.tasks_failed) == (2, 1)
    rows = read_results(tmp_path / "out").drop_duplicates("task_id").set_index("motion")
    assert rows.loc["broken.AT2", "status"] == "failed" and "UNITS OF G" in rows.loc["broken.AT2", "reason"]
    assert rows.loc["elcentro_1940_ns.dat", "status"] == "ok"
    assert any("broken.AT2" in line for line in log)


def test_amplitude_aware_tasks_fit_their_law_from_the_map_they_are_given(tmp_path, records_subset, fallback_map):
    path = tmp_path / "aware.toml"
    path.write_text(f'[study]\nrecords = "{records_subset}"\ncontrollers = ["amplitude_aware"]\n')
    config = load_study(path)
    (task,) = tasks(config, motion_files(config, tmp_path / "motions"))
    without = ensemble_tasks.run(task, config.building)
    assert without["status"].iloc[0] == "failed" and "needs a resonance map" in without["reason"].iloc[0]
    rows = ensemble_tasks.run(task, config.building, fallback_map.to_csv(index=False))
    assert (rows["status"] == "ok").all()
    median = rows[rows["quantity"] == "median_current_A"]["value"].iloc[0]
    assert 0.0 <= median < 1.8  # at building amplitudes the law asks for less than the 10 mm passive-on setting


def test_each_variant_gets_the_resonance_map_of_its_own_device(tmp_path, monkeypatch, fallback_map):
    from mrptmd.validation.ensemble.runner import _law_maps
    from mrptmd.validation.studies import controller_study

    monkeypatch.setattr(controller_study, "FALLBACK_MAP", ((0.0, 3.0), (10.0,)))  # small: the point is whose map it is
    path = tmp_path / "maps.toml"
    path.write_text(
        '[study]\ncontrollers = ["amplitude_aware"]\n[[families]]\nsite = "firm"\n'
        '[[variants]]\nname = "derived"\n'
        '[[variants]]\nname = "weak"\nform = { name = "torque_scale", kappa = 0.2, torque_offset_nm = 0.05 }\n'
    )
    maps = _law_maps(load_study(path), log=lambda *_: None)
    assert set(maps) == {"derived", "weak"}
    tables = {name: pd.read_csv(io.StringIO(csv)) for name, csv in maps.items()}
    at_3a = {
        name: t[(t["current_A"] == 3.0) & (t["definition"] == "absolute")]["resonance_hz"].max()
        for name, t in tables.items()
    }
    assert at_3a["weak"] < at_3a["derived"]  # a weaker damper is softer at full current
    nominal = fallback_map[(fallback_map["amplitude_mm"] == 10.0) & (fallback_map["definition"] == "absolute")]
    assert at_3a["derived"] == pytest.approx(nominal.set_index("current_A").loc[3.0, "resonance_hz"], abs=0.01 + 1e-9)


# -- synthetic motions made lazily, by their tasks ---------------------------------------------------------------


def test_a_large_family_makes_only_the_motions_of_the_tasks_that_run(tmp_path, client):
    """count = 10000 with max_tasks 1: one motion file, in seconds (it used to write 10000 files first); a resumed
    study computes the same ids, and each run adds the motions of its own tasks only."""
    import time

    path = tmp_path / "big.toml"
    path.write_text(
        '[study]\ncontrollers = ["passive_off"]\nscales = [1.0]\n[[families]]\nsite = "firm"\ncount = 10000\nseed = 5\n'
    )
    config = load_study(path)
    out = tmp_path / "out"
    started = time.perf_counter()
    first = run_study(config, out, client=client, max_tasks=1, log=lambda *_: None, progress_stream=io.StringIO())
    seconds = time.perf_counter() - started
    assert (first.tasks_total, first.tasks_run, first.tasks_failed) == (10000, 1, 0)
    assert sorted(p.name for p in (out / "motions").iterdir()) == ["firm_000.txt"]  # no temporary file left
    assert seconds < 20, seconds
    reference = synthetic_motions.write_family(tmp_path / "reference", synthetic_motions.SITES["firm"], 2, 5)
    assert (out / "motions" / "firm_000.txt").read_bytes() == reference[0].read_bytes()

    again = load_study(path)
    ids = [t.id for t in tasks(again, motion_files(again, out / "motions"))]
    assert set(read_results(out)["task_id"]) == {ids[0]}
    second = run_study(again, out, client=client, max_tasks=1, log=lambda *_: None, progress_stream=io.StringIO())
    assert (second.tasks_skipped, second.tasks_run) == (1, 1)
    assert sorted(p.name for p in (out / "motions").iterdir()) == ["firm_000.txt", "firm_001.txt"]
    assert (out / "motions" / "firm_001.txt").read_bytes() == reference[1].read_bytes()
    assert set(read_results(out)["task_id"]) == set(ids[:2])


def test_a_synthetic_task_is_known_by_its_generator_inputs_and_writes_the_family_file(tmp_path):
    site = synthetic_motions.SITES["firm"]
    spec = synthetic_motions.family(tmp_path / "lazy", site, 3, 7)[2]
    assert not (tmp_path / "lazy").exists()  # nothing made to name it
    assert spec.sha256 == synthetic_motions.family(tmp_path / "other", site, 3, 7)[2].sha256
    make = synthetic_motions.SyntheticMotion
    others = [make(site, 8, 2, spec.folder), make(site, 7, 1, spec.folder)]
    changed = synthetic_motions.Site(**{**vars(site), "pga_g": 0.3})
    others.append(make(changed, 7, 2, spec.folder))
    assert len({spec.sha256, *(o.sha256 for o in others)}) == 4
    written = spec.write()
    (family_file,) = synthetic_motions.write_family(tmp_path / "family", site, 3, 7)[2:]
    assert written.name == family_file.name and written.read_bytes() == family_file.read_bytes()
    for name in synthetic_motions.SITES:  # the prebuild's time step is the one the worker reads from the file
        motion = synthetic_motions.family(tmp_path / name, synthetic_motions.SITES[name], 1, 0)[0]
        assert load_file(motion.write()).dt == motion.dt


def test_progress_before_the_first_task_comes_every_tenth():
    stream = io.StringIO()
    ahead = Ahead("computing task ids", 100, stream, quiet_s=0.0)
    for _ in range(100):
        ahead.step()
    lines = stream.getvalue().splitlines()
    assert len(lines) == 11 and lines[-1].startswith("[study] computing task ids: 100/100 (100 %)"), lines
    quiet = io.StringIO()
    fast = Ahead("reading record files", 5, quiet)  # done within the first second: nothing to say
    for _ in range(5):
        fast.step()
    assert quiet.getvalue() == ""
