"""What the README and the manual (docs/usage.md) say the command line does (issue 18): the quick look's folder,
where the records are found, the seismic example as written, the parameter file's round trip and the building a
seismic run used."""

import re
import shlex
from pathlib import Path

import pytest

from mrptmd.cli import main
from mrptmd.validation.building.records import find_records
from mrptmd.validation.studies.parameter_files import load_parameter_file

ROOT = Path(__file__).resolve().parents[2]
NO_RECORDS = "empty: no records, not even ../shared/records"


def _stub_pipeline(monkeypatch):
    """validate without its studies: the pipeline and the report write a marker file each, so the test is about
    where the output goes, not what is in it."""
    from mrptmd.reports import build
    from mrptmd.validation.studies import pipeline

    def run_pipeline(results, *_args, **_kwargs):
        results.mkdir(parents=True)
        (results / "checks.csv").write_text("stub\n")

    def build_report(_results, report, **_kwargs):
        report.mkdir(parents=True)
        (report / "index.html").write_text("stub\n")

    monkeypatch.setattr(pipeline, "run_pipeline", run_pipeline)
    monkeypatch.setattr(build, "build_report", build_report)
    monkeypatch.setenv("MRPTMD_RECORDS", "")  # NO_RECORDS


def test_validate_quick_writes_build_quick_never_the_full_report(tmp_path, monkeypatch, capsys):
    _stub_pipeline(monkeypatch)
    monkeypatch.chdir(tmp_path)
    (tmp_path / "build" / "report").mkdir(parents=True)
    (tmp_path / "build" / "report" / "index.html").write_text("the reference report\n")
    assert main(["validate", "--quick"]) == 0
    out = capsys.readouterr().out
    assert (tmp_path / "build" / "quick" / "report" / "index.html").read_text() == "stub\n"
    assert (tmp_path / "build" / "report" / "index.html").read_text() == "the reference report\n"
    assert "quick-look report" in out and str(Path("build") / "quick" / "report" / "index.html") in out, out
    assert main(["validate", "--quick", "--out", "elsewhere"]) == 0  # an explicit --out is where it writes
    assert (tmp_path / "elsewhere" / "report" / "index.html").is_file()
    assert str(Path("elsewhere") / "report") in capsys.readouterr().out


def test_records_are_found_as_make_finds_them(tmp_path, monkeypatch):
    project = tmp_path / "project"
    project.mkdir()
    (project / "pyproject.toml").write_text('[project]\nname = "mrptmd"\n')
    monkeypatch.setenv("MRPTMD_PROJECT", str(project))
    monkeypatch.delenv("MRPTMD_RECORDS", raising=False)
    folder, source = find_records()
    assert folder is None and "no --records, no MRPTMD_RECORDS" in source  # no ../shared/records yet
    fetched = project / "build" / "records"  # where `mrptmd records fetch` writes without a ../shared
    fetched.mkdir(parents=True)
    assert find_records() == (fetched, "build/records, where `mrptmd records fetch` wrote them")
    beside = tmp_path / "shared" / "records"
    beside.mkdir(parents=True)
    assert find_records() == (beside, "../shared/records beside the project folder")
    monkeypatch.setenv("MRPTMD_RECORDS", str(tmp_path))
    assert find_records() == (tmp_path, "MRPTMD_RECORDS")
    assert find_records(str(project)) == (project, "--records")
    monkeypatch.setenv("MRPTMD_RECORDS", "")
    assert find_records() == (None, "MRPTMD_RECORDS is set empty")


@pytest.mark.real_records("the manual's seismic example as written, which finds ../shared/records beside the project")
def test_the_readme_seismic_example_runs_as_written_and_says_its_records_and_building(
    shared_records, monkeypatch, capsys
):
    usage = (ROOT / "docs" / "usage.md").read_text()
    line = next(line for line in usage.splitlines() if "# controller settings" in line)
    words = shlex.split(line.split("#")[0])
    assert words[:2] == [".venv/bin/mrptmd", "seismic"] and "--records" not in words, line
    monkeypatch.delenv("MRPTMD_RECORDS", raising=False)
    monkeypatch.chdir(ROOT)  # found beside the project folder, as make finds them
    if find_records()[0] is None:
        pytest.skip("no ../shared/records beside the project folder")
    assert main(words[1:]) == 0
    out = capsys.readouterr().out
    assert re.search(r"^records: .+ \(from \.\./shared/records beside the project folder\)$", out, re.M), out
    assert "building: nominal, identified" in out and "not the calibrated building" in out, out
    assert len([row for row in out.splitlines() if re.match(r"  [1-5] ", row)]) == 5


def test_a_single_seismic_run_without_records_says_what_is_missing(monkeypatch, capsys):
    monkeypatch.setenv("MRPTMD_RECORDS", "")  # NO_RECORDS
    assert main(["seismic", "--record", "elcentro"]) == 2
    err = capsys.readouterr().err
    assert "seismic --record elcentro needs the records: none found" in err and "skipped" not in err, err
    assert "--records DIR" in err and "elcentro_1940_ns.dat" in err


@pytest.mark.parametrize(
    "mode", [["passive_off"], ["passive_on"], ["no_tmd"], ["constant_current", "--current", "0.5"]]
)
def test_controller_options_in_a_passive_mode_are_refused_naming_them(monkeypatch, capsys, mode):
    monkeypatch.setenv("MRPTMD_RECORDS", "")  # refused before the records are looked for
    assert main(["seismic", "--record", "elcentro", "--mode", *mode, "--window", "2", "--delay", "0.25"]) == 2
    err = capsys.readouterr().err
    assert f"--window 2, --delay 0.25: controller options apply to --mode semi_active only (--mode {mode[0]}" in err
    assert main(["seismic", "--record", "elcentro", "--mode", *mode, "--delay", "0.1"]) == 2
    assert "--delay 0.1: controller options" in capsys.readouterr().err


def test_the_dumped_file_has_every_table_with_units_ranges_sources_and_is_accepted_back(tmp_path, capsys):
    assert main(["params", "--dump"]) == 0
    text = capsys.readouterr().out
    lines = text.splitlines()
    tables = [line for line in lines if line.startswith("[")]
    assert tables == ["[device]", "[building]", "[controller]", "[similitude]"]
    keys = [k for k, line in enumerate(lines) if re.match(r"^(\w+|# [kc]_\d) = ", line)]
    assert len(keys) == 24 + 12 + 10 + 3  # every key of every table, the ten storeys commented out
    for k in keys:  # each under its comment: unit, allowed range, source
        assert "allowed" in lines[k - 1] and ";" in lines[k - 1], (lines[k - 1], lines[k])
    for key in ("window_s", "hop_s", "band_hz", "time_scale", "amplitude_factor", "m_f", "# k_1", "m_p", "N_S"):
        assert any(line.startswith(f"{key} = ") for line in lines), key
    path = tmp_path / "mine.toml"
    path.write_text(text)
    assert main(["params", "--check", str(path)]) == 0
    assert "24 device, 2 building, 10 controller, 3 similitude settings" in capsys.readouterr().out
    from mrptmd.validation.parameters import parameter_values

    notices = []
    assert load_parameter_file(path, log=notices.append) == parameter_values()  # the nominal device, nothing else
    assert notices == []  # every other value is the nominal: validate runs as the file says
    path.write_text(text.replace("window_s = 1.0", "window_s = 2.0").replace('law = "eq24"', 'law = "amplitude_aware"'))
    assert load_parameter_file(path, log=notices.append) == parameter_values()  # taken, not refused
    assert notices == [
        f"{path}: validate uses [device] only; not used: [controller] window_s = 2.0, [controller] law = "
        "'amplitude_aware' (they apply to `mrptmd seismic`; validate identifies and calibrates its own building and "
        "runs its own controllers)"
    ]  # said, not dropped in silence


def test_validate_runs_a_seismic_parameter_file_saying_what_it_leaves_to_seismic(tmp_path, monkeypatch, capsys):
    _stub_pipeline(monkeypatch)
    path = tmp_path / "design.toml"
    path.write_text('[controller]\nlaw = "device_10mm"\nceiling_a = 2.0\n')
    assert main(["validate", "--quick", "--params", str(path), "--out", str(tmp_path / "out")]) == 0
    out = capsys.readouterr().out
    notice = [line for line in out.splitlines() if "validate uses [device] only" in line]
    assert len(notice) == 1 and notice[0].startswith(f"{path}: "), out
    assert (
        "not used: [controller] law = 'device_10mm', [controller] ceiling_a = 2.0 (they apply to `mrptmd seismic`"
        in notice[0]
    )
    assert (tmp_path / "out" / "report" / "index.html").is_file()


def test_seismic_runs_the_dumped_file_as_without_it(tmp_path, records_folder, capsys):
    assert main(["params", "--dump"]) == 0
    path = tmp_path / "mine.toml"
    path.write_text(capsys.readouterr().out)
    base = ["seismic", "--record", "elcentro", "--records", str(records_folder)]
    assert main(base) == 0
    without = [row for row in capsys.readouterr().out.splitlines() if re.match(r"  [1-5] ", row)]
    assert main([*base, "--params", str(path)]) == 0
    out = capsys.readouterr().out
    assert [row for row in out.splitlines() if re.match(r"  [1-5] ", row)] == without and len(without) == 5
    assert f"with {path}: [building] m_f, h_f instead" in out, out
    assert main([*base, "--mode", "passive_off", "--k-s", "60000"]) == 0
    assert "with --k-s instead" in capsys.readouterr().out


def test_params_check_reports_every_problem_at_once_in_words(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text('[device]\nm_p = -1\nk_t = -2\nN_S = 200\n[controller]\nwindow_s = "long"\n')
    assert main(["params", "--check", str(path)]) == 2
    err = capsys.readouterr().err
    for piece in (
        "[device] m_p = -1 kg: out of range",
        "[device] k_t = -2 N*m/rad: out of range",
        "[device] N_R = 41 teeth must exceed N_S = 200 teeth",  # vanished beside the two above before issue 18
        "[controller] window_s = 'long': a number in s, allowed (0, inf)",
    ):
        assert f"{path}: {piece}" in err, (piece, err)
