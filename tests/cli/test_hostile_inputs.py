"""Hostile inputs (issue 16): degenerate records, bad values in files, settings a record cannot serve, messages
that must name the input. Each is exit 2 with a message naming it, or a correct result; none is a traceback or a
silent success. The manual's "Bad input" table (docs/bad_input.md) lists them."""

import shutil
from pathlib import Path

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


def _records_with(shared: Path, tmp_path: Path, mexico_lines: int | None = None, zero=False) -> Path:
    folder = tmp_path / "records"
    folder.mkdir(parents=True)
    for name in ("elcentro_1940_ns.dat", "northridge_1994_newhall_360.AT2"):
        shutil.copyfile(shared / name, folder / name)
    lines = (shared / "mexico_sct_1985_ns_ew_v.txt").read_text().splitlines()[:mexico_lines]
    if zero:
        lines = [" ".join([*line.split()[:2], "0.0", *line.split()[3:]]) for line in lines]
    (folder / "mexico_sct_1985_ns_ew_v.txt").write_text("\n".join(lines) + "\n")
    return folder


def test_validate_refuses_a_three_sample_record_before_any_work(records_folder, tmp_path, capsys):
    folder = _records_with(records_folder, tmp_path, mexico_lines=3)
    assert main(["validate", "--quick", "--records", str(folder), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "mexico_sct_1985_ns_ew_v.txt: 3 samples over 0.04 s: too short" in err and "--window" not in err
    assert not (tmp_path / "out").exists()


def test_seismic_refuses_an_all_zero_record_and_a_window_longer_than_the_record(records_folder, tmp_path, capsys):
    zero = _records_with(records_folder, tmp_path / "a", zero=True)
    assert main(["seismic", "--record", "mexico", "--records", str(zero)]) == 2
    assert "no motion: the acceleration is all zero" in capsys.readouterr().err
    short = _records_with(records_folder, tmp_path / "b", mexico_lines=120)  # 2.38 s: 0.595 s of model time
    assert main(["seismic", "--record", "mexico", "--records", str(short)]) == 2
    assert "--window 1 (the default): allowed (0.05, 0.595] s" in capsys.readouterr().err
    assert main(["seismic", "--record", "mexico", "--records", str(short), "--mode", "passive_off"]) == 0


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


def test_a_file_setting_is_blamed_on_the_file_key_not_the_option(records_folder, tmp_path, capsys):
    path = tmp_path / "c.toml"
    base = ["seismic", "--record", "elcentro", "--records", str(records_folder), "--params", str(path)]
    path.write_text("[controller]\nwindow_s = 9.0\n")
    assert main(base) == 2
    assert f"{path}: [controller] window_s = 9: allowed (0.05, 7.795]" in capsys.readouterr().err
    path.write_text("[controller]\nband_hz = [1, 500]\n")
    assert main(base) == 2
    assert f"{path}: [controller] band_hz = (1, 500) Hz: above the Nyquist frequency 100 Hz" in capsys.readouterr().err
    path.write_text("[similitude]\namplitude_factor = 500.0\n")
    assert main(base) == 2
    err = capsys.readouterr().err
    assert f"{path}: [similitude] amplitude_factor = 500.0: out of range; allowed (0, 100]" in err


# --- bad values in files ---------------------------------------------------------------------------------------

FAMILY = '[[families]]\nsite = "firm"\n'

STUDY_CASES = [
    (
        "[study]\nrecords = 5\n" + FAMILY,
        ("[study] records = 5: not a non-empty string; allowed a non-empty string (a folder of record files"),
    ),
    ('[families]\nsite = "firm"\n', "[families] is a table; write [[families]] (an array of tables)"),
    ("families = 5\n", "families = 5: must be an array of tables"),
    ('[building]\nzeta_1 = "a"\n' + FAMILY, "[building] zeta_1 = 'a': not a number; allowed (0, 0.99]"),
    ("[building]\nf_1_hz = 1e6\n" + FAMILY, "[building] f_1_hz = 1000000.0 Hz: out of range; allowed (0, 50] Hz"),
    ("[building]\namplitude_factor = true\n" + FAMILY, "amplitude_factor = true: not a number"),
    ('[[variants]]\nname = "x"\ndevice = 5\n' + FAMILY, "[[variants]] #1 device = 5: not a table; allowed a table"),
    (
        '[[variants]]\nname = "x"\nform = [1, 2]\n' + FAMILY,
        "[[variants]] #1 form = [1, 2]: not a table; allowed a table",
    ),
    (
        '[[variants]]\nform = { name = "torque_scale", foo = 1 }\n' + FAMILY,
        "[[variants]] #1 form: foo: unknown key; known keys: name, kappa",
    ),
    ('[[variants]]\nform = { name = "torque_scale", kappa = "a" }\n' + FAMILY, "form: kappa = 'a': not a finite"),
    ("[[variants]]\ndevice = { m_p = true }\n" + FAMILY, "device: m_p = true kg: not a number"),
    ("study = 5\n" + FAMILY, "study = 5: must be a table"),
    ("building = 5\n" + FAMILY, "building = 5: must be a table"),
    ("variants = 5\n" + FAMILY, "variants = 5: must be an array of tables"),
    (FAMILY + "count = true\nseed = true\n", "count = true: not a number; allowed an integer in [1, 10000]"),
    (FAMILY + "seed = true\n", "seed = true: not a number; allowed an integer in [0, 9223372036854775807]"),
    (
        '[study]\ncontrollers = "stft"\n' + FAMILY,
        "controllers = 'stft': not a non-empty list; allowed a non-empty list of strings (the controllers run",
    ),
    ("[study]\ncontrollers = [5]\n" + FAMILY, "controllers = [5]: 5 not a string"),
    ("[study]\nscales = [true]\n" + FAMILY, "scales = [true]: true not a number; allowed a non-empty list of numbers"),
]


@pytest.mark.parametrize(("text", "message"), STUDY_CASES)
def test_a_bad_value_in_a_study_file_exits_2_naming_the_key(tmp_path, capsys, text, message):
    path = tmp_path / "s.toml"
    path.write_text(text)
    assert main(["study", "--config", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert f"{path}: " in err and message in err, err
    assert "internal error" not in err and not (tmp_path / "out").exists()


PARAMETER_CASES = [
    ("m_p = true\n", "[device] m_p = true: not a number"),
    ("device = 5\n", "device = 5: [device] must be a table"),
    ("[controller]\nwindow_s = true\n", "[controller] window_s = true: a number in s, allowed (0, inf)"),
    ("[controller]\nband_hz = [1, 2, 3]\n", "[controller] band_hz = (1, 2, 3): a pair [low, high]"),
    ("[controller]\nsaturation_hz = [4.6, 2.3]\n", "[controller] saturation_hz = (4.6, 2.3): need 0 <= low < high"),
    ("[similitude]\ntime_scale = 1e-9\n", "[similitude] time_scale = 1e-09: out of range; allowed (0.01, 10]"),
    ("[similitude]\namplitude_factor = true\n", "[similitude] amplitude_factor = true: not a number"),
]


@pytest.mark.parametrize(("text", "message"), PARAMETER_CASES)
def test_a_bad_value_in_a_parameter_file_exits_2_naming_the_key(tmp_path, capsys, text, message):
    path = tmp_path / "p.toml"
    path.write_text(text)
    assert main(["params", "--check", str(path)]) == 2
    err = capsys.readouterr().err
    assert f"{path}: {message}" in err, err


def test_file_encodings_a_bom_is_accepted_latin1_is_named(tmp_path, capsys):
    bom = tmp_path / "bom.toml"
    bom.write_bytes(b"\xef\xbb\xbfm_p = 2.0\n")
    assert main(["params", "--check", str(bom)]) == 0
    capsys.readouterr()
    study = tmp_path / "bom_study.toml"
    study.write_bytes(b"\xef\xbb\xbf" + FAMILY.encode())
    from mrptmd.validation.ensemble.config import load_study

    assert load_study(study).families[0]["site"] == "firm"
    latin = tmp_path / "latin.toml"
    latin.write_bytes(FAMILY.encode() + b"# caf\xe9\n")
    assert main(["study", "--config", str(latin)]) == 2
    assert f"study config {latin}, line 3: not UTF-8 text (byte 0xe9)" in capsys.readouterr().err


def test_a_file_where_a_folder_is_needed_and_the_reverse_say_so(tmp_path, capsys, monkeypatch):
    a_file = tmp_path / "records.txt"
    a_file.write_text("")
    monkeypatch.setenv("MRPTMD_RECORDS", str(a_file))
    assert main(["seismic", "--record", "elcentro"]) == 2
    assert f"records folder {a_file} (from MRPTMD_RECORDS) is a file; a folder of record files is needed" in (
        capsys.readouterr().err
    )
    assert main(["study", "--config", str(tmp_path)]) == 2
    assert f"study config {tmp_path} is a folder, not a file" in capsys.readouterr().err


# --- options ---------------------------------------------------------------------------------------------------


def test_seismic_names_the_option_typed(records_folder, capsys):
    base = ["seismic", "--record", "elcentro", "--records", str(records_folder)]
    assert main(base + ["--mode", "constant_current"]) == 2
    assert "--mode constant_current needs --current A" in capsys.readouterr().err
    assert main(base + ["--current", "0.3"]) == 2
    assert "--current 0.3: only with --mode constant_current" in capsys.readouterr().err
    assert main(base + ["--mode", "constant_current", "--current", "4"]) == 2
    assert "--current 4: allowed [0, 3] A" in capsys.readouterr().err
    with pytest.raises(SystemExit) as caught:
        main(base + ["--set", "=2"])
    assert caught.value.code == 2 and "the parameter name before '=' is empty" in capsys.readouterr().err


def test_a_device_the_event_reference_cannot_follow_is_refused_at_once_naming_it(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("MRPTMD_RECORDS", "")  # empty: no records, not even ../shared/records
    assert main(["validate", "--quick", "--set", "k_t=100", "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "--set k_t=100: the validation's event reference cannot follow this device" in err, err
    assert "event integrator stopped" in err and not (tmp_path / "out").exists()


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
