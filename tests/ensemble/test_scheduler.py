"""`mrptmd study --scheduler`: an address that is no Dask scheduler is refused within the connect timeout, before
the output folder is touched."""

from __future__ import annotations

import socket
import threading
import time
from pathlib import Path

import pytest

from mrptmd.base.errors import InputError
from mrptmd.cli import main
from mrptmd.validation.ensemble import runner


@pytest.fixture
def silent_port():
    """A loopback port that accepts connections and never says a word (stops by itself after 30 s)."""
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(4)
    server.settimeout(0.2)
    accepted, stop = [], threading.Event()

    def serve():
        deadline = time.monotonic() + 30
        while not stop.is_set() and time.monotonic() < deadline:
            try:
                accepted.append(server.accept()[0])
            except TimeoutError:
                continue

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    yield server.getsockname()[1]
    stop.set()
    thread.join()
    for connection in accepted:
        connection.close()
    server.close()


def test_a_port_that_never_speaks_dask_is_refused_at_the_deadline(silent_port, tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(runner, "CONNECT_TIMEOUT_S", 0.3)
    config = tmp_path / "study.toml"
    config.write_text('[study]\ncontrollers = ["passive_off"]\n[[families]]\nsite = "firm"\n')
    out = tmp_path / "out"
    started = time.monotonic()
    address = f"tcp://127.0.0.1:{silent_port}"
    assert main(["study", "--config", str(config), "--scheduler", address, "--out", str(out)]) == 2
    assert time.monotonic() - started < 8
    err = capsys.readouterr().err
    assert f"--scheduler {address}: cannot connect" in err and "no Dask handshake within 0.3 s" in err
    assert not out.exists()


def test_nothing_listening_is_refused_naming_the_address(monkeypatch):
    monkeypatch.setattr(runner, "CONNECT_TIMEOUT_S", 0.3)
    with socket.socket() as probe:  # a port that was free a moment ago: nothing listens there
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    with pytest.raises(InputError, match=rf"--scheduler tcp://127.0.0.1:{port}: cannot connect"):
        runner.connect(f"tcp://127.0.0.1:{port}")


@pytest.mark.parametrize("command", ["study", "design"])
def test_workers_beside_a_scheduler_are_refused_by_every_command_before_any_connection(command, tmp_path, capsys):
    config = tmp_path / "c.toml"
    if command == "study":
        config.write_text('[study]\ncontrollers = ["passive_off"]\n[[families]]\nsite = "firm"\n')
    else:
        config.write_text((Path(__file__).resolve().parents[2] / "examples" / "design.toml").read_text())
    argv = [command, "--config", str(config), "--workers", "2", "--scheduler", "tcp://127.0.0.1:1"]
    assert main([*argv, "--out", str(tmp_path / "out")]) == 2
    assert "--workers 2 with --scheduler: the scheduler's cluster has its own workers" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
