"""The design room's fixtures."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def client():
    """One in-process Dask cluster (one worker, one thread) for every design search of the session that is not
    about the cluster: no worker process to start, and what a worker caches (the compiled cores, a device's current
    law) is built once for all of them. The searches of the real local cluster of worker processes are the command
    line's (``design_run`` and tests/design/test_design_interrupt.py)."""
    from distributed import Client, LocalCluster

    cluster = LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None)
    client = Client(cluster)
    yield client
    client.close()
    cluster.close()


@pytest.fixture(scope="session", autouse=True)
def _maps_once():
    """A finished search maps the paper device and its chosen design (``design.run._map``, seconds each, on a fixed
    grid); the same device is the same map to the bit, so the design room's many finished searches map each device
    once in the session. The map is still the search's own function, called once per device."""
    import json

    from mrptmd.validation.design import run

    real, made = run._map, {}

    def once(device: dict, form: dict | None):
        key = json.dumps([device, form], sort_keys=True)
        if key not in made:
            made[key] = real(device, form)
        return made[key].copy()

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(run, "_map", once)
        yield
