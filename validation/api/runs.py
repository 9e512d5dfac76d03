"""The long runs of the Python API: a damper design search (the command line's ``design``)."""

from __future__ import annotations

import sys
from os import PathLike

from mrptmd.errors import InputError
from mrptmd.validation.api.results import DesignResult


def design(
    config: str | PathLike,
    out: str | PathLike | None = None,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    generations: int | None = None,
    fresh: bool = False,
    in_process: bool = False,
    log=print,
    progress=sys.stderr,
) -> DesignResult:
    """Search for a damper for the buildings and motions of a design file, judge it on the held-out motions and
    beside the best passive TMD found by the same search; resumes from ``out``'s stored evaluations.

    Parameters
    ----------
    config : path
        A design file (``examples/design.toml`` shows every table); each problem in it is reported at once.
    out : path, optional
        The folder to write (default ``build/design/<name>``).
    workers, scheduler : optional
        A local Dask cluster of ``workers`` processes (default: the machine's cores), or the address of a running
        scheduler.
    generations : int, optional
        A cap on the generations in place of the file's.
    fresh : bool, optional
        Remove ``out``'s earlier evaluations first.
    in_process : bool, optional
        Evaluate in this process, one candidate at a time: no worker processes are started, so a script that calls
        this needs no ``if __name__ == "__main__"`` guard (worker processes import the calling script again).
    log : callable, optional
        What the search says it does (a line each: the stages, the stopping rule, the verdict).
    progress : file, optional
        Where each generation's counts are written (default stderr; None: nowhere).

    Returns
    -------
    DesignResult
    """
    from mrptmd.validation.design.config import load_design
    from mrptmd.validation.design.run import run_design

    loaded = load_design(config, generations=generations)
    if in_process and (workers is not None or scheduler):
        raise InputError("in_process = True runs no cluster: give it without workers and scheduler")
    client = None
    if in_process:
        from distributed import Client, LocalCluster

        client = Client(LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None))
    try:
        found = run_design(
            loaded, out, client=client, scheduler=scheduler, workers=workers, fresh=fresh, log=log, progress=progress
        )
    finally:
        if client is not None:
            cluster = client.cluster
            client.close()
            cluster.close()
    return DesignResult.read(found.out)
