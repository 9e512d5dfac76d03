"""Hostile inputs (issue 16): degenerate records, bad values in files, settings a record cannot serve, messages
that must name the input. Each is exit 2 with a message naming it, or a correct result; none is a traceback or a
silent success. The manual's "Bad input" table is written from the catalogue (bad_input_cases.toml) that the
command-line cases here take their exit codes and words from."""

from pathlib import Path

import bad_input_catalogue as catalogue
import numpy as np
import pandas as pd
import pytest

from mrptmd.base.errors import InputError
from mrptmd.cli import main
from mrptmd.validation.building.controllers import StftController
from mrptmd.validation.building.records import MIN_DURATION_S, MIN_SAMPLES, Record, RecordFormatError, load_file


def _columns(path: Path, acceleration, dt=0.01) -> Path:
    t = np.arange(len(acceleration)) * dt
    path.write_text("".join(f"{ti:.4f} {ai:.6f}\n" for ti, ai in zip(t, acceleration, strict=True)))
    return path


def _wave(n, dt=0.01):
    return 0.1 * np.sin(2 * np.pi * 2.0 * np.arange(n) * dt)


# --- degenerate records, refused at the door -------------------------------------------------------------------


@pytest.mark.parametrize(
    ("acceleration", "dt", "message"),
    [
        (np.zeros(500), 0.01, "no motion: the acceleration is all zero"),
        (np.full(500, 0.1), 0.01, "no motion: the acceleration is constant at 0.1 g"),
        (_wave(3), 0.01, "3 samples over 0.02 s: too short"),
        (_wave(MIN_SAMPLES - 1, dt=0.05), 0.05, f"{MIN_SAMPLES - 1} samples"),
        (_wave(150), 0.01, "150 samples over 1.49 s: too short for a record"),
    ],
)
def test_a_degenerate_record_is_refused_naming_the_file(tmp_path, acceleration, dt, message):
    path = _columns(tmp_path / "motion.txt", acceleration, dt)
    with pytest.raises(RecordFormatError, match=message) as caught:
        load_file(path)
    assert str(path) in str(caught.value)


def test_the_shortest_record_allowed_loads(tmp_path):
    n = int(MIN_DURATION_S / 0.01) + 1
    record = load_file(_columns(tmp_path / "motion.txt", _wave(n)))
    assert record.acceleration_g.size == n and record.duration == pytest.approx(MIN_DURATION_S)


@catalogue.parametrize("record-three-samples-validate")
def test_validate_refuses_a_three_sample_record_before_any_work(records_folder, tmp_path, case):
    outcome = catalogue.run(case, tmp_path, records_folder)
    catalogue.check(case, outcome)
    assert "--window" not in outcome.err and not (tmp_path / "out").exists()


@catalogue.parametrize("record-all-zero", "record-shorter-than-the-default-window")
def test_seismic_refuses_an_all_zero_record_and_a_window_longer_than_the_record(records_folder, tmp_path, case):
    outcome = catalogue.run(case, tmp_path, records_folder)
    catalogue.check(case, outcome)
    if case.id == "record-shorter-than-the-default-window":  # 0.595 s of model time: enough for a run with no window
        folder = str(outcome.values["records"])
        assert main(["seismic", "--record", "mexico", "--records", folder, "--mode", "passive_off"]) == 0


# --- one degenerate motion never breaks a study ------------------------------------------------------------------


def test_a_zero_reference_gives_nan_indices_and_never_divides_by_zero(some_records, building_p):
    from mrptmd.validation.building import simulation

    run = simulation.simulate(some_records["elcentro"], "no_tmd", building_p)
    reference = dict.fromkeys(simulation.INDICES, 0.0)
    rows = {q: v for q, floor, v in simulation.metric_rows(run, building_p, reference) if q.startswith("J_")}
    assert len(rows) == len(simulation.INDICES) and all(np.isnan(v) for v in rows.values())
    assert simulation.index_ratio(2.0, 4.0) == 0.5 and np.isnan(simulation.index_ratio(1.0, float("nan")))


def test_a_task_on_a_motionless_record_or_with_a_bug_is_one_failed_row(tmp_path, monkeypatch):
    from mrptmd.validation.ensemble import tasks as ensemble_tasks
    from mrptmd.validation.ensemble.config import Task, Variant

    still = Record("still", "all zero", tmp_path / "still.txt", 0.01, np.zeros(400))  # past the door, as from Python
    monkeypatch.setattr(ensemble_tasks, "motion_record", lambda *_: still)
    task = Task(tmp_path / "still.txt", 1.0, "no_tmd", Variant("as derived"), "0" * 64)
    row = ensemble_tasks.run(task, {})
    assert list(row["status"]) == ["failed"] and "Ohtori indices are undefined" in row["reason"].iloc[0]

    def bug(*_args, **_kwargs):
        raise KeyError("boom")

    monkeypatch.setattr(ensemble_tasks.simulation, "simulate", bug)
    row = ensemble_tasks.run(task, {})
    assert list(row["status"]) == ["failed"] and row["reason"].iloc[0].startswith("internal error (KeyError")


# --- controller settings ---------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("settings", "message"),
    [
        ({"saturation_hz": (4.6, 2.3)}, "saturation_hz = (4.6, 2.3): need 0 <= low < high"),
        ({"saturation_hz": (-1.0, 2.0)}, "saturation_hz = (-1.0, 2.0): need 0 <= low < high"),
        ({"band_hz": (1, 2, 3)}, "band_hz = (1, 2, 3): a pair [low, high]"),
        ({"band_hz": 5}, "band_hz = 5: a pair"),
        ({"window_s": "a"}, "window_s = 'a': must be a finite number > 0 s"),
        ({"window_s": True}, "window_s = true: must be a finite number"),
        ({"hop_s": "a"}, "hop_s = 'a': must be a finite number"),
        ({"initial_current_a": "x"}, "initial_current_a = 'x': must be a number in [0, 3] A"),
        ({"delay_s": (1,)}, "delay_s = (1,): must be a finite number >= 0 s"),
    ],
)
def test_controller_settings_are_checked_by_type_and_range(settings, message):
    with pytest.raises(InputError, match=message.replace("(", r"\(").replace(")", r"\)").replace("[", r"\[")):
        StftController(**settings)


def test_controller_settings_a_record_cannot_serve_are_refused():
    dt, samples = 0.005, 1560  # El Centro in model time: Nyquist 100 Hz, 7.795 s
    StftController().check_record(dt, samples, "record elcentro")
    for settings, message in (
        ({"band_hz": (1.0, 500.0)}, "above the Nyquist frequency 100 Hz of record elcentro"),
        ({"window_s": 9.0}, "window_s = 9 s: longer than record elcentro (7.795 s of model time)"),
        ({"band_hz": (1.1, 1.2)}, "holds no frequency bin of the window_s = 1 s window (bins every 1 Hz)"),
        ({"delay_s": 8.0}, "delay_s = 8 s: longer than record elcentro"),
    ):
        with pytest.raises(InputError, match=message.replace("(", r"\(").replace(")", r"\)")):
            StftController(**settings).check_record(dt, samples, "record elcentro")


@catalogue.parametrize(
    "file-window-longer-than-the-record",
    "file-band-above-nyquist",
    "file-band-between-two-bins",
    "file-amplitude-*",
)
def test_a_file_setting_is_blamed_on_the_file_key_not_the_option(records_folder, tmp_path, case):
    outcome = catalogue.run(case, tmp_path, records_folder)
    catalogue.check(case, outcome)
    assert "--window" not in outcome.err and "--amplitude" not in outcome.err


# --- bad values in files ---------------------------------------------------------------------------------------

FAMILY = '[[families]]\nsite = "firm"\n'


@catalogue.parametrize("study-value-*")
def test_a_bad_value_in_a_study_file_exits_2_naming_the_key(tmp_path, case):
    outcome = catalogue.run(case, tmp_path)
    catalogue.check(case, outcome)
    assert f"{outcome.values['file']}: " in outcome.err, outcome.err
    assert "internal error" not in outcome.err and not (tmp_path / "out").exists()


def test_a_study_file_with_a_byte_order_mark_is_read(tmp_path):
    """A parameter file's mark, and a Latin-1 file, are rows of the catalogue (``params-byte-order-mark``)."""
    from mrptmd.validation.ensemble.config import load_study

    study = tmp_path / "bom_study.toml"
    study.write_bytes(b"\xef\xbb\xbf" + FAMILY.encode())
    assert load_study(study).families[0]["site"] == "firm"


# --- synthetic sites -------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"pga_g": "a"}, "pga_g = 'a' must be a finite number"),
        ({"site_damping": True}, "site_damping = True must be a finite number"),
        ({"duration_s": 1.0, "rise_s": 0.5, "strong_end_s": 0.8}, "a motion needs at least 2 s"),
        ({"pga_g": 50.0}, "pga_g = 50.0 above the records' limit of 10 g"),
    ],
)
def test_sites_are_checked_by_type_and_against_the_records_minimum(change, message):
    from dataclasses import replace

    from mrptmd.validation.building.synthetic_motions import SITES

    with pytest.raises(InputError, match=message):
        replace(SITES["firm"], **change)


# --- the study report ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("controllers", [["passive_off"], ["stft"], ["passive_off", "stft"]])
def test_the_study_report_works_with_one_controller(tmp_path, capsys, controllers):
    rows = []
    metrics = [("peak_disp_mm", "5"), ("rms_disp_mm", "5"), ("max_peak_drift_ratio", "all")]
    metrics += [("J_peak_drift_ratio", "all"), ("J_peak_base_shear", "all")]
    for motion, pga in (("a", 0.1), ("b", 0.4)):
        for controller in controllers:
            for quantity, floor in metrics:
                rows.append(
                    {
                        "task_id": motion + controller,
                        "motion": motion,
                        "source": "record",
                        "scale": 1.0,
                        "pga_g": pga,
                        "controller": controller,
                        "variant": "v",
                        "quantity": quantity,
                        "floor": floor,
                        "value": 0.5,
                        "status": "ok",
                        "reason": "",
                    }
                )
    (tmp_path / "results").mkdir()
    pd.DataFrame(rows).to_parquet(tmp_path / "results" / "part-00000.parquet")
    config = tmp_path / "s.toml"
    config.write_text(FAMILY)
    assert main(["study", "--config", str(config), "--out", str(tmp_path), "--report"]) == 0, capsys.readouterr().err
    assert (tmp_path / "report" / "figures" / "reductions.png").stat().st_size > 1000
