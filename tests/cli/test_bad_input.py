"""A catalogue of bad inputs through the command line: each gives its exit code and a one-line message that
names the input, never a traceback, a hang or a table of NaN."""

import json
import shutil
from pathlib import Path

import pytest

from mrptmd.cli import main

ELCENTRO, MEXICO, NORTHRIDGE = "elcentro_1940_ns.dat", "mexico_sct_1985_ns_ew_v.txt", "northridge_1994_newhall_360.AT2"


def _records(shared: Path, tmp_path, name=None, transform=None, raw=None) -> Path:
    """A records folder holding the shared records, one of them changed by ``transform`` (text) or ``raw``."""
    folder = tmp_path / "records"
    folder.mkdir()
    for file in (ELCENTRO, MEXICO, NORTHRIDGE):
        shutil.copyfile(shared / file, folder / file)
    if transform:
        (folder / name).write_text(transform((shared / name).read_text()))
    if raw:
        (folder / name).write_bytes(raw((shared / name).read_bytes()))
    return folder


def _first_value(text, old, new):
    return text.replace(old, new, 1)


def _field(text, line, new, width=None, column=0):
    """``text`` with one field of line ``line`` (1-based) replaced by ``new``: fixed-width ``width`` fields, else
    whitespace-separated. Edits a record by position, so the real records and the synthetic ones alike."""
    lines = text.split("\n")
    if width:
        start = column * width
        lines[line - 1] = lines[line - 1][:start] + new.rjust(width) + lines[line - 1][start + width :]
    else:
        fields = lines[line - 1].split()
        fields[column] = new
        lines[line - 1] = " ".join(fields)
    return "\n".join(lines)


RECORD_CASES = [
    # (record file, change, record name for `seismic`, message)
    (ELCENTRO, lambda t: _first_value(t, "spacing of 0.02 sec", "spacing of 0 sec"), "elcentro", "sample spacing 0 s"),
    (ELCENTRO, lambda t: _first_value(t, "spacing of 0.02 sec", "spacing of 1e999 sec"), "elcentro", "1e999 s"),
    (ELCENTRO, lambda t: _first_value(t, "spacing of 0.02 sec", "spacing of -0.02 sec"), "elcentro", "-0.02 s"),
    (ELCENTRO, lambda t: _first_value(t, "spacing of 0.02 sec", "spacing of 1e6 sec"), "elcentro", "1e6 s"),
    (ELCENTRO, lambda t: _first_value(t, "spacing of 0.02 sec", "spacing of 0.0.2 sec"), "elcentro", "not a number"),
    (ELCENTRO, lambda t: _field(t, 7, "1.0000e+30", width=10), "elcentro", "line 7: acceleration 1e+30 g"),
    (NORTHRIDGE, lambda t: _field(t, 5, "0.1000000E+31"), "northridge", "outside +-10 g"),
    (NORTHRIDGE, lambda t: t.replace("DT=   .0200 SEC", "DT=   0.0 SEC", 1), "northridge", "sample spacing 0.0 s"),
    (NORTHRIDGE, lambda t: _field(t, 5, "nan"), "northridge", "not a finite number"),
    (MEXICO, lambda t: _field(t, 1, "1e30", column=2), "mexico", "outside +-10 g"),
    (MEXICO, lambda t: t.replace("     0.04000", "     0.02000", 1), "mexico", "non-uniform time step"),
    (MEXICO, lambda t: "\n".join(t.splitlines()[:50] + [t.splitlines()[50].rsplit(maxsplit=1)[0]]), "mexico", "3 col"),
    (MEXICO, lambda t: "\n".join(t.splitlines()[:2]), "mexico", "fewer than 3 samples"),
]


@pytest.mark.parametrize(("file", "change", "record", "message"), RECORD_CASES)
def test_a_bad_record_is_refused_with_its_file(records_folder, tmp_path, capsys, file, change, record, message):
    folder = _records(records_folder, tmp_path, file, change)
    code = main(["seismic", "--record", record, "--mode", "passive_off", "--records", str(folder)])
    err = capsys.readouterr().err
    assert code == 2, err
    assert file in err and message in err, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_non_utf8_bytes_name_the_file_and_line(records_folder, tmp_path, capsys):
    folder = _records(records_folder, tmp_path, NORTHRIDGE, raw=lambda b: b.replace(b"Newhall", b"New\xffhall", 1))
    assert main(["seismic", "--record", "northridge", "--records", str(folder)]) == 2
    err = capsys.readouterr().err
    assert NORTHRIDGE in err and "line 2" in err and "not UTF-8" in err


def test_a_folder_given_where_a_record_file_is_expected(records_folder, tmp_path, capsys):
    folder = _records(records_folder, tmp_path)
    (folder / ELCENTRO).unlink()
    (folder / ELCENTRO).mkdir()
    assert main(["seismic", "--record", "elcentro", "--records", str(folder)]) == 2
    assert "is a folder; a record file is expected" in capsys.readouterr().err


def test_validate_refuses_a_bad_record_before_the_device_study(records_folder, tmp_path, capsys):
    folder = _records(records_folder, tmp_path, MEXICO, lambda t: _field(t, 1, "1e30", column=2))
    out = tmp_path / "out"
    assert main(["validate", "--quick", "--records", str(folder), "--out", str(out)]) == 2
    captured = capsys.readouterr()
    assert MEXICO in captured.err and "device study" not in captured.out
    assert not (out / "results").exists()


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (["--k-s", "1e15"], "would need 135079 RK4 substeps"),
        (["--amplitude", "1e200"], "--amplitude 1e+200: allowed (0, 100]"),
        (["--mode", "locked"], "--mode locked: allowed no_tmd, passive_off"),
        (["--record", "kobe"], "unknown record 'kobe'"),
        (["--window", "-1"], "--window -1: allowed (0.05, 7.795]"),
        (["--window", "0.01"], "--window 0.01: allowed (0.05"),
        (["--window", "100"], "--window 100: allowed"),
        (["--delay", "nan"], "--delay nan: allowed [0,"),
        (["--delay", "0.01"], "shorter than one controller hop"),
        (["--delay", "60"], "--delay 60: allowed [0, 7.795]"),
        (["--acceleration-scale", "0"], "--acceleration-scale 0: allowed (0, 10]"),
        (["--c-s", "-5"], "--c-s -5: allowed [0, inf) N*s/m"),
    ],
)
def test_seismic_refuses_meaningless_settings(records_folder, capsys, arguments, message):
    base = ["seismic", "--record", "elcentro", "--records", str(records_folder)]
    if "--record" in arguments:
        base = ["seismic", "--records", str(records_folder)]
    assert main(base + arguments) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err, err


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (["--set", "m_q=2"], "m_q: unknown parameter"),
        (["--set", "m_p=-1"], "m_p = -1.0 kg: out of range"),
        (["--set", "N_R=40"], "must be even"),
        (["--set", "N_S=50"], "must exceed N_S"),
        (["--set", "c_GB=inf"], "not finite"),
        (["--set", "k_a=1e12"], "steps per cycle at 1.5 Hz to keep RK4 stable"),
        (["--records", "/nonexistent/records"], "does not exist"),
    ],
)
def test_validate_refuses_bad_settings_before_any_work(tmp_path, capsys, monkeypatch, arguments, message):
    monkeypatch.setenv("MRPTMD_RECORDS", "")  # empty: no records, not even ../shared/records
    out = tmp_path / "out"
    assert main(["validate", "--quick", "--out", str(out)] + arguments) == 2
    captured = capsys.readouterr()
    assert message in captured.err and "device study" not in captured.out, captured.err
    assert not out.exists()


def test_output_that_is_a_file_or_cannot_be_made_is_refused(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("MRPTMD_RECORDS", "")  # the output is checked, whatever the records setting
    a_file = tmp_path / "a_file"
    a_file.write_text("")
    assert main(["validate", "--quick", "--out", str(a_file)]) == 2
    assert "is a file; give a folder" in capsys.readouterr().err
    assert main(["validate", "--quick", "--out", str(a_file / "below")]) == 2
    assert "cannot write there" in capsys.readouterr().err
    assert main(["derive", "--out", str(a_file)]) == 2
    assert "is a file" in capsys.readouterr().err


def test_a_failed_validate_leaves_the_previous_output_and_no_stale_seismic_files(quick_validate):
    """The session's two `validate --quick` runs (no records) into a folder with an earlier seismic table."""
    out, failed = quick_validate["out"], quick_validate["failed"]
    assert failed["code"] == 2 and "the sweep diverged at 3 Hz" in failed["err"], failed["err"]
    assert failed["seismic_tables"] == "from an earlier run\n" and "checks.csv" not in failed["results"]
    assert failed["entries"] == [".mrptmd-output.json", "results"]  # its owner, and no staging folder left behind
    code, output = quick_validate["complete"].result(timeout=300)
    assert code == 0, output[-2000:]
    assert not (out / "results" / "seismic_tables.csv").exists()  # no records this time: no seismic output
    assert (out / "report" / "index.html").exists()
    provenance = json.loads((out / "results" / "provenance.json").read_text())
    assert provenance["records"] == {} and provenance["settings"]["quick"] is True
    assert len(provenance["parameter_sha256"]) == 64 and provenance["packages"]["casadi"] == "3.8.2"
    report = (out / "report" / "report.md").read_text()
    assert "### Provenance" in report and provenance["parameter_sha256"] in report


def test_a_diverging_building_run_names_the_time_mode_and_state(some_records, building_p):
    from mrptmd.validation.building import simulation

    for mode in ("passive_on", "semi_active"):
        with pytest.raises(FloatingPointError, match=rf"the {mode} simulation diverged at t = 0.005 s .* state \["):
            simulation.simulate(
                some_records["elcentro"], mode, building_p, simulation.Similitude(amplitude_factor=1e200)
            )


def test_an_internal_error_exits_1_and_debug_shows_the_traceback(tmp_path, monkeypatch, capsys):
    from mrptmd.validation.api import seismic_request

    def broken(*_args, **_kwargs):
        raise KeyError("boom")

    # The loader, where the run looks it up, fails before it reads a file: no records needed.
    monkeypatch.setattr(seismic_request, "load_record", broken)
    arguments = ["seismic", "--record", "elcentro", "--records", str(tmp_path)]
    assert main(arguments) == 1
    assert "internal error (KeyError" in capsys.readouterr().err
    with pytest.raises(KeyError):
        main(arguments + ["--debug"])


def test_a_parameter_file_reports_every_problem_at_once(tmp_path, capsys):
    path = tmp_path / "mine.toml"
    path.write_text(
        'm_pp = 2\nk_t = "soft"\n[device]\nc_GB = -1\nl_p = inf\n[buildings]\nk_1 = 3\n'
        "[building]\nk_6 = 1\nc_2 = -3\n[controller]\nwindow_s = 0.01\n[similitude]\namplitude_factor = 0\n"
    )
    assert main(["params", "--check", str(path)]) == 2
    err = capsys.readouterr().err
    for piece in (
        "[buildings]: unknown table",
        "[device] m_pp: unknown key; did you mean m_p?",
        "[device] k_t = 'soft': not a number; allowed (0, inf) N*m/rad",
        "[device] c_GB = -1 N*m*s/rad: out of range",
        "[device] l_p = inf: not finite",
        "[building] k_6: unknown key; did you mean",
        "[building] c_2 = -3 N*s/m: out of range",
        "[controller] hop_s = 0.05: must be in (0, window_s = 0.01]",
        "[similitude] amplitude_factor = 0: out of range; allowed (0, 100]",
    ):
        assert f"{path}: {piece}" in err, piece


def test_validate_takes_the_device_and_names_the_settings_only_seismic_uses(tmp_path, capsys):
    from mrptmd.cli import build_parser
    from mrptmd.commands.options import device_overrides

    path = tmp_path / "mine.toml"
    path.write_text(
        '[device]\nm_p = 2.0\n[building]\nk_1 = 50000.0\nm_f = 4.5\n[controller]\nwindow_s = 2.0\nlaw = "device_10mm"\n'
        "hop_s = 0.05\n[similitude]\ntime_scale = 0.5\n"
    )
    assert device_overrides(build_parser().parse_args(["validate", "--params", str(path)])) == {"m_p": 2.0}
    captured = capsys.readouterr()
    assert captured.err == "" and len(captured.out.splitlines()) == 1, captured
    unused = captured.out.split("not used: ")[1].split(" (")[0]
    assert unused == (
        "[building] k_1 = 50000.0, [building] m_f = 4.5, [controller] window_s = 2.0, "
        "[controller] law = 'device_10mm', [similitude] time_scale = 0.5"
    )  # hop_s is the nominal: validate runs as it says
    assert (
        captured.out.startswith(f"{path}: validate uses [device] only") and "apply to `mrptmd seismic`" in captured.out
    )


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("N_R = 40\n", "must be even"),
        ("m_p = [1, 2]\n", "not a number"),
        ("m_p = \n", "not a TOML file"),
        # the tables validate does not use are still checked: a bad value there is refused, not passed over
        ('[controller]\nlaw = "eq25"\n', "law = 'eq25': one of 'eq24', 'device_10mm', 'amplitude_aware'"),
        ("[controller]\nlaws = 1\n", "[controller] laws: unknown key; did you mean law?"),
        ("[similitude]\ntime_scale = 0\n", "time_scale = 0: out of range; allowed (0.01, 10]"),
    ],
)
def test_a_bad_parameter_file_is_refused_before_any_work(tmp_path, capsys, monkeypatch, text, message):
    monkeypatch.setenv("MRPTMD_RECORDS", "")  # empty: no records, not even ../shared/records
    path = tmp_path / "mine.toml"
    path.write_text(text)
    assert main(["validate", "--quick", "--params", str(path), "--out", str(tmp_path / "out")]) == 2
    assert message in capsys.readouterr().err and not (tmp_path / "out").exists()


def test_the_nominal_parameter_file_round_trips_and_set_overrides_it(tmp_path, capsys):
    from mrptmd.cli import build_parser
    from mrptmd.commands.options import device_overrides
    from mrptmd.generated import parameters as table

    assert main(["params", "--dump"]) == 0
    path = tmp_path / "nominal.toml"
    path.write_text(capsys.readouterr().out)
    assert main(["params", "--check", str(path)]) == 0
    args = build_parser().parse_args(["validate", "--params", str(path), "--set", "m_p=2.5"])
    overrides = device_overrides(args)
    assert overrides["m_p"] == 2.5
    assert overrides["k_t"] == dict(zip(table.PARAM_NAMES, table.NOMINAL_VALUES, strict=True))["k_t"]
    assert main(["params", "--check", str(tmp_path)]) == 2
    assert "is a folder, not a file" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("amplitude", "message"),
    [(1e5, "more than max_events = 32 events"), (1e200, "event integrator stopped (f = 3 Hz, I = 1 A")],
)
def test_the_event_integrator_turns_chattering_and_overflow_into_errors(amplitude, message):
    from mrptmd.validation.device import hybrid

    with pytest.raises(FloatingPointError, match=message.replace("(", r"\(")):
        hybrid.simulate_sine(3.0, 1.0, amplitude_m=amplitude, cycles=2)


def test_seismic_settings_from_a_file_equal_the_same_settings_on_the_command_line(records_folder, tmp_path, capsys):
    path = tmp_path / "mine.toml"
    path.write_text("[device]\nc_GB = 0.02\n[controller]\nwindow_s = 2.0\n[similitude]\namplitude_factor = 0.8\n")
    base = ["seismic", "--record", "elcentro", "--records", str(records_folder)]
    assert main(base + ["--params", str(path)]) == 0
    from_file = capsys.readouterr().out
    assert main(base + ["--set", "c_GB=0.02", "--window", "2.0", "--amplitude", "0.8"]) == 0
    assert capsys.readouterr().out == from_file
    assert main(base + ["--params", str(path), "--window", "1.0"]) == 0  # the command line wins
    assert capsys.readouterr().out != from_file
