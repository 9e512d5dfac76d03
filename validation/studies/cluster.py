"""The Dask client the studies of one validation run share: a LocalCluster of worker processes.

Independent fits (the model-form candidates, the mechanisms, the profile points) run as tasks on it. One thread per
worker, because each task's compiled calls are single-threaded; at most ``MAX_WORKERS`` workers, because a study has
about a dozen tasks and every worker process loads CasADi and the compiled cores once.
"""

from __future__ import annotations

import os
import time
from contextlib import contextmanager

MAX_WORKERS = 8


def default_workers() -> int:
    return max(1, min(os.cpu_count() or 1, MAX_WORKERS))


@contextmanager
def local_client(workers: int | None = None):
    from distributed import Client, LocalCluster

    cluster = LocalCluster(
        n_workers=workers or default_workers(), threads_per_worker=1, processes=True, dashboard_address=None
    )
    client = Client(cluster)
    try:
        yield client
    finally:
        client.close()
        cluster.close()


def gather(client, function, argument_lists, log, label: str) -> list:
    """``function`` of every argument list as tasks on ``client``, gathered in order; ``label: k/n done`` logged as
    each finishes (``label`` names the study and the stage, e.g. "[mechanisms] evidence")."""
    futures = [client.submit(function, *args, pure=False) for args in argument_lists]
    return wait_all(client, futures, log, label)


def wait_all(client, futures, log, label: str) -> list:
    """The results of ``futures`` in order, ``label: k/n done`` logged as each finishes."""
    from distributed import as_completed

    started = time.perf_counter()
    for done, _ in enumerate(as_completed(futures), start=1):
        log(f"{label}: {done}/{len(futures)} done ({time.perf_counter() - started:.0f} s)")
    return client.gather(futures)
