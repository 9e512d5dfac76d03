"""A file under a published record's name is checked against the published file's SHA-256 when read: refused for
what is compared with the paper, run elsewhere with a one-line notice; a user's own record under another name runs
as its own, and the project's stand-ins run as stand-ins, said so."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from mrptmd.base.errors import InputError
from mrptmd.cli import main
from mrptmd.validation.building.records import RECORDS, STAND_IN_LIST, load_file, load_record


def _tripled_mexico(source, folder):
    """Mexico City's file with its E-W column (the record) multiplied by 3, written under the published name."""
    folder.mkdir()
    for spec in RECORDS.values():
        if (source / spec.filename).exists():
            shutil.copy(source / spec.filename, folder / spec.filename)
    path = folder / RECORDS["mexico"].filename
    rows = [line.split() for line in path.read_text().splitlines() if line.strip()]
    path.write_text(
        "\n".join("".join(f"{float(v) * (3 if k == 2 else 1):12.5f}" for k, v in enumerate(r)) for r in rows)
    )
    return path


def test_a_changed_copy_under_the_published_name_is_refused_for_the_paper(records_folder, tmp_path):
    path = _tripled_mexico(records_folder, tmp_path / "changed")
    with pytest.raises(InputError) as refused:
        load_record("mexico", path.parent)
    message = str(refused.value)
    assert str(path) in message and RECORDS["mexico"].sha256 in message and "records fetch --to" in message


def test_validate_refuses_a_changed_copy_before_any_work(records_folder, tmp_path, capsys):
    path = _tripled_mexico(records_folder, tmp_path / "changed")
    assert main(["validate", "--quick", "--records", str(path.parent), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert f"{path}: not the published 1985 Mexico City SCT E-W" in err and not (tmp_path / "out").exists()


def test_seismic_runs_a_changed_copy_with_a_notice_naming_both_hashes(records_folder, tmp_path, capsys):
    path = _tripled_mexico(records_folder, tmp_path / "changed")
    original = load_record("mexico", records_folder, published_only=False)
    changed = load_record("mexico", path.parent, published_only=False)
    np.testing.assert_allclose(changed.acceleration_g, 3 * original.acceleration_g, atol=5e-5)
    assert "a changed copy" in changed.description and "a changed copy" not in original.description
    args = ["seismic", "--record", "mexico", "--records", str(path.parent), "--mode", "passive_off"]
    assert main(args) == 0
    captured = capsys.readouterr()
    assert (
        "notice" in captured.err
        and str(path) in captured.err
        and "no number of this run is the paper's" in (captured.err)
    )
    assert "a changed copy" in captured.out  # the floor table's heading says which record it is


def test_a_users_own_record_under_another_name_runs_as_its_own(records_folder, tmp_path, capsys):
    own = tmp_path / "my_mexico.txt"
    shutil.copy(_tripled_mexico(records_folder, tmp_path / "changed"), own)
    capsys.readouterr()
    record = load_file(own)
    assert record.path == own and "changed copy" not in record.description
    assert "notice" not in capsys.readouterr().err


def test_a_stand_in_runs_as_one_and_a_stand_in_changed_since_is_refused(tmp_path, capsys):
    from mrptmd.validation.building.fixture_records import write_records

    folder = write_records(tmp_path / "stand_in")
    assert (folder / STAND_IN_LIST).is_file()
    record = load_record("elcentro", folder)
    assert "stand-in" in record.description and "stand-in records" in capsys.readouterr().err
    path = folder / RECORDS["elcentro"].filename
    path.write_text(path.read_text().replace("0.0", "0.1", 1))
    with pytest.raises(InputError, match="not the published 1940 El Centro"):
        load_record("elcentro", folder)
