"""A catalogue of bad inputs through the command line: each gives its exit code and a one-line message that
names the input, never a traceback, a hang or a table of NaN. The command-line cases take their exit codes and
words from the catalogue (bad_input_cases.toml) the manual's table is written from."""

import json

import bad_input_catalogue as catalogue
import pytest

from mrptmd.cli import main

ELCENTRO, MEXICO, NORTHRIDGE = "elcentro_1940_ns.dat", "mexico_sct_1985_ns_ew_v.txt", "northridge_1994_newhall_360.AT2"


# Records changed by position (bad_input_catalogue.edited_records), so the real records and the synthetic ones alike.
@catalogue.parametrize(
    "record-spacing-*",
    "record-acceleration-*",
    "record-at2-*",
    "record-columns-*",
    "record-not-utf8",
    "record-a-folder",
)
def test_a_bad_record_is_refused_with_its_file(records_folder, tmp_path, case):
    outcome = catalogue.run(case, tmp_path, records_folder)
    catalogue.check(case, outcome)
    assert "Traceback" not in outcome.err and len(outcome.err.strip().splitlines()) == 1, outcome.err


@catalogue.parametrize("record-bad-before-the-device-study")
def test_validate_refuses_a_bad_record_before_the_device_study(records_folder, tmp_path, case):
    outcome = catalogue.run(case, tmp_path, records_folder)
    catalogue.check(case, outcome)
    assert "device study" not in outcome.out and not (tmp_path / "out" / "results").exists()


@catalogue.parametrize(
    "seismic-stiffness-1e15", "seismic-amplitude-1e200", "seismic-mode-unknown", "seismic-record-unknown",
    "seismic-window-negative", "seismic-window-below-a-hop", "seismic-window-100", "seismic-delay-*",
    "seismic-acceleration-scale-zero", "seismic-storey-damping-minus-5",
)  # fmt: skip
def test_seismic_refuses_meaningless_settings(records_folder, tmp_path, case):
    outcome = catalogue.run(case, tmp_path, records_folder)
    catalogue.check(case, outcome)
    assert "Traceback" not in outcome.err, outcome.err


@catalogue.parametrize("validate-set-*", "validate-records-missing")
def test_validate_refuses_bad_settings_before_any_work(tmp_path, case):
    outcome = catalogue.run(case, tmp_path)  # no records, not even ../shared/records: the case's MRPTMD_RECORDS
    catalogue.check(case, outcome)
    assert "device study" not in outcome.out and not (tmp_path / "out").exists()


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


@catalogue.parametrize("validate-params-*")
def test_a_bad_parameter_file_is_refused_before_any_work(tmp_path, case):
    """The tables validate does not use are still checked: a bad value there is refused, not passed over."""
    outcome = catalogue.run(case, tmp_path)
    catalogue.check(case, outcome)
    assert not (tmp_path / "out").exists()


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
