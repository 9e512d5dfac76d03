"""Calibrate of the Python API: the posterior of a candidate's constants, the one checker and runner the command
line's ``calibrate`` calls too (it names its options, the API its arguments, in the same messages)."""

from __future__ import annotations

import tempfile
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

from mrptmd.base.errors import InputError, check_path_text
from mrptmd.validation.api.results import PosteriorResult

FAMILIES = ("mechanisms", "model_forms")
SAMPLERS = ("emcee", "nested")
EFFECTIVE_RANGE = (100, 10**6)
LIVE_RANGE = (50, 20000)
WORKERS_RANGE = (1, 256)


_NAME_ONLY = object()


def argument(name: str, value=_NAME_ONLY) -> str:
    """How a message names a setting from Python: ``walkers = 4`` (or ``walkers``, its name alone)."""
    return name if value is _NAME_ONLY else f"{name} = {value!r}"


@dataclass(frozen=True)
class CalibrationSpec:
    """One posterior run's settings: the candidate, its sampler and sizes, its records and starting fit, the cluster.

    Nothing is checked until ``constants`` (which ``calibrate`` calls before any work).

    Parameters
    ----------
    model : str
        A candidate of ``family``: a mechanism (``table_highpass``, ``backlash``, ...) or a model form.
    family : {"mechanisms", "model_forms"}
        Whose candidates ``model`` names.
    sampler : {"emcee", "nested"}
        emcee's ensemble chain (``walkers``, ``steps``; continued by a rerun) or nested importance sampling, two
        runs to ``effective`` draws (mechanisms only; R-hat between the runs). Default ``nested`` here, the sampler
        whose runs converge for the defended model (the command line's default is ``emcee``).
    zeta_free : bool
        Model forms: fit the first-mode damping too (0.5-5 %).
    walkers, steps : int, optional
        emcee's walkers (at least twice the constants) and steps in all.
    effective : int
        Nested: each run's effective sample, 100-1000000 (default 1000).
    live : int, optional
        Nested: its live points, 50-20000 (default 800).
    seed : int
        emcee's seed, or the first nested run's (the second takes ``seed + 1``); 0 to 2**32 - 1.
    records : path, optional
        The records folder (default: ``MRPTMD_RECORDS``, else ``../shared/records``, else the project's
        ``build/records``).
    from_results : path, optional
        A validation run's results whose mechanism fit starts the chain (default: the project's, when there).
    workers, scheduler : optional
        A local cluster of ``workers`` processes, or a running scheduler's address; neither: in this process.
    fresh : bool
        Remove what calibrate wrote in the output folder first (the chain and its summaries, nothing else there),
        so the run starts afresh; without it an emcee chain stored there is continued.

    Examples
    --------
    >>> import mrptmd
    >>> spec = mrptmd.CalibrationSpec("table_highpass")
    >>> spec.family, spec.sampler, spec.effective
    ('mechanisms', 'nested', 1000)
    """

    model: str
    family: str = "mechanisms"
    sampler: str = "nested"
    zeta_free: bool = False
    walkers: int | None = None
    steps: int | None = None
    effective: int = 1000
    live: int | None = None
    seed: int = 0
    records: str | None = None
    from_results: str | None = None
    workers: int | None = None
    scheduler: str | None = None
    fresh: bool = False

    def constants(self, named: Callable[[str, object], str] = argument) -> int:
        """How many constants the candidate fits, every setting checked first.

        Parameters
        ----------
        named : callable, optional
            How a refusal names a setting, given its name and value: the API's ``walkers = 4`` (the default), the
            command line's options.

        Returns
        -------
        int
            The number of constants fitted; a setting outside what the run accepts is refused (``InputError``),
            by name.

        Examples
        --------
        >>> import mrptmd
        >>> mrptmd.CalibrationSpec("table_highpass").constants()
        5
        >>> spec = mrptmd.CalibrationSpec("published", family="model_forms",
        ...                               sampler="emcee", walkers=6, steps=2)
        >>> spec.constants()
        3
        >>> spec = mrptmd.CalibrationSpec("table_highpass", walkers=8)
        >>> spec.constants()  # doctest: +ELLIPSIS
        Traceback (most recent call last):
            ...
        mrptmd.base.errors.InputError: walkers and steps are emcee's: ...
        """
        from mrptmd.validation.numerics import posterior
        from mrptmd.validation.studies import mechanism_problem, model_form_study, posterior_study

        for name in ("walkers", "steps", "effective", "live", "seed", "workers"):
            value = getattr(self, name)
            if value is not None and (isinstance(value, bool) or not isinstance(value, int)):
                raise InputError(f"{named(name, value)}: a whole number")
        if self.effective is None:
            raise InputError(f"{named('effective', None)}: a whole number (the nested runs' effective sample)")
        if self.family not in FAMILIES:
            raise InputError(f"{named('family', self.family)}: one of {', '.join(FAMILIES)}")
        if self.sampler not in SAMPLERS:
            raise InputError(f"{named('sampler', self.sampler)}: one of {', '.join(SAMPLERS)}")
        if self.family == "mechanisms":
            chosen = mechanism_problem.mechanism(self.model)  # unknown: refused with a suggestion
            if self.zeta_free:
                raise InputError(
                    f"{named('zeta_free', True)} goes with {named('family', 'model_forms')}: a mechanism always fits "
                    "zeta_1 (0.1-10 %)"
                )
            k = len(mechanism_problem.BUILDING) + len(chosen.device) + len(chosen.chain)
            if self.from_results and not (Path(self.from_results) / "mechanism_facts.json").is_file():
                raise InputError(
                    f"{named('from_results', self.from_results)}: no mechanism_facts.json there (a validate run with "
                    "the records writes one)"
                )
        else:
            if self.from_results:
                raise InputError(
                    f"{named('from_results', self.from_results)}: a mechanism's starting fit; a model form's chain "
                    "starts from its own fit"
                )
            candidate = posterior_study.candidate_named(self.model)
            setting = model_form_study.SETTINGS[1] if self.zeta_free else model_form_study.SETTINGS[0]
            k = len(model_form_study.fitted_constants(candidate, setting))
        if self.sampler == "nested":
            if self.family != "mechanisms":
                raise InputError(
                    f"{named('sampler', 'nested')} goes with {named('family', 'mechanisms')} (its likelihood is the "
                    "mechanisms')"
                )
            if self.walkers is not None or self.steps is not None:
                raise InputError(
                    f"{named('walkers')} and {named('steps')} are emcee's: {named('sampler', 'nested')} runs to its "
                    "effective sample"
                )
            if not EFFECTIVE_RANGE[0] <= self.effective <= EFFECTIVE_RANGE[1]:
                raise InputError(f"{named('effective', self.effective)}: allowed {EFFECTIVE_RANGE[0]}-1000000")
            if self.live is not None and not LIVE_RANGE[0] <= self.live <= LIVE_RANGE[1]:
                raise InputError(f"{named('live', self.live)}: allowed {LIVE_RANGE[0]}-{LIVE_RANGE[1]}")
        else:
            if self.walkers is None or self.steps is None:
                raise InputError(
                    f"{named('sampler', 'emcee')} needs {named('walkers')} and {named('steps')} (or use "
                    f"{named('sampler', 'nested')})"
                )
            if self.walkers < 2 * k:
                raise InputError(
                    f"{named('walkers', self.walkers)}: allowed >= {2 * k} (twice the {k} constants {self.model} fits"
                    f"{' with zeta_1 free' if self.zeta_free else ''})"
                )
            if self.steps < 1:
                raise InputError(f"{named('steps', self.steps)}: allowed >= 1")
        if self.workers is not None and not WORKERS_RANGE[0] <= self.workers <= WORKERS_RANGE[1]:
            raise InputError(f"{named('workers', self.workers)}: allowed {WORKERS_RANGE[0]}-{WORKERS_RANGE[1]}")
        # Before the optimum: RandomState refuses a seed only after it. The second nested run takes seed + 1.
        top = posterior.MAX_SEED - (self.sampler == "nested")
        if not 0 <= self.seed <= top:
            raise InputError(f"{named('seed', self.seed)}: allowed 0-{top}")
        if self.workers is not None and self.scheduler:
            raise InputError(
                f"{named('workers', self.workers)} with {named('scheduler', self.scheduler)}: the scheduler's "
                "workers are used; give one of them"
            )
        return k


def default_results() -> str | None:
    """The project's validate results, when a mechanism study is in them: a chain starts around its fit."""
    from mrptmd.base.paths import project_folder

    folder = project_folder()
    results = folder / "build" / "results" if folder else None
    return str(results) if results and (results / "mechanism_facts.json").is_file() else None


def check_starting_fit(results, model: str, given: bool, named: Callable[[str, object], str] = argument) -> None:
    """``results/mechanism_facts.json``, the fit a mechanism's chain starts around, read and checked: one that is
    not the mechanism study's facts is refused naming it, what is wrong and what to do (``given``: named by
    ``from_results``; else the project's validate results, read by default)."""
    from mrptmd.validation.result_files import read_mechanism_start

    if given:
        remedy = f"give another {named('from_results')} folder, or none to fit {model} alone first"
    else:
        remedy = (
            f"these are the project's validate results, read by default: run `mrptmd validate` (or `make validate`) "
            f"again to write them, or give {named('from_results')} DIR"
        )
    read_mechanism_start(results, model, remedy)


def writable_folder(text, named: Callable[[str, object], str] = argument) -> Path:
    """The output folder, its name checked (UTF-8, not too long: ``check_path_text``), created and probed for
    writing before any work starts."""
    path = check_path_text(str(text), named("out", str(text)))
    try:
        if path.exists() and not path.is_dir():
            raise InputError(f"{named('out', str(text))}: is a file; give a folder for the output")
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=path):
            pass
    except OSError as err:
        raise InputError(f"{named('out', str(text))}: cannot write there ({err.strerror or err})") from None
    return path


def run_calibration(
    spec: CalibrationSpec, out, named: Callable[[str, object], str] = argument, log=print, records_said=None
) -> PosteriorResult:
    """``spec`` checked, its records read, then the posterior into ``out`` (locked against a second writer; SIGTERM
    stops it as Ctrl-C does). ``records_said``: told the records folder found, before any work."""
    from mrptmd.base.locks import output_lock, terminate_as_interrupt
    from mrptmd.base.paths import remove_outputs
    from mrptmd.validation.building.records import RECORDS, find_records, load_record, needs_records
    from mrptmd.validation.numerics import posterior
    from mrptmd.validation.studies import posterior_study

    spec.constants(named)
    start_from = None
    if spec.family == "mechanisms":  # a damaged starting fit refused before any work
        start_from = spec.from_results or default_results()
        if start_from:
            check_starting_fit(start_from, spec.model, bool(spec.from_results), named)
    if spec.sampler == "emcee" and not spec.fresh:  # so is a damaged stored chain (--fresh removes it)
        posterior.read_chain(Path(out) / posterior_study.CHAIN_FILE)
    folder, source = find_records(spec.records)
    if folder is None:
        raise InputError(needs_records(f"calibrate {spec.model}", source))
    if records_said is not None:
        records_said(folder, source)
    for name in RECORDS:  # a missing or malformed record refused before any work
        load_record(name, folder)
    if spec.family == "mechanisms":
        factory = posterior_study.MechanismPosterior(spec.model, str(folder), start_from=start_from)
    else:
        factory = posterior_study.ModelFormProblem(spec.model, bool(spec.zeta_free), str(folder))
    client = None
    if spec.scheduler:  # reached (or refused) before the output folder is touched
        from mrptmd.validation.ensemble.runner import connect

        client = connect(spec.scheduler)
    try:
        out = writable_folder(out, named)
        with terminate_as_interrupt(), output_lock(out, f"calibrate --model {spec.model}"):
            if spec.fresh:  # within the lock, so after the folder is found to be calibrate's (or nobody's)
                removed = remove_outputs(out, posterior_study.OUTPUTS)
                if removed:
                    log(f"[posterior] --fresh: removed {', '.join(removed)} from {out}")
            if client is None and spec.workers is not None:
                from mrptmd.validation.ensemble.runner import client_for

                client = client_for(None, spec.workers)
            if spec.sampler == "nested":
                live = posterior_study.NESTED.live if spec.live is None else spec.live
                settings = replace(posterior_study.NESTED, effective=spec.effective, live=live)
                seeds = (spec.seed, spec.seed + 1)
                posterior_study.run_nested_posterior(factory, out, settings, seeds, client=client, log=log)
            else:
                posterior_study.run_posterior(
                    factory, out, spec.walkers, spec.steps, client=client, seed=spec.seed, log=log
                )
    finally:
        if client is not None:
            client.close()
    return PosteriorResult.read(out)


def calibrate(model: str, out, *, log=print, **settings) -> PosteriorResult:
    """The posterior of ``model``'s constants into ``out``.

    Every setting is checked and the records read before any work; the run is locked against a second writer of
    ``out``.

    Parameters
    ----------
    model : str
        A mechanism (``table_highpass``, ``backlash``, ...) or, with ``family="model_forms"``, a model form.
    out : path
        The folder to write (created; one writer at a time).
    log : callable, optional
        Progress lines.
    **settings
        ``CalibrationSpec``'s other fields (``family``, ``sampler``, ``walkers``, ``steps``, ``effective``,
        ``live``, ``seed``, ``records``, ``from_results``, ``workers``, ``scheduler``, ``fresh``); nested sampling
        of a mechanism by default.

    Returns
    -------
    PosteriorResult
        The run's outcome, read back from ``out``.

    Examples
    --------
    A run needs the records and thousands of likelihood evaluations, so it is not run here:

    >>> import mrptmd
    >>> out = "build/posterior"
    >>> found = mrptmd.calibrate("table_highpass", out)  # doctest: +SKIP
    >>> found.plot()  # doctest: +SKIP

    A setting it would not use is refused at once, by its name, before any folder is made:

    >>> mrptmd.calibrate("table_highpass", out, chains=4)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
        ...
    mrptmd.base.errors.InputError: calibrate: unknown setting(s) chains; ...
    """
    allowed = [name for name in CalibrationSpec.__dataclass_fields__ if name != "model"]
    unknown = sorted(set(settings) - set(allowed))
    if unknown:
        raise InputError(f"calibrate: unknown setting(s) {', '.join(unknown)}; allowed: {', '.join(allowed)}")
    return run_calibration(CalibrationSpec(model, **settings), out, log=log)
