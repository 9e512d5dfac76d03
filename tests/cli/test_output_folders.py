"""Every command owns its folder: another command into it is refused naming both, before anything there is
touched; the files we write are written aside and renamed, and follow no link. The refusals' words are the
catalogue's (bad_input_cases.toml), the manual's table."""

from __future__ import annotations

import json
import os
from pathlib import Path

import bad_input_catalogue as catalogue
import pytest

from mrptmd.base.errors import InputError
from mrptmd.base.locks import output_lock
from mrptmd.base.outputs import OWNER_NAME, claim, clear_leftovers, owner, staging_folder, swap_in, write_atomic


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


PARTS = ("results", "report", "chosen.toml")


def _output(folder: Path, run: str, chosen: bool = True) -> Path:
    """A command's finished output: two folders and a file (a run that chose nothing has no chosen.toml)."""
    for part in ("results", "report"):
        (folder / part).mkdir(parents=True)
        (folder / part / "a.csv").write_text(f"{run} {part}")
    if chosen:
        (folder / "chosen.toml").write_text(f"{run} choice")
    return folder


def _state(out: Path) -> dict:
    return {
        str(p.relative_to(out)): p.read_bytes()
        for p in sorted(out.rglob("*"))
        if p.is_file() and not p.relative_to(out).parts[0].startswith(".")
    }


def _swap_killed_at(step: int, staging: Path, out: Path) -> None:
    """In a forked child: the swap, killed (no cleanup, as by kill -9) at its step-th rename."""
    calls = [0]
    real = {"rename": os.rename, "replace": os.replace}

    def dying(name):
        def move(*args):
            calls[0] += 1
            if calls[0] == step:
                os._exit(9)
            return real[name](*args)

        return move

    os.rename, os.replace = dying("rename"), dying("replace")
    try:
        swap_in(staging, out, PARTS)
    except BaseException:
        os._exit(1)
    os._exit(0)


def test_a_swap_killed_at_any_step_leaves_the_earlier_output_or_the_new_one(tmp_path):
    old = _state(_output(tmp_path / "old", "old"))
    new = _state(_output(tmp_path / "new", "new", chosen=False))
    seen, step = [], 0
    while not seen or seen[-1] != "finished":
        step += 1
        out = _output(tmp_path / f"out{step}", "old")
        staging = staging_folder(out)
        _output(staging, "new", chosen=False)
        pid = os.fork()
        if pid == 0:
            _swap_killed_at(step, staging, out)
        _, status = os.waitpid(pid, 0)
        seen.append("finished" if os.WEXITSTATUS(status) == 0 else "killed")
        assert os.WEXITSTATUS(status) in (0, 9) and step < 20
        assert clear_leftovers(out) == [staging]
        state = _state(out)
        assert state in (old, new), (step, state)
        assert not staging.exists()
    assert seen.count("killed") >= 6 and _state(out) == new  # every move of the swap was cut once


def test_a_swap_that_fails_half_way_puts_the_earlier_output_back(tmp_path, monkeypatch):
    out = _output(tmp_path / "out", "old")
    old = _state(out)
    staging = staging_folder(out)
    _output(staging, "new")
    real, calls = os.rename, []

    def failing(*args):
        calls.append(args)
        if len(calls) == 4:  # the report: set aside, not yet replaced
            raise KeyboardInterrupt
        return real(*args)

    monkeypatch.setattr(os, "rename", failing)
    with pytest.raises(KeyboardInterrupt):
        swap_in(staging, out, PARTS)
    monkeypatch.undo()
    assert _state(out) == old
    assert (staging / "results" / "a.csv").read_text() == "new results"  # back where it was built
