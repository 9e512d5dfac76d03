"""Run a study on Dask: tasks to workers, results into a Parquet dataset, resumable, with progress.

The dataset is ``OUT/results/part-NNNNN.parquet``, one file per chunk of finished tasks (written atomically),
beside ``OUT/study.toml`` (the config as given) and ``OUT/provenance.json``. A re-run reads the task ids already
in the dataset and submits only the others, so an interrupted study resumes where it stopped; a failed task is a
row with status 'failed' and its reason, and is not retried unless ``retry_failed``.

Executed on ``dask.distributed``: a ``LocalCluster`` with one single-threaded worker process per core unless an
existing scheduler's address (or a client) is given. The compiled building core is built once on the client
(cached on disk by hash) before any task is submitted; each worker process then loads it once, on its first task.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from mrptmd.errors import InputError
from mrptmd.validation.building import simulation
from mrptmd.validation.ensemble import tasks as ensemble_tasks
from mrptmd.validation.ensemble.config import StudyConfig, Task, motion_files, parse_controller, tasks
from mrptmd.validation.ensemble.dataset import finished_ids
from mrptmd.validation.parameters import parameter_vector


@dataclass
class StudyRun:
    tasks_total: int
    tasks_skipped: int
    tasks_run: int
    tasks_failed: int
    seconds: float
    workers: int

    @property
    def tasks_per_second(self) -> float:
        return self.tasks_run / self.seconds if self.seconds > 0 else float("nan")


def _write_part(results: Path, frames: list[pd.DataFrame]) -> None:
    existing = [int(p.stem.split("-")[1]) for p in results.glob("part-*.parquet")]
    number = max(existing, default=-1) + 1
    target = results / f"part-{number:05d}.parquet"
    staging = results / f".part-{number:05d}.parquet.tmp"
    pd.concat(frames, ignore_index=True).to_parquet(staging, index=False)
    staging.rename(target)  # a reader (or a resumed run) never sees half a file


def _law_maps(config: StudyConfig, log) -> dict[str, str] | None:
    """Per variant, the coarse resonance map (CSV) its amplitude-aware controller's law is fitted from on a worker:
    the law belongs to the variant's own device (parameters and device form)."""
    if "amplitude_aware" not in config.controllers:
        return None
    from mrptmd.validation.device.amplitude_map import resonance_map
    from mrptmd.validation.studies.controller_study import FALLBACK_MAP

    maps = {}
    for variant in config.variants:
        log(f"[study] mapping the resonance over current and amplitude for {variant.name!r} (amplitude-aware law)")
        table = resonance_map(
            *FALLBACK_MAP, p=parameter_vector(variant.device), device=variant.device_form(), log=lambda *_: None
        )
        maps[variant.name] = table.to_csv(index=False)
    return maps


def prebuild(config: StudyConfig, work: list[Task]) -> None:
    """Compile every building core the tasks need, once, here: workers then load them from the disk cache."""
    for task in work:
        record = ensemble_tasks._record(str(task.motion), task.motion_sha256)
        p, _ = ensemble_tasks.building_design({**config.building, **task.variant.building}, task.variant.device)
        kind, _ = parse_controller(task.controller)
        mode = {"no_tmd": "no_tmd", "stft": "semi_active", "amplitude_aware": "semi_active"}.get(kind, "passive_off")
        simulation.prepare(record, mode, p, device=task.variant.device_form())  # cached: a repeat costs a lookup


class _Progress:
    """One line rewritten in place on a terminal; a new line every tenth of the work in a log file."""

    def __init__(self, total: int, stream=sys.stderr):
        self.total, self.done, self.failed, self.stream = total, 0, 0, stream
        self.started, self.last, self.decile = time.perf_counter(), 0.0, 0
        self.terminal = getattr(stream, "isatty", lambda: False)()

    def update(self, failed: bool) -> None:
        self.done += 1
        self.failed += failed
        now = time.perf_counter()
        decile = 10 * self.done // self.total
        due = now - self.last > 0.5 if self.terminal else decile > self.decile
        if not (due or self.done == self.total):
            return
        self.last, self.decile = now, decile
        rate = self.done / max(now - self.started, 1e-9)
        left = (self.total - self.done) / rate if rate > 0 else float("inf")
        line = (
            f"[study] {self.done}/{self.total} done, {self.failed} failed, {rate:.1f} tasks/s, about {left:.0f} s left"
        )
        end = "\n" if (self.done == self.total or not self.terminal) else ""
        self.stream.write(("\r" + line + "   " if self.terminal else line) + end)
        self.stream.flush()


CONNECT_TIMEOUT_S = 10.0


def connect(scheduler: str, timeout_s: float | None = None):
    """A client of the scheduler at ``scheduler``, or an ``InputError`` within about ``timeout_s`` seconds.

    distributed's own timeout bounds the TCP connect but not the handshake: a port that accepts and never speaks
    Dask would hold ``Client`` forever. So the attempt runs in a thread of its own and is given up at the deadline.
    """
    from distributed import Client

    timeout_s = CONNECT_TIMEOUT_S if timeout_s is None else timeout_s
    outcome = {}

    def attempt():
        try:
            outcome["client"] = Client(scheduler, timeout=timeout_s)
        except Exception as err:  # refused, unreachable, not an address: all the same answer to the user
            outcome["error"] = err

    thread = threading.Thread(target=attempt, name="mrptmd-connect", daemon=True)
    thread.start()
    thread.join(timeout_s + 2.0)
    if "client" in outcome:
        return outcome["client"]
    error = outcome.get("error")
    reason = f"{type(error).__name__}: {error}" if error else f"no Dask handshake within {timeout_s:g} s"
    raise InputError(f"--scheduler {scheduler}: cannot connect to a Dask scheduler there ({reason})")


def _client(scheduler: str | None, workers: int | None):
    from distributed import Client, LocalCluster

    if scheduler:
        return connect(scheduler)
    cluster = LocalCluster(
        n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True, dashboard_address=None
    )
    return Client(cluster)


def run_study(
    config: StudyConfig,
    out: Path,
    scheduler: str | None = None,
    workers: int | None = None,
    client=None,
    max_tasks: int | None = None,
    retry_failed: bool = False,
    log=print,
    progress_stream=sys.stderr,
) -> StudyRun:
    """Every task of ``config`` not yet in ``out``; returns what was run and how fast."""
    from distributed import as_completed

    from mrptmd.validation.studies.provenance import write_provenance

    out = Path(out)
    results = out / "results"
    results.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(config.path, out / "study.toml")
    files = motion_files(config, out / "motions")
    loaded, unreadable = {}, {}
    for f in files:  # read and checked once here; a bad file's tasks become failed rows, the study goes on
        try:
            loaded[f.stem] = ensemble_tasks._record(str(f), hashlib.sha256(f.read_bytes()).hexdigest())
        except (ValueError, OSError) as err:
            unreadable[f] = str(err)
            log(f"[study] {f.name}: {err}; its tasks are recorded as failed")
    work = tasks(config, files)
    done = finished_ids(results, include_failed=not retry_failed)
    todo = [t for t in work if t.id not in done]
    if max_tasks is not None:
        todo = todo[:max_tasks]
    write_provenance(
        out / "provenance.json",
        parameter_vector=parameter_vector(),
        records=loaded,
        settings={
            "study": str(config.path),
            "tasks": len(work),
            "variants": [vars(v) for v in config.variants],
            "building": config.building,
        },
    )
    skipped = sum(t.id in done for t in work)
    log(f"[study] {len(work)} tasks: {skipped} already done, {len(todo)} to run")
    if not todo:
        return StudyRun(len(work), skipped, 0, 0, 0.0, 0)
    law_maps = _law_maps(config, log)
    prebuild(config, [t for t in todo if t.motion not in unreadable])
    own = client is None
    if own:
        client = _client(scheduler, workers)
    n_workers = len(client.scheduler_info().get("workers", {}))
    log(f"[study] {n_workers} workers ({'scheduler ' + scheduler if scheduler else 'local cluster'})")
    started = time.perf_counter()
    progress = _Progress(len(todo), progress_stream)
    buffer, failed = [], 0
    try:
        # Each map travels to the workers once, not with every task.
        maps = {name: client.scatter(csv, broadcast=True) for name, csv in (law_maps or {}).items()}
        futures = [
            client.submit(
                ensemble_tasks.run,
                task,
                config_building=config.building,
                law_map_csv=maps.get(task.variant.name),
                pure=False,
            )
            for task in todo
        ]
        for future in as_completed(futures):
            frame = future.result()
            bad = bool((frame["status"] == "failed").any())
            failed += bad
            progress.update(bad)
            buffer.append(frame)
            if len(buffer) >= config.chunk_size:
                _write_part(results, buffer)
                buffer = []
    finally:
        if buffer:  # an interrupted run keeps what finished
            _write_part(results, buffer)
        if own:
            cluster = getattr(client, "cluster", None)
            client.close()
            if cluster is not None:
                cluster.close()
    seconds = time.perf_counter() - started
    return StudyRun(len(work), skipped, len(todo), failed, seconds, n_workers)
