"""Run a study on Dask: tasks to workers, results into a Parquet dataset, resumable, with progress.

The dataset is ``OUT/results/part-NNNNN.parquet``, one file per chunk of finished tasks (written atomically),
beside ``OUT/study.toml`` (the config as given), ``OUT/study_identity.json`` (what the results are the results
of, ``identity``) and ``OUT/provenance.json``; a synthetic motion's file is written into ``OUT/motions/`` by its
tasks as they run, so an interrupted study's folder holds the motions of the tasks that ran, and no more. A
re-run reads the task ids already in the dataset and submits only the others, so an interrupted study resumes
where it stopped; a re-run with a config (records, code) of another identity is refused, unless ``fresh`` empties
the folder first. A failed task is a row with status 'failed' and its reason, and is not retried unless
``retry_failed``; a retried task's new rows replace its old ones. One run at a time writes into a folder
(``mrptmd.base.locks``): a second is refused at once.

Executed on ``dask.distributed``: a ``LocalCluster`` with one single-threaded worker process per core unless an
existing scheduler's address (or a client) is given. The compiled building core is built once on the client
(cached on disk by hash) before any task is submitted; each worker process then loads it once, on its first task.
"""

from __future__ import annotations

import os
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from mrptmd.base.errors import InputError
from mrptmd.base.locks import output_lock
from mrptmd.base.outputs import copy_atomic
from mrptmd.base.paths import remove_outputs
from mrptmd.validation.building import simulation
from mrptmd.validation.building.synthetic_motions import read_motion
from mrptmd.validation.ensemble import tasks as ensemble_tasks
from mrptmd.validation.ensemble.config import Ahead, StudyConfig, Task, motion_files, parse_controller, tasks
from mrptmd.validation.ensemble.dataset import finished_ids, parts, read_part, rewrite_part, write_part
from mrptmd.validation.ensemble.identity import IDENTITY_NAME, check_resume, study_identity, write_identity
from mrptmd.validation.parameters import parameter_vector

# What a study writes into its folder, and all that ``fresh`` removes (nothing else of the folder is touched).
STUDY_OUTPUTS = ("results", "motions", "report", "study.toml", "provenance.json", IDENTITY_NAME)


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


def _drop_superseded(results: Path) -> int:
    """Remove from older parts the rows of tasks that a newer part holds again (a retried task); returns how many
    tasks' old rows went. Each part is rewritten atomically; a part left empty is removed."""
    found = parts(results)
    ids = {part: set(read_part(part, columns=["task_id"])["task_id"]) for part in found}
    newest = {task_id: part for part in found for task_id in ids[part]}
    dropped = 0
    for part in found:
        stale = {task_id for task_id in ids[part] if newest[task_id] != part}
        if not stale:
            continue
        keep = read_part(part)
        rewrite_part(part, keep[~keep["task_id"].isin(stale)])
        dropped += len(stale)
    return dropped


def _empty(out: Path, log) -> None:
    removed = remove_outputs(out, STUDY_OUTPUTS)
    if removed:
        log(f"[study] --fresh: removed {', '.join(removed)} from {out}")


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


@dataclass(frozen=True)
class _Step:
    """All a compiled core needs of a motion: its time step."""

    dt: float


def prebuild(config: StudyConfig, work: list[Task]) -> None:
    """Compile every building core the tasks need, once, here: workers then load them from the disk cache. A core
    depends on the motion only through its time step: a record's as read, a synthetic motion's as its file will
    be read (``SyntheticMotion.dt``), without making the motion."""
    seen = set()
    for task in work:
        kind, _ = parse_controller(task.controller)
        mode = {"no_tmd": "no_tmd", "stft": "semi_active", "amplitude_aware": "semi_active"}.get(kind, "passive_off")
        if mode == "no_tmd":
            continue
        if task.synthetic is not None:
            record = _Step(task.synthetic.dt)
        else:
            record = read_motion(task.motion, task.motion_sha256)
        key = (record.dt, mode, tuple(sorted(task.building.items())), task.variant.name)
        if key in seen:
            continue
        seen.add(key)
        p, _ = ensemble_tasks.building_design(task.building, task.variant.device)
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
    thread.join(timeout_s + min(timeout_s, 2.0))  # a refusal arrives at the timeout; a silent port is given up
    if "client" in outcome:
        return outcome["client"]
    error = outcome.get("error")
    reason = f"{type(error).__name__}: {error}" if error else f"no Dask handshake within {timeout_s:g} s"
    raise InputError(f"--scheduler {scheduler}: cannot connect to a Dask scheduler there ({reason})")


def _client(scheduler: str | None, workers: int | None):
    from distributed import Client, LocalCluster

    if scheduler:
        return connect(scheduler)
    from mrptmd.validation.ensemble.quiet import WORKER_PRELOAD, workers_starting

    # The workers leave Ctrl-C to this process, which keeps what finished and closes them (``quiet``).
    with workers_starting():
        cluster = LocalCluster(
            n_workers=workers or os.cpu_count() or 1,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            # No dashboard, but the scheduler's HTTP server (health, metrics) still starts, by default on 8787: on
            # any free port instead, so a second cluster on the machine starts without a warning that it is taken.
            scheduler_kwargs={"dashboard_address": ":0"},
            preload=[WORKER_PRELOAD],
        )
        return Client(cluster)


def client_for(scheduler: str | None, workers: int | None):
    """A client as ``run_study`` makes one: of the scheduler at ``scheduler``, else of a LocalCluster of ``workers``
    single-threaded worker processes (default one per core)."""
    return _client(scheduler, workers)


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
    fresh: bool = False,
) -> StudyRun:
    """Every task of ``config`` not yet in ``out``; returns what was run and how fast. ``fresh`` empties the
    study's files from ``out`` first; without it, ``out`` must hold no results or results of this same study."""
    out = Path(out)
    with output_lock(out, f"study --config {config.path}", notice=log):
        return _run_study(config, out, scheduler, workers, client, max_tasks, retry_failed, log, progress_stream, fresh)


def _run_study(config, out, scheduler, workers, client, max_tasks, retry_failed, log, progress_stream, fresh):
    from distributed import as_completed

    from mrptmd.validation.studies.provenance import write_provenance

    identity = study_identity(config, progress_stream)
    if fresh:
        _empty(out, log)
    check_resume(out, identity)
    results = out / "results"
    results.mkdir(parents=True, exist_ok=True)
    work = tasks(config, motion_files(config, out / "motions"), progress_stream)  # no synthetic motion made here
    copy_atomic(config.path, out / "study.toml")
    write_identity(out, identity)
    stale = _drop_superseded(results)  # an interrupted retry's older rows
    if stale:
        log(f"[study] {stale} tasks run again earlier: their older rows removed")
    loaded, unreadable = {}, {}
    records = {t.motion: t for t in work if t.synthetic is None}.values()  # synthetic motions are made by their tasks
    reading = Ahead("reading records", len(records), progress_stream)
    for task in records:  # read and checked once; a bad file's tasks fail, the rest go on
        f = task.motion
        try:
            loaded[f.stem] = read_motion(f, task.motion_sha256)
        except (InputError, OSError) as err:
            unreadable[f] = str(err)
            log(f"[study] {f.name}: {err}; its tasks are recorded as failed")
        reading.step()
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
            "families": list(config.families),  # synthetic motions: written into motions/ as their tasks run
            "identity_sha256": identity["sha256"],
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
                law_map_csv=maps.get(task.variant.name),
                pure=False,
            )
            for task in todo
        ]
        for future in as_completed(futures):
            frame = future.result()
            buffer.append(frame)  # first: an interrupt from here on keeps this task (written in ``finally``)
            bad = bool((frame["status"] == "failed").any())
            failed += bad
            progress.update(bad)
            if len(buffer) >= config.chunk_size:
                write_part(results, pd.concat(buffer, ignore_index=True))
                buffer = []
    finally:
        if buffer:  # an interrupted run keeps what finished
            write_part(results, pd.concat(buffer, ignore_index=True))
        _drop_superseded(results)  # the retried tasks' old rows
        if own:
            cluster = getattr(client, "cluster", None)
            client.close()
            if cluster is not None:
                cluster.close()
    seconds = time.perf_counter() - started
    return StudyRun(len(work), skipped, len(todo), failed, seconds, n_workers)
