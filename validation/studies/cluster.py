"""The Dask client the studies of one validation run share: a LocalCluster of worker processes.

Independent fits (the model-form candidates, the mechanisms, the profile points) run as tasks on it. One thread per
worker, because each task's compiled calls are single-threaded; at most ``MAX_WORKERS`` workers, because a study has
about a dozen tasks and every worker process loads CasADi and the compiled cores once.
"""

from __future__ import annotations

import os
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
