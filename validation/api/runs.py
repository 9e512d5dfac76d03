"""The long runs of the Python API: a damper design search (the command line's ``design``)."""

from __future__ import annotations

import sys
from os import PathLike

from mrptmd.base.errors import InputError
from mrptmd.validation.api.results import DesignResult


def design(
    config,
    out: str | PathLike | None = None,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    client=None,
    generations: int | None = None,
    fresh: bool = False,
    in_process: bool = False,
    log=print,
    progress=sys.stderr,
    finish=None,
) -> DesignResult:
    """Search for a damper for the buildings and motions of a design file.

    The design chosen is judged on the held-out motions and beside the best passive TMD the same search finds; a
    search resumes from ``out``'s stored evaluations.

    Parameters
    ----------
    config : path or DesignConfig
        A design file (``examples/design.toml`` shows every table; each problem in it is reported at once), or one
        already loaded.
    out : path, optional
        The folder to write (default ``build/design/<name>``).
    workers, scheduler, client : optional
        A local Dask cluster of ``workers`` processes (default: the machine's cores), the address of a running
        scheduler, or a Dask client of your own (left open).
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
    finish : callable, optional
        Called with the folder the finished files are written in (inside ``out``) once they all are, before they
        are moved into ``out`` together; what it adds there moves in with them (the command line draws its
        ``report/`` so). An earlier ``out/report`` is replaced by what it draws, or removed without it: it would
        describe the earlier run's files.

    Returns
    -------
    DesignResult
        The outcome, read back from the folder written.

    Examples
    --------
    A design file of the smallest useful size (``examples/design.toml`` shows every table):

    >>> import tempfile
    >>> from pathlib import Path
    >>> import mrptmd
    >>> folder = tempfile.TemporaryDirectory()
    >>> config = Path(folder.name) / "small_design.toml"
    >>> _ = config.write_text(
    ...     '[design]\\ncontrollers = ["passive"]\\n'
    ...     'objectives = ["p50:rms_disp_top", "p90:peak_drift"]\\n'
    ...     "population = 4\\ngenerations = 2\\nseeds = [1]\\n"
    ...     "fragility_scales = [1.0]\\ndetuning = [1.0]\\n"
    ...     "[levels]\\ndesign = 1.0\\n"
    ...     "[baseline]\\npopulation = 4\\ngenerations = 1\\n[building]\\n"
    ...     '[[motions]]\\nsite = "firm"\\ndesign = 2\\nheld_out = 2\\nseed = 100\\n'
    ... )

    Its search takes about a minute, so it is not run here:

    >>> out = Path(folder.name) / "design"
    >>> found = mrptmd.design(config, out, in_process=True)  # doctest: +SKIP
    >>> found.plot("held_out")  # doctest: +SKIP

    Settings that contradict each other are refused before any evaluation:

    >>> mrptmd.design(config, in_process=True, workers=2)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
        ...
    mrptmd.base.errors.InputError: in_process = True runs no cluster: ...
    >>> folder.cleanup()
    """
    from mrptmd.validation.design.config import DesignConfig, load_design
    from mrptmd.validation.design.run import run_design

    if isinstance(config, DesignConfig):
        if generations is not None:
            raise InputError("generations: a cap for a design file; a loaded DesignConfig has its own")
        loaded = config
    else:
        loaded = load_design(config, generations=generations)
    if in_process and (workers is not None or scheduler or client is not None):
        raise InputError("in_process = True runs no cluster: give it without workers, scheduler and client")
    own = None
    if in_process:
        from distributed import Client, LocalCluster

        own = client = Client(LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None))
    try:
        found = run_design(
            loaded,
            out,
            client=client,
            scheduler=scheduler,
            workers=workers,
            fresh=fresh,
            log=log,
            progress=progress,
            finish=finish,
        )
    finally:
        if own is not None:
            cluster = own.cluster
            own.close()
            cluster.close()
    return DesignResult.read(found.out)
