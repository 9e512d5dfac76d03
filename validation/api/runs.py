"""The long runs of the Python API: a damper design search (the command line's ``design``)."""

from __future__ import annotations

from os import PathLike

from mrptmd.validation.api.results import DesignResult


def design(
    config: str | PathLike,
    out: str | PathLike | None = None,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    generations: int | None = None,
    fresh: bool = False,
    log=print,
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
    log : callable, optional
        Progress lines.

    Returns
    -------
    DesignResult
    """
    from mrptmd.validation.design.config import load_design
    from mrptmd.validation.design.run import run_design

    loaded = load_design(config, generations=generations)
    found = run_design(loaded, out, scheduler=scheduler, workers=workers, fresh=fresh, log=log)
    return DesignResult.read(found.out)
