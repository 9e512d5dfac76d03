"""The command line: help text and the staleness check."""

import subprocess
import sys

from mrptmd.cli import main


def test_derive_help_explains_the_derivation():
    out = subprocess.run(
        [sys.executable, "-m", "mrptmd", "derive", "--help"], capture_output=True, text=True, check=True
    )
    for piece in ("Willis", "virtual work", "LagrangesMethod", "Eq. 18-19", "--check"):
        assert piece in out.stdout


def test_derive_writes_to_a_chosen_folder_and_check_passes(tmp_path, capsys):
    assert main(["derive", "--out", str(tmp_path)]) == 0
    log = capsys.readouterr().out
    assert "generated functions" in log and "device_stick.py" in log
    assert main(["derive", "--out", str(tmp_path), "--check"]) == 0
    (tmp_path / "mr_torque.py").write_text("# edited\n")
    assert main(["derive", "--out", str(tmp_path), "--check"]) == 1
    assert "stale: mr_torque.py" in capsys.readouterr().err


def test_validate_help_explains_the_studies():
    out = subprocess.run(
        [sys.executable, "-m", "mrptmd", "validate", "--help"], capture_output=True, text=True, check=True
    )
    for piece in ("CasADi fits", "Figures 5-6", "python-control", "event integrator", "checks.csv", "--quick"):
        assert piece in out.stdout


def test_a_bad_parameter_override_is_refused_before_any_work(tmp_path, capsys):
    assert main(["validate", "--out", str(tmp_path), "--set", "m_p=-1"]) == 2
    err = capsys.readouterr().err
    assert "m_p = -1.0 kg: out of range; allowed (0, inf) kg" in err
    assert not (tmp_path / "results").exists()
