"""``mrptmd calibrate``: the posterior of a candidate's constants (emcee, or nested sampling), resumable."""

from __future__ import annotations

from mrptmd.commands.options import add_command, progress

NAME = "calibrate"
# How calibrate's messages name a setting: its option as typed.
OPTIONS = {
    name: "--" + name.replace("_", "-")
    for name in (
        "family",
        "sampler",
        "zeta_free",
        "walkers",
        "steps",
        "effective",
        "live",
        "seed",
        "from_results",
        "workers",
        "scheduler",
        "out",
        "fresh",
    )
}

HELP = """\
The posterior of a model-form candidate's constants: the building's unknowns and the device law's
constants, fitted (in log) to the 40 El Centro passive-off and passive-on numbers of Tables 1-2, with iid
Gaussian log-ratio errors of unknown scale (marginalised, Jeffreys prior) and a uniform prior within the
model-form study's bounds. The least-squares optimum first, then emcee's ensemble sampler from a small ball
around it; the predictions at the 80 judged cells (El Centro semi-active, Mexico City) over the posterior.

Writes OUT/posterior_chain.h5 (the chain, written step by step), posterior_diagnostics.csv (per constant: mean,
sd, quantiles, R-hat, ESS, autocorrelation time), posterior_bands.csv (per judged cell: the published value and
the 5/50/95 % predictions) and posterior_facts.json. A rerun continues the stored chain to --steps in all (a chain
whose first step was interrupted is started again); a chain of another model, setting, records or walker count, or
a damaged one, is refused naming the file. --fresh removes what calibrate wrote in OUT (nothing else there) and
starts afresh.

--sampler nested (mechanisms only): the mechanism study's likelihood instead, one Gaussian error scale per group
(the rig at its stated precision, the displacement and the acceleration cells each a model discrepancy integrated
out), sampled by nested importance sampling (nautilus) twice, seeds SEED and SEED+1. Its draws are independent, so
the effective sample is the importance weights' and R-hat compares the two runs; converged when every R-hat is at
most 1.01 and the effective sample at least 400. Writes posterior_diagnostics.csv, posterior_predictive.csv (50 %
and 90 % bands with the discrepancy, per judged cell) and posterior_facts.json (coverage per table, the evidence of
each run, likelihood calls per second). Nested runs keep nothing to continue: a rerun samples again from the
start and writes its files anew.
"""


def add(sub, debug) -> None:
    parser = add_command(
        sub, NAME, debug, "the posterior of a model-form candidate's constants (MCMC), resumable", HELP
    )
    parser.add_argument(
        "--family",
        choices=("mechanisms", "model_forms"),
        default="mechanisms",
        help="whose candidates --model names: the mechanism study's (default) or the model-form study's",
    )
    parser.add_argument("--model", required=True, help="a candidate: published, torque_scale, backlash, ...")
    parser.add_argument("--zeta-free", action="store_true", help="fit the first-mode damping too (0.5-5 %%)")
    parser.add_argument(
        "--sampler",
        choices=("emcee", "nested"),
        default="emcee",
        help="emcee's chain (default), or nested sampling with the discrepancy likelihood, two runs (mechanisms)",
    )
    parser.add_argument("--walkers", type=int, help="emcee walkers (at least twice the constants)")
    parser.add_argument("--steps", type=int, help="emcee steps in all (a stored chain is continued)")
    parser.add_argument(
        "--effective", type=int, default=1000, help="nested: the effective sample each run reaches (default 1000)"
    )
    parser.add_argument(
        "--live",
        type=int,
        help="nested: live points (default 800); more explore separate valleys better, which R-hat between the runs "
        "tests",
    )
    parser.add_argument("--out", metavar="DIR", required=True, help="output folder (the chain and its summaries)")
    parser.add_argument("--records", metavar="DIR", help="earthquake records folder (default: $MRPTMD_RECORDS)")
    parser.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask scheduler")
    parser.add_argument("--workers", type=int, help="a local Dask cluster of N workers (default: in-process)")
    parser.add_argument("--seed", type=int, default=0, help="the sampler's seed for a new chain (default 0)")
    parser.add_argument(
        "--fresh", action="store_true", help="remove what calibrate wrote in OUT first (the chain, its summaries)"
    )
    parser.add_argument(
        "--from-results",
        metavar="DIR",
        help="start a mechanism's chain around the mechanism study's fit in DIR (default: build/results when it has "
        "one; otherwise the mechanism is fitted alone first)",
    )
    parser.set_defaults(func=run)


def option(name: str, value=None) -> str:
    """How calibrate's messages name a setting: its option as typed (``--walkers 4``, ``--zeta-free``)."""
    typed = OPTIONS[name]
    return typed if value is None or isinstance(value, bool) else f"{typed} {value}"


def run(args) -> int:
    from mrptmd.validation.api.calibration import CalibrationSpec, run_calibration

    spec = CalibrationSpec(
        args.model,
        family=args.family,
        sampler=args.sampler,
        zeta_free=bool(args.zeta_free),
        walkers=args.walkers,
        steps=args.steps,
        effective=args.effective,
        live=args.live,
        seed=args.seed,
        records=args.records,
        from_results=args.from_results,
        workers=args.workers,
        scheduler=args.scheduler,
        fresh=bool(args.fresh),
    )
    found = run_calibration(
        spec, args.out, option, log=progress, records_said=lambda f, source: print(f"records: {f} (from {source})")
    )
    facts = found.facts
    if args.sampler == "nested":
        word = "converged" if facts["converged"] else "NOT converged"
        print(
            f"calibrate: {args.model} by nested sampling, two runs: {word} (R-hat up to {facts['r_hat_max']:.4f}, "
            f"target {facts['targets']['r_hat']}; effective sample {facts['effective_sample']:.0f}, target "
            f"{facts['targets']['ess']}), {facts['calls_per_second']:.1f} likelihood calls/s; coverage of the "
            f"judged cells {facts['coverage']:.2f}; results in {found.out}"
        )
        return 0
    rate = facts["runs_per_second"]
    print(
        f"calibrate: {facts['steps']} steps x {facts['walkers']} walkers of {args.model}, "
        f"{'converged' if facts['converged'] else 'NOT converged'} (R-hat <= {facts['targets']['r_hat']} and bulk "
        f"ESS >= {facts['targets']['ess']} for every constant), acceptance "
        f"{facts['acceptance']:.2f}, coverage of the judged cells {facts['coverage']:.2f}"
        f"{f', {rate:.1f} evaluations/s' if rate else ''}; results in {found.out}"
    )
    return 0
