"""The compiled cache heals itself: a library that does not match the SHA-256 recorded beside it is never opened
but rebuilt; a compiler or cache folder that cannot be used is said so in one line and worked around."""

import gc
import hashlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from mrptmd.validation.numerics import compiled

NAME = "mrptmd_test_cache"
POINTS = np.random.default_rng(16).normal(size=(4, 3))


def _functions() -> list[ca.Function]:
    x = ca.SX.sym("x", 3)
    return [
        ca.Function(f"{NAME}_a", [x], [ca.sin(x[0]) * x[1] + x[2] ** 2]),
        ca.Function(f"{NAME}_b", [x], [ca.fmax(x[0], x[2]) * x]),
    ]


def _stacked(functions: dict[str, ca.Function]) -> np.ndarray:
    """Every Function's value at every point, one flat array."""
    return np.concatenate([np.array(functions[name](z)).ravel() for name in sorted(functions) for z in POINTS])


def _mapped(library: Path) -> bool:
    maps = Path("/proc/self/maps")
    return maps.exists() and str(library) in maps.read_text()


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """An empty cache of this test's own, the machine's compiler, and notices that print again."""
    folder = tmp_path / "cache"
    monkeypatch.setenv("MRPTMD_CACHE", str(folder))
    monkeypatch.delenv("CC", raising=False)
    monkeypatch.delenv("MRPTMD_COMPILE", raising=False)
    compiled._say.cache_clear()
    compiled._notice.cache_clear()
    if compiled.compiler() is None:
        pytest.skip("needs a C compiler")
    return folder


@pytest.fixture(scope="module")
def template(tmp_path_factory):
    """The test Functions compiled once for the module (folder, their values); each test gets a copy."""
    folder = tmp_path_factory.mktemp("template-cache")
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("MRPTMD_CACHE", str(folder))
        patch.delenv("CC", raising=False)
        patch.delenv("MRPTMD_COMPILE", raising=False)
        if compiled.compiler() is None:
            pytest.skip("needs a C compiler")
        loaded = compiled.compiled(NAME, _functions())
        assert all(f.is_a("External") for f in loaded.values())
        values = _stacked(loaded)
        del loaded
        gc.collect()
    return folder, values


@pytest.fixture
def built(cache, template):
    """The test Functions compiled into this test's cache: (library, their values), the library not open here."""
    folder, values = template
    cache.mkdir(parents=True, exist_ok=True)
    for path in folder.iterdir():
        if path.is_file():
            shutil.copy2(path, cache / path.name)
    (library,) = cache.glob("*.so")
    assert not _mapped(library)  # this process does not hold it: the next load really opens the file
    return library, values


def _record(library: Path) -> dict:
    return json.loads(compiled.record_path(library).read_text())


def test_a_built_library_has_its_sha256_recorded_beside_it(built):
    library, _ = built
    record = _record(library)
    data = library.read_bytes()
    assert record["sha256"] == hashlib.sha256(data).hexdigest() and record["bytes"] == len(data)
    assert record["casadi"] == ca.__version__ and record["command"][0] == compiled.compiler()
    assert not list(library.parent.glob(".build-*")) and not list(library.parent.glob("*.tmp"))


@pytest.mark.parametrize(
    "damage, said",
    [
        ("truncated", "were built: truncated or overwritten"),
        ("garbage", "its SHA-256 differs from the one recorded"),
        ("garbage with a matching record", "cannot be loaded (invalid ELF header)"),
        ("record missing", None),
    ],
)
def test_a_damaged_library_is_rebuilt_with_the_same_numbers(built, capsys, damage, said):
    library, before = built
    data = library.read_bytes()
    if damage == "truncated":
        os.truncate(library, len(data) // 3)  # the record is left as it was
    elif damage.startswith("garbage"):
        library.write_bytes(np.random.default_rng(1).bytes(len(data)))
        if damage == "garbage with a matching record":
            record = _record(library) | {"sha256": hashlib.sha256(library.read_bytes()).hexdigest()}
            compiled.record_path(library).write_text(json.dumps(record))
    else:
        compiled.record_path(library).unlink()
    inode = library.stat().st_ino
    capsys.readouterr()

    loaded = compiled.compiled(NAME, _functions())

    assert all(f.is_a("External") for f in loaded.values())
    np.testing.assert_array_equal(_stacked(loaded), before)
    assert library.stat().st_ino != inode  # a new file moved into place, not the old one patched
    assert _record(library)["sha256"] == hashlib.sha256(library.read_bytes()).hexdigest()
    err = capsys.readouterr().err
    if said is None:
        assert err == ""  # an old cache without records is rebuilt without a word
    else:
        assert err.count("\n") == 1 and str(library) in err and said in err and err.rstrip().endswith("rebuilt it")


@pytest.mark.parametrize("cc", ["/nonexistent", "false"])
def test_a_compiler_that_cannot_be_used_falls_back_to_the_virtual_machine(built, tmp_path, monkeypatch, capsys, cc):
    _, before = built
    if shutil.which(cc) is None and cc == "false":
        pytest.skip("no `false` on the PATH")
    empty = tmp_path / "empty"
    monkeypatch.setenv("MRPTMD_CACHE", str(empty))
    monkeypatch.setenv("CC", cc)
    capsys.readouterr()
    originals = _functions()

    loaded = compiled.compiled(NAME, originals)

    assert [loaded[f.name()] for f in originals] == originals  # the Functions themselves: the virtual machine
    np.testing.assert_allclose(_stacked(loaded), before, rtol=1e-12, atol=1e-12)
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "virtual machine" in err and "Traceback" not in err
    assert f"CC={cc}: no such compiler" in err if cc == "/nonexistent" else f"compiling with {shutil.which(cc)}" in err
    assert not list(empty.glob("*.so"))


@pytest.mark.parametrize("setting", ["a file", "below a file"])
def test_an_unusable_cache_folder_is_said_so_and_a_temporary_one_used(tmp_path, monkeypatch, capsys, cache, setting):
    blocker = tmp_path / "not-a-folder"
    blocker.write_text("a file\n")
    configured = blocker if setting == "a file" else blocker / "compiled"
    monkeypatch.setenv("MRPTMD_CACHE", str(configured))
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "tmp"))  # the fallback lands in this test's folder
    (tmp_path / "tmp").mkdir()

    loaded = compiled.compiled(NAME, _functions())

    assert all(f.is_a("External") for f in loaded.values())
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"MRPTMD_CACHE={configured}: " in err
    (fallback,) = (tmp_path / "tmp").glob("mrptmd-compiled-*")
    assert f"caching compiled libraries in {fallback} instead" in err
    assert len(list(fallback.glob(f"{NAME}-*.so"))) == 1 and blocker.read_text() == "a file\n"


CONCURRENT = f"""
import os, sys, time
sys.path.insert(0, {str(Path(__file__).parent)!r})
from mrptmd.validation.numerics import compiled
from test_compiled_cache import NAME, _functions, _stacked
functions = _functions()
open(sys.argv[1] + ".ready", "w").close()
while not os.path.exists(sys.argv[2]):  # every process starts building at once
    time.sleep(0.005)
loaded = compiled.compiled(NAME, functions)
assert all(f.is_a("External") for f in loaded.values())
print(repr(_stacked(loaded).tolist()))
"""


def test_processes_building_one_library_at_once_agree_and_leave_one_complete_file(cache, tmp_path):
    go = tmp_path / "go"
    starts = [tmp_path / f"process-{k}" for k in range(3)]
    processes = [
        subprocess.Popen(
            [sys.executable, "-c", CONCURRENT, str(start), str(go)], stdout=subprocess.PIPE, stderr=subprocess.PIPE
        )
        for start in starts
    ]
    for start in starts:
        for _ in range(3000):
            if Path(f"{start}.ready").exists() or any(p.poll() is not None for p in processes):
                break
            time.sleep(0.005)
    go.touch()
    outputs = [process.communicate(timeout=60) for process in processes]
    assert [process.returncode for process in processes] == [0, 0, 0], outputs
    assert len({out for out, _ in outputs}) == 1 and all(err == b"" for _, err in outputs)
    (library,) = cache.glob("*.so")
    assert _record(library)["sha256"] == hashlib.sha256(library.read_bytes()).hexdigest()
    assert not list(cache.glob(".build-*")) and not list(cache.glob("*.tmp"))


SINE = """
from mrptmd.validation.device.sine import sine_response
result = sine_response([3.5, 4.3], current_a=1.8)
print(repr(result.relative_amplitude.tolist()), repr(result.absolute_amplitude.tolist()))
"""


def test_a_truncated_library_in_a_fresh_process_is_rebuilt_and_the_run_succeeds(cache):
    """What issue 16 found: a truncated cached core made every later run die with SIGBUS (exit 135)."""

    def run():
        return subprocess.run([sys.executable, "-c", SINE], capture_output=True, text=True, timeout=120)

    first = run()
    assert first.returncode == 0, first.stderr
    (library,) = cache.glob("mrptmd_cycle_*.so")
    os.truncate(library, library.stat().st_size // 2)

    second = run()

    assert second.returncode == 0, second.stderr
    assert second.stdout == first.stdout
    assert second.stderr.count("\n") == 1 and f"{library}: damaged" in second.stderr and "rebuilt it" in second.stderr


def test_a_compiler_that_hangs_is_said_at_once_and_stopped_at_its_deadline(built, tmp_path, monkeypatch, capsys):
    """A compile still running is announced within 2 s, then every few seconds, and stopped at a deadline that
    grows with its source; the run goes on in the virtual machine with the same numbers."""
    _, before = built
    hang = tmp_path / "hang-cc"
    hang.write_text("#!/bin/sh\nsleep 600\n")
    hang.chmod(0o755)
    monkeypatch.setenv("MRPTMD_CACHE", str(tmp_path / "empty"))
    monkeypatch.setenv("CC", str(hang))
    monkeypatch.setattr(compiled, "COMPILE_BASE_S", 1.5)
    monkeypatch.setattr(compiled, "COMPILE_S_PER_MB", 0.0)
    monkeypatch.setattr(compiled, "ANNOUNCE_AFTER_S", 0.3)
    monkeypatch.setattr(compiled, "PROGRESS_EVERY_S", 0.4)
    capsys.readouterr()
    started = time.monotonic()
    loaded = compiled.compiled(NAME, _functions())
    assert time.monotonic() - started < 10
    np.testing.assert_allclose(_stacked(loaded), before, rtol=1e-12, atol=1e-12)
    err = capsys.readouterr().err
    assert f"compiling {NAME} (" in err and f"still compiling {NAME}" in err
    assert "took more than 2 s (the deadline for" in err and "virtual machine" in err
