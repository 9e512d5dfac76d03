"""Every command owns its folder: another command into it is refused naming both, before anything there is
touched; the files we write are written aside and renamed, and follow no link. The refusals' words are the
catalogue's (bad_input_cases.toml), the manual's table."""

from __future__ import annotations

import json
import os

import bad_input_catalogue as catalogue
import pytest

from mrptmd.base.errors import InputError
from mrptmd.base.locks import output_lock
from mrptmd.base.outputs import OWNER_NAME, claim, owner, write_atomic


@catalogue.parametrize("folder-of-a-study-for-*", "folder-of-validate-for-a-study")
def test_a_command_into_another_commands_folder_is_refused_and_leaves_it_whole(tmp_path, case):
    outcome = catalogue.run(case, tmp_path)
    catalogue.check(case, outcome)
    assert outcome.touched == []


def test_a_folder_is_marked_by_its_command_and_taken_again_by_it(tmp_path):
    with output_lock(tmp_path / "out", "bench"):
        pass
    assert json.loads((tmp_path / "out" / OWNER_NAME).read_text()) == {"command": "bench"}
    assert owner(tmp_path / "out") == "bench"
    with output_lock(tmp_path / "out", "bench"):  # its own command again
        pass
    with pytest.raises(InputError, match="holds the output of `mrptmd bench`; `mrptmd design` there"):
        claim(tmp_path / "out", "design")


def test_a_linked_lock_or_output_file_is_refused_and_its_target_untouched(tmp_path):
    target = tmp_path / "elsewhere.txt"
    target.write_text("not ours")
    folder = tmp_path / "out"
    folder.mkdir()
    (folder / ".mrptmd.lock").symlink_to(target)
    with pytest.raises(InputError, match=r"\.mrptmd\.lock: a symbolic link"):
        with output_lock(folder, "bench"):
            pass
    (folder / "table.csv").symlink_to(target)
    with pytest.raises(InputError, match="table.csv: a symbolic link"):
        write_atomic(folder / "table.csv", "a,b\n")
    assert target.read_text() == "not ours"


def test_an_interrupted_write_leaves_the_earlier_file_whole(tmp_path, monkeypatch):
    path = tmp_path / "facts.json"
    write_atomic(path, '{"run": 1}\n')
    assert oct(path.stat().st_mode & 0o777) != oct(0o600)  # the folder's usual permissions, not a temp file's

    def interrupted(*_args):
        raise KeyboardInterrupt

    monkeypatch.setattr(os, "replace", interrupted)
    with pytest.raises(KeyboardInterrupt):
        write_atomic(path, '{"run": 2}\n')
    assert path.read_text() == '{"run": 1}\n' and [p.name for p in tmp_path.iterdir()] == ["facts.json"]
