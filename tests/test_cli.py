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
