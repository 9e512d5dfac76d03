"""The benchmark cases of ``make bench`` / ``mrptmd bench``: each implementation beside its baseline.

Writes ``build/bench/bench.csv`` (case, implementation, size, median_s, min_s, max_s, max_error,
ratio_vs_baseline), ``build/bench/scaling.csv`` and ``build/bench/scaling.png`` (time against size,
log-log, with the fitted exponents). ``max_error`` is the largest relative transmissibility error
against the CasADi event-located reference on the fixed points ``integrator_checks.AGREEMENT_CASES``
(for the building cases: against the same simulation in CasADi's virtual machine; for the design search's
generation: the Dask workers' answers against the in-process loop's).
"""

from __future__ import annotations

import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pandas as pd

from mrptmd.validation.building import batch, identification, simulation
from mrptmd.validation.building.controllers import StftController
from mrptmd.validation.building.records import RECORDS, Record, load_record
from mrptmd.validation.device import integrator_checks
from mrptmd.validation.device.sine import sine_response
from mrptmd.validation.published.registry import load_published_tables
from mrptmd.validation.studies import seismic_study

from .baselines import sine_run_solve_ivp
from .harness import Table, Timing, time_call

FIGURE5_CURRENTS = (0.0, 0.5, 1.0, 1.5, 1.8, 2.0, 2.5, 3.0)
POINT = (4.3, 1.8)  # the passive-on tuning near its resonance


def _grid(step_hz: float):
    freqs = np.round(np.arange(1.0, 10.0 + step_hz / 2, step_hz), 6)
    cc, ff = np.meshgrid(FIGURE5_CURRENTS, freqs, indexing="ij")
    return ff.ravel(), cc.ravel()


class _References:
    """Event-located transmissibility at the fixed points, per coupling, computed once."""

    def __init__(self, log):
        cases = integrator_checks.AGREEMENT_CASES
        self.freqs = np.array([c[0] for c in cases])
        self.currents = np.array([c[1] for c in cases])
        self.values = {}
        for coupling in ("rigid", "finite"):
            log(f"  event reference at {len(cases)} fixed points, {coupling} coupling ...")
            runs = integrator_checks.reference_runs(cases, 40, coupling=coupling)
            self.values[coupling] = np.array([r.amplitudes(10)[1] / r.amplitude_m for r in runs])

    def error(self, coupling: str, **kw) -> float:
        ours = sine_response(self.freqs, self.currents, coupling=coupling, **kw).absolute_transmissibility
        return float(np.max(np.abs(ours / self.values[coupling] - 1)))


def _vm(enabled: bool):
    """Switch the compiled core to CasADi's virtual machine (the baseline of what compiling buys) or back."""
    from mrptmd.validation.device import period_map

    if enabled:
        os.environ["MRPTMD_COMPILE"] = "0"
    else:
        os.environ.pop("MRPTMD_COMPILE", None)
    period_map.chunk_functions.cache_clear()
    simulation.unrolled_core.cache_clear()


def device_cases(table: Table, repeat: int, quick: bool, log) -> None:
    refs = _References(log)
    freqs, currents = _grid(0.2 if quick else 0.025)
    size = f"{len(FIGURE5_CURRENTS)} x {freqs.size // len(FIGURE5_CURRENTS)} runs"
    case = "standard sweep (Figure 5 grid, 10 mm)"
    log(f"[{case}] {size}")
    for coupling in ("rigid", "finite"):
        timing = time_call(lambda c=coupling: sine_response(freqs, currents, coupling=c), repeat)
        table.add(case, f"shooting, compiled C, {coupling}", size, timing, refs.error(coupling))
    _vm(True)
    timing = time_call(lambda: sine_response(freqs, currents), max(1, repeat // 2))
    table.add(case, "shooting, CasADi VM, rigid", size, timing, refs.error("rigid"))
    _vm(False)
    march = {"backend": "march", "coupling": "finite"}
    timing = time_call(lambda: sine_response(freqs, currents, **march), repeat, warmup=0)
    table.add(case, "NumPy RK4 from rest, finite, 40 cycles", size, timing, refs.error("finite", backend="march"), True)

    f, i = POINT
    index = int(np.argmin(np.abs(refs.freqs - f) + np.abs(refs.currents - i)))
    for baseline_name in ("NumPy", "solve_ivp"):
        case = f"one steady-state point ({f} Hz, {i} A) vs {baseline_name}"
        log(f"[{case}]")
        shooting_time = time_call(lambda: sine_response([f], [i]), max(repeat, 20))
        error = abs(shooting_time.result.absolute_transmissibility[0] / refs.values["rigid"][index] - 1)
        table.add(case, "shooting, compiled C, rigid", "1 run", shooting_time, error)
        if baseline_name == "NumPy":
            timing = time_call(lambda: sine_response([f], [i], **march), repeat, warmup=0)
            value = timing.result.absolute_transmissibility[0]
        else:
            timing = time_call(lambda: sine_run_solve_ivp(f, i), repeat, warmup=0)
            value = timing.result[1]
        label = "NumPy RK4 from rest, finite" if baseline_name == "NumPy" else "solve_ivp RK45 + events, finite"
        table.add(case, label, "1 run", timing, abs(value / refs.values["finite"][index] - 1), True)
    timing = time_call(lambda: sine_response([f], [i], backend="event", coupling="finite"), repeat, warmup=0)
    table.add(case, "CasADi erk + events, finite", "1 run", timing, 0.0)


RTHS_STEPS = 8192  # two seconds at 4096 Hz: each Python timing run, and the C harness's batch
RTHS_BUDGET_S = 1.0 / 4096  # one RTHS step at 4096 Hz: the time the device step must leave most of


def rths_step_cases(table: Table, repeat: int, log) -> None:
    """One device step of the exported C (``mrptmd.export_c``: 4096 Hz, the paper's device) timed by its own harness
    (the median over batches of a two-second synthetic record, from rest), beside the same step evaluated from Python
    in the same run: the CasADi Function in its virtual machine (the baseline) and compiled (``numerics.compiled``),
    each bound to buffers once. Per step, in seconds; ``step_us`` in microseconds, ``budget_share`` of a 244 us RTHS
    step. ``max_error``: the C states' largest difference from the virtual machine's, over each state's peak."""
    from mrptmd.validation.api.export import export_c
    from mrptmd.validation.building.records import G
    from mrptmd.validation.device import realtime
    from mrptmd.validation.numerics.compiled import Buffered, compiled, compiler

    case = "RTHS device step (exported C, 4096 Hz)"
    cc = compiler()
    if cc is None:
        log(f"[{case}] skipped: no C compiler (set CC)")
        return
    record = synthetic_record_slice(realtime.DEFAULT_DT, RTHS_STEPS)
    acceleration, current = record * G, np.full(RTHS_STEPS, 1.0)
    with tempfile.TemporaryDirectory() as tmp:
        found = export_c(Path(tmp) / "c")
        size = f"1 step ({found.substeps} RK4 substeps)"
        log(f"[{case}] {size}")
        program = Path(tmp) / "harness"
        command = [*cc.split(), "-O2", "-o", str(program), str(found.harness), str(found.source), "-lm"]
        subprocess.run(command, check=True, capture_output=True)
        text = "".join(f"{float(a)!r} {float(i)!r}\n" for a, i in zip(acceleration, current, strict=True))
        states = np.loadtxt(
            subprocess.run([str(program)], input=text, capture_output=True, text=True, check=True).stdout.splitlines()
        )
        c_times = []
        for _ in range(repeat):
            said = subprocess.run(
                [str(program), "--bench", str(50 * RTHS_STEPS)], input=text, capture_output=True, text=True, check=True
            ).stdout.split()
            c_times.append(float(said[0]) * 1e-9)
        c_timing = Timing(statistics.median(c_times), min(c_times), max(c_times), states)
        function = found.step()
        name = f"mrptmd_rths_step_{found.substeps}"
        steppers = {
            "Python: CasADi Function (VM), buffered": Buffered(function),
            "Python: the same step compiled, buffered": Buffered(compiled(name, [function.expand(name)])[name]),
        }
        rows = []
        for label, step in steppers.items():
            x_in, a_in, i_in = step.inputs

            def run(step=step, x_in=x_in, a_in=a_in, i_in=i_in):
                x, history = np.zeros(realtime.N_STATE), np.zeros((RTHS_STEPS, realtime.N_STATE))
                for k in range(RTHS_STEPS):
                    x_in[...], a_in[...], i_in[...] = x, acceleration[k], current[k]
                    x = history[k] = step()[0].ravel()
                return history

            timing = time_call(run, repeat)
            per_step = Timing(*(v / RTHS_STEPS for v in (timing.median_s, timing.min_s, timing.max_s)), timing.result)
            rows.append((label, per_step))
    reference = rows[0][1].result
    peak = np.abs(reference).max(axis=0)
    for index, (label, timing) in enumerate([("exported C, its harness (cc -O2)", c_timing), *rows]):
        error = float(np.max(np.abs(timing.result - reference).max(axis=0) / peak))
        table.add(case, label, size, timing, error, baseline=index == 1)
        share = timing.median_s / RTHS_BUDGET_S
        table.rows[-1].update(step_us=timing.median_s * 1e6, budget_share=share)
        log(f"    {label}: {timing.median_s * 1e6:.3f} us a step ({100 * share:.3g} % of a 244 us RTHS step)")


def synthetic_record_slice(dt: float, steps: int) -> np.ndarray:
    """``steps`` samples [g] at ``dt`` of a synthetic firm-site motion from its strong part (5 s on)."""
    from mrptmd.validation.api.seismic import synthetic_record

    record = synthetic_record("firm", seed=0)
    t = 5.0 + np.arange(steps) * dt
    return np.interp(t, np.arange(record.acceleration_g.size) * record.dt, record.acceleration_g)


BATCH_SIZES = (8, 32)
QUICK_BATCH_SIZES = (4,)


def batch_cases(table: Table, record: Record, repeat: int, quick: bool, log) -> None:
    """El Centro passive-off runs per second: ``simulate`` in a loop (the baseline), ``simulate_batch`` on 1 and 2
    threads. The runs are the identified building at gains spread around 1, so every one takes the same substeps and
    the batch's answer is the loop's to the bit (``max_error``)."""
    p = identification.vector_of(identification.identify())
    for size in QUICK_BATCH_SIZES if quick else BATCH_SIZES:
        case = f"El Centro passive-off, {size} parameter sets"
        log(f"[{case}]")
        gains = np.linspace(0.7, 1.3, size)
        ps = np.column_stack([p] * size)

        def loop(gains=gains):
            return [
                simulation.floor_metrics(
                    simulation.simulate(record, "passive_off", p, simulation.Similitude(amplitude_factor=g))
                )
                for g in gains
            ]

        single = time_call(loop, repeat)
        table.add(case, "simulate in a loop", f"{size} runs", single, 0.0, True)
        table.rows[-1]["runs_per_s"] = size / single.median_s
        for threads in (1, 2):
            timing = time_call(
                lambda t=threads, g=gains, q=ps: batch.simulate_batch(record, "passive_off", q, g, threads=t), repeat
            )
            error = max(_floor_error(ours, theirs) for ours, theirs in zip(timing.result, single.result, strict=True))
            table.add(case, f"simulate_batch, {threads} thread{'s' * (threads > 1)}", f"{size} runs", timing, error)
            table.rows[-1]["runs_per_s"] = size / timing.median_s


POSTERIOR_MECHANISM = "backlash_rate_dependent"  # the rival of the defended model: a device law, the rig in every point
POSTERIOR_POINTS, QUICK_POSTERIOR_POINTS = 32, 4


def posterior_cases(table: Table, folder: Path, repeat: int, quick: bool, log) -> None:
    """Log-likelihood evaluations per second of a device mechanism, as a sampler asks them: one point at a time with
    no rig cache (the baseline: what the first chains paid, a rig sweep at three currents per point), and a batch of
    points in one call (the rig sweeps of every point batched and cached, the building runs batched). Points spread
    about the mechanism's start, each a new device; ``max_error`` is the largest log-likelihood difference."""
    from mrptmd.validation.numerics.evidence import grouped_log_likelihood
    from mrptmd.validation.studies.mechanism_problem import ProblemFactory

    problem = ProblemFactory(POSTERIOR_MECHANISM, str(folder)).build()
    count = QUICK_POSTERIOR_POINTS if quick else POSTERIOR_POINTS
    unit = np.random.default_rng(0).uniform(0.45, 0.55, (count, len(problem.names)))
    xs = problem.low + unit * (problem.high - problem.low)
    case = f"{POSTERIOR_MECHANISM} log-likelihood, {count} points"
    log(f"[{case}]")
    groups = problem.likelihood_groups()

    def one_at_a_time():
        return np.array([float(grouped_log_likelihood(problem.unscaled(problem.residuals(x)), groups)[0]) for x in xs])

    forget = problem._rig.clear  # noqa: SLF001 - the cache must not answer a timed run
    single = time_call(one_at_a_time, repeat, setup=forget)
    table.add(case, "one point at a time, no rig cache", f"{count} points", single, 0.0, True)
    table.rows[-1]["evaluations_per_s"] = count / single.median_s
    batched = time_call(lambda: problem.log_likelihood_batch(xs), repeat, setup=forget)
    error = float(np.max(np.abs(batched.result - single.result)))
    table.add(case, "one batched call (rig and building)", f"{count} points", batched, error)
    table.rows[-1]["evaluations_per_s"] = count / batched.median_s


def _floor_error(ours: dict, reference: dict) -> float:
    return float(max(np.max(np.abs(ours[q] / reference[q] - 1)) for q in simulation.QUANTITIES))


def _metrics_error(run, reference) -> float:
    ours, ref = simulation.floor_metrics(run), simulation.floor_metrics(reference)
    return float(max(np.max(np.abs(ours[q] / ref[q] - 1)) for q in simulation.QUANTITIES))


def building_cases(table: Table, records: dict[str, Record], repeat: int, log) -> dict[str, Record]:
    p = identification.vector_of(identification.identify())
    records = {name: records[name] for name in ("elcentro", "mexico")}
    for name, record in records.items():
        case = f"building + MR-PTMD + STFT controller, {name}"
        log(f"[{case}]")
        _vm(True)
        vm = time_call(lambda r=record: simulation.simulate(r, "semi_active", p), repeat)
        _vm(False)
        compiled = time_call(lambda r=record: simulation.simulate(r, "semi_active", p), repeat)
        size = f"{record.acceleration_g.size} samples"
        table.add(case, "compiled C, buffered calls", size, compiled, _metrics_error(compiled.result, vm.result))
        table.add(case, "CasADi VM", size, vm, 0.0, True)
        passive = time_call(lambda r=record: simulation.simulate(r, "passive_off", p), repeat)
        table.add(f"building + MR-PTMD at 0 A (no controller), {name}", "compiled C", size, passive)
    case = "El Centro calibration (the shared routine, every start)"
    log(f"[{case}]")
    published = load_published_tables()

    def calibrate():
        return seismic_study.calibrate(
            records["elcentro"], published, simulation.Similitude(), StftController(), log=lambda *_: None
        )

    compiled = time_call(calibrate, repeat, warmup=0)
    _vm(True)
    vm = time_call(calibrate, max(1, repeat // 2), warmup=0)
    _vm(False)
    size = f"{compiled.result['evaluations']} runs"
    error = abs(compiled.result["cost"] / vm.result["cost"] - 1)
    table.add(case, "compiled C", size, compiled, error)
    table.add(case, "CasADi VM", size, vm, 0.0, True)
    return records


STUDY_CONFIG = """
[study]
records = "{records}"
scales = [0.5, 1.0]
controllers = ["passive_off", "passive_on", "stft"]
chunk_size = 10

[[families]]
site = "firm"
count = 3
seed = 1
"""


def study_cases(table: Table, folder: Path, repeat: int, log) -> None:
    """A 36-task study: a plain loop over the tasks (the baseline), then Dask with one and with two workers."""
    from distributed import Client, LocalCluster

    from mrptmd.validation.ensemble import tasks as ensemble_tasks
    from mrptmd.validation.ensemble.config import load_study, motion_files, tasks
    from mrptmd.validation.ensemble.runner import run_study

    case = "study: 3 records + 3 synthetic motions x 2 scales x 3 controllers"
    log(f"[{case}]")
    with tempfile.TemporaryDirectory() as tmp:
        config_path = Path(tmp) / "bench_study.toml"
        config_path.write_text(STUDY_CONFIG.format(records=Path(folder).resolve()))
        config = load_study(config_path)
        work = tasks(config, motion_files(config, Path(tmp) / "motions"))
        size = f"{len(work)} tasks"
        serial = time_call(lambda: [ensemble_tasks.run(t, config.building) for t in work], repeat)
        table.add(case, "plain loop, one process (no Dask)", size, serial, baseline=True)
        for workers in (1, 2):
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None)
            with Client(cluster) as client:
                runs = iter(range(10**6))
                quiet = open(os.devnull, "w")  # noqa: SIM115 - kept open for every timed run

                def study(client=client, workers=workers, runs=runs, quiet=quiet):
                    out = Path(tmp) / f"out-{workers}-{next(runs)}"  # a fresh folder: every run does all tasks
                    return run_study(config, out, client=client, log=lambda *_: None, progress_stream=quiet)

                timing = time_call(study, repeat)
            cluster.close()
            table.add(case, f"Dask LocalCluster, {workers} worker{'s' * (workers > 1)}", size, timing)
            table.rows[-1]["tasks_per_s"] = len(work) / timing.median_s


LAW_DEVICES = 10
QUICK_LAW_DEVICES = 3
# A seed whose ten devices all have a law: some drawn devices have none (seed 7's third, light and short, resonates
# above the map's 12 Hz band at 0.5 mm at every current, and its slice cannot be inverted).
LAW_SEED = 1


def generation_devices(count: int, seed: int = LAW_SEED) -> list[dict]:
    """``count`` devices drawn uniformly within the design space's bounds (``space.VARIABLES``) with a buildable
    gear pair, as a first generation of the search draws them; drums without the coil's room are drawn again."""
    from mrptmd.validation.design.space import COIL_GAP_M, DEVICE_VARIABLES, VARIABLES, allowed_gears

    rng = np.random.default_rng(seed)
    gears = allowed_gears()
    devices: list[dict] = []
    while len(devices) < count:
        # The gearbox's own damping kept: a heavily damped pendulum's resonance may move with no current at some
        # amplitude, and such a device has no law to time.
        device = {n: float(rng.uniform(VARIABLES[n].low, VARIABLES[n].high)) for n in DEVICE_VARIABLES if n != "c_GB"}
        n_s, n_r = gears[int(rng.integers(len(gears)))]
        if device["r_o"] - device["r_i"] >= COIL_GAP_M:
            devices.append({**device, "N_S": float(n_s), "N_R": float(n_r)})
    return devices


def _law_error(ours: list, reference: list) -> tuple[float, float]:
    """Largest |difference| of the maps' resonances [Hz] and of the laws' currents [A] on a grid of (f, A)."""
    f, amplitude = np.meshgrid(np.linspace(1.0, 12.0, 221), np.geomspace(0.5, 20.0, 9))
    resonance, current = 0.0, 0.0
    for (law, table), (reference_law, reference_table) in zip(ours, reference, strict=True):
        resonance = max(resonance, np.max(np.abs(table["resonance_hz"] - reference_table["resonance_hz"])))
        current = max(current, np.max(np.abs(law.current(f, amplitude) - reference_law.current(f, amplitude))))
    return float(resonance), float(current)


def law_cases(table: Table, repeat: int, quick: bool, log, count: int | None = None, grid=None) -> None:
    """The current laws of a generation's devices (``generation_devices``), each from its coarse map
    (``current_law.COARSE_MAP`` unless ``grid`` is given): ``law_for_device`` in a loop (the baseline: the map
    amplitude by amplitude), ``laws_for_devices`` one device a call (what a design worker runs for each candidate)
    and the whole generation in one call. ``max_error``: the largest difference of the maps' resonances [Hz] from
    the loop's; ``law_max_diff_a``: of the laws' currents [A] on a grid of 221 frequencies x 9 amplitudes."""
    from mrptmd.validation.device import current_law
    from mrptmd.validation.parameters import parameter_vector

    count = count or (QUICK_LAW_DEVICES if quick else LAW_DEVICES)
    grid = grid or current_law.COARSE_MAP
    ps = [parameter_vector(d) for d in generation_devices(count)]
    case = "current laws of a generation's devices (coarse maps)"
    size = f"{len(ps)} devices x {len(grid[0])} currents x {len(grid[1])} amplitudes"
    log(f"[{case}] {size}")
    loop = time_call(lambda: [current_law.law_for_device(p, grid=grid) for p in ps], repeat)
    table.add(case, "law_for_device in a loop (amplitude by amplitude)", size, loop, 0.0, True)
    table.rows[-1].update(law_max_diff_a=0.0, laws_per_s=len(ps) / loop.median_s)
    timed = (
        ("laws_for_devices, one device a call", lambda: [current_law.laws_for_devices([p], grid=grid)[0] for p in ps]),
        ("laws_for_devices, the generation in one call", lambda: current_law.laws_for_devices(ps, grid=grid)),
    )
    for label, function in timed:
        timing = time_call(function, repeat)
        resonance, current = _law_error(timing.result, loop.result)
        table.add(case, label, size, timing, resonance)
        table.rows[-1].update(law_max_diff_a=current, laws_per_s=len(ps) / timing.median_s)


# examples/design.toml with its population raised from 8 to 10 (--quick: its own 8; a test checks that nothing else
# differs): the paper's device with each controller, then random candidates, on three synthetic firm-site motions.
DESIGN_CONFIG = """
[design]
controllers = ["passive", "amplitude_aware"]
objectives = ["p50:rms_disp_top", "p90:peak_drift"]
population = {population}
generations = 3
seeds = [1, 2]
choose = "knee"
fragility_scales = [0.5, 1.0, 2.0]
drift_threshold = 0.004
detuning = [0.9, 1.0, 1.1]

[constraints]
"max:pendulum_angle_deg" = 30.0

[levels]
design = 1.0
maximum = 2.0

[[scenarios]]
name = "softer"
f_1_factor = 0.9

[baseline]
population = 6
generations = 2

[building]

[[motions]]
site = "firm"
design = 3
held_out = 4
seed = 100
"""
DESIGN_POPULATION = 10
QUICK_DESIGN_POPULATION = 8
# How no repeat is answered by an earlier one (bench.csv's column ``fresh``; the log line says it in full).
DESIGN_FRESH = "caches cleared in every process, new store, before each repeat"
DESIGN_FRESH_IN_FULL = (
    "the same candidates every repeat; before each, untimed, every process's evaluate caches are cleared (each "
    "device's current law, i.e. its resonance map, and the no-TMD references; the motions read and the compiled "
    "cores stay loaded, as in a search's later generations) and the Dask runs get a new, empty store"
)


def fresh_design_caches() -> None:
    """Forget what ``design.evaluate`` keeps per process between candidates: each device's current law (its
    resonance map, fitted) and the no-TMD reference of each motion. Run in this process and, by ``Client.run``, on
    every worker."""
    from mrptmd.validation.design import evaluate

    evaluate.forget_cached()


def warm_design(candidates: list[dict], cells, motions: tuple) -> None:
    """One evaluation of each candidate given (one of each controller): the compiled cores loaded and the motions
    read in this process."""
    from mrptmd.validation.design import evaluate

    for candidate in candidates:
        evaluate.evaluate(candidate, cells, motions)


def _evaluation_error(row: dict, evaluation) -> float:
    """Largest relative difference of a stored row's per-motion quantities from an in-process evaluation's."""
    from mrptmd.validation.design.store import per_motion

    if row["status"] != evaluation.status:
        return float("inf")
    ours = per_motion(row)["cells"]
    differences = [
        abs(a / b - 1) if b else abs(a)
        for label, quantities in evaluation.per_cell.items()
        for quantity, values in quantities.items()
        for a, b in zip(ours[label][quantity], values, strict=True)
    ]
    return float(max(differences, default=0.0))


def _array_path_law(law):
    """The law as a controller asked it before the one-number path: every (f, A) through the array path."""
    from mrptmd.validation.device.current_law import CurrentLaw

    @dataclass(frozen=True)
    class ArrayPathLaw(CurrentLaw):
        def current(self, f_hz, amplitude_mm):
            return super().current(np.asarray(f_hz, dtype=float), np.asarray(amplitude_mm, dtype=float))

    return ArrayPathLaw(law.function, law.frequency_range_hz, law.amplitude_grid_mm)


def law_step_cases(table: Table, repeat: int, quick: bool, log) -> None:
    """A semi-active run with the paper's device's own law I(f, A) (the amplitude-aware controller) on a long
    soft-site motion (``SITES['soft']``, 120 s; ``--quick``: its first 30 s), the controller asking the law once
    per hop: through the one-number path (buffered) and through the array path it took before, in the same run.
    ``max_error``: the runs' floor metrics against each other (equal to the bit)."""
    from mrptmd.validation.building.controllers import AmplitudeAwareController
    from mrptmd.validation.building.synthetic_motions import SITES, motion
    from mrptmd.validation.device import current_law

    site = SITES["soft"]
    t, acceleration_g = motion(site, 2000)
    if quick:
        t, acceleration_g = t[: t.size // 4], acceleration_g[: t.size // 4]
    record = Record("soft_2000", "a synthetic soft-site motion", Path("soft_2000.txt"), site.dt_s, acceleration_g)
    p = identification.vector_of(identification.identify())
    law = current_law.law_for_device()[0]
    case = f"building + MR-PTMD + its own law I(f, A), a soft-site motion ({record.duration:.0f} s)"
    log(f"[{case}]")
    runs = {}
    for name, used in (
        ("one number a call, buffered", law),
        ("every call through arrays (before)", _array_path_law(law)),
    ):
        controller = AmplitudeAwareController(law=used)
        runs[name] = time_call(lambda c=controller: simulation.simulate(record, "semi_active", p, None, c), repeat)
    size = f"{acceleration_g.size} samples"
    after, before = runs.values()
    table.add(case, "one number a call, buffered", size, after, _metrics_error(after.result, before.result))
    table.add(case, "every call through arrays (before)", size, before, 0.0, True)


def design_cases(
    table: Table,
    repeat: int,
    quick: bool,
    log,
    config_text: str = DESIGN_CONFIG,
    population: int | None = None,
    worker_counts: tuple[int, ...] = (1, 2),
) -> None:
    """One generation of the design search: its population evaluated by ``evaluate.evaluate`` in a plain loop in
    this process (the baseline), then as the search runs it (``search.Evaluations`` on a client of
    ``runner.client_for``: a LocalCluster of single-threaded worker processes) with one and with two workers. Each
    client is started (timed: ``startup_s``) and warmed by one task on each worker (``warmup_s``) before the timed
    repeats; the cluster is closed afterwards. ``max_error``: the workers' answers against the loop's;
    ``evaluate_s``: the evaluations' own times (``Evaluation.seconds``) added up, the median over the repeats,
    which tells the dispatch's overhead (wall time beyond it, on one worker) from evaluations slowed by running
    side by side (two workers on two cores)."""
    from mrptmd.validation.design import evaluate, search
    from mrptmd.validation.design.config import load_design, motion_sets
    from mrptmd.validation.design.store import Store
    from mrptmd.validation.ensemble.runner import client_for

    population = population or (QUICK_DESIGN_POPULATION if quick else DESIGN_POPULATION)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench_design.toml"
        path.write_text(config_text.format(population=population))
        config = load_design(path)
        cells = config.cells
        motions = motion_sets(config, Path(tmp) / "motions")["design"]
        candidates = search.first_population(config)
        first_of_each = {}
        for candidate in candidates:
            first_of_each.setdefault(candidate["controller"], candidate)
        warm = list(first_of_each.values())
        counts = ", ".join(f"{sum(c['controller'] == k for c in candidates)} {k}" for k in first_of_each)
        case = f"design search: one generation ({counts})"
        size = f"{len(candidates)} candidates x {len(motions)} motions"
        log(f"[{case}] {size}; {DESIGN_FRESH_IN_FULL}")
        warm_design(warm, cells, motions)
        busy = []

        def loop_generation(busy=busy):
            evaluated = [evaluate.evaluate(c, cells, motions) for c in candidates]
            busy.append(sum(e.seconds for e in evaluated))
            return evaluated

        loop = time_call(loop_generation, repeat, warmup=0, setup=fresh_design_caches)
        table.add(case, "evaluate in a loop, one process (no Dask)", size, loop, 0.0, True)
        loop_busy_s = statistics.median(busy)
        table.rows[-1].update(evals_per_s=len(candidates) / loop.median_s, evaluate_s=loop_busy_s, fresh=DESIGN_FRESH)
        log(f"  {len(candidates) / loop.median_s:.2f} evaluations/s in the loop")
        for workers in worker_counts:
            started = time.perf_counter()
            client = client_for(None, workers)
            cluster = client.cluster
            try:
                client.wait_for_workers(workers)
                startup_s = time.perf_counter() - started
                started = time.perf_counter()
                addresses = list(client.scheduler_info()["workers"])
                client.gather(
                    [
                        client.submit(
                            warm_design, warm, cells, motions, workers=[a], allow_other_workers=False, pure=False
                        )
                        for a in addresses
                    ]
                )
                warmup_s = time.perf_counter() - started
                evaluations = search.Evaluations(config, None, client=client, log=lambda *_: None, progress=None)
                stores = iter(range(10**6))

                def fresh(client=client, evaluations=evaluations, workers=workers, stores=stores):
                    client.run(fresh_design_caches)
                    evaluations.store = Store(Path(tmp) / f"store-{workers}-{next(stores)}")

                busy = []

                def generation(evaluations=evaluations, busy=busy):
                    rows = evaluations.rows(candidates, "design", motions)
                    busy.append(sum(r["seconds"] for r in rows))
                    return rows

                timing = time_call(generation, repeat, warmup=0, setup=fresh)
            finally:
                client.close()
                cluster.close()
            error = max(_evaluation_error(r, e) for r, e in zip(timing.result, loop.result, strict=True))
            table.add(case, f"Dask LocalCluster, {workers} worker{'s' * (workers > 1)}", size, timing, error)
            rate, busy_s = len(candidates) / timing.median_s, statistics.median(busy)
            table.rows[-1].update(
                evals_per_s=rate, evaluate_s=busy_s, startup_s=startup_s, warmup_s=warmup_s, fresh=DESIGN_FRESH
            )
            log(
                f"  {rate:.2f} evaluations/s on {workers} worker{'s' * (workers > 1)}, "
                f"{loop.median_s / timing.median_s:.2f}x the loop; cluster start-up {startup_s:.1f} s, "
                f"warm-up (one task on each worker) {warmup_s:.1f} s; the evaluations' own time {busy_s:.1f} s "
                f"(the loop's {loop_busy_s:.1f} s)"
            )


def command_cases(table: Table, folder: Path | None, repeat: int, log) -> None:
    """Whole commands, as a user runs them: make derive and make validate (after install)."""
    executable = Path(sys.executable).with_name("mrptmd")
    with tempfile.TemporaryDirectory() as tmp:
        commands = [("make derive", [str(executable), "derive", "--out", f"{tmp}/generated"])]
        validate = [str(executable), "validate", "--out", f"{tmp}/validate"]
        commands.append(("make validate", validate + (["--records", str(folder)] if folder else [])))
        for name, command in commands:
            log(f"[{name}] {' '.join(command)}")
            before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
            timing = time_call(lambda c=command: subprocess.run(c, check=True, capture_output=True), repeat, warmup=0)
            peak_mb = max(before, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss) / 1024
            table.add(name, "as installed", "whole command", timing)
            table.rows[-1]["peak_rss_mb"] = peak_mb


def _exponent(sizes, times) -> float:
    return float(np.polyfit(np.log(sizes), np.log(times), 1)[0])


def scaling(out_dir: Path, records: dict[str, Record] | None, repeat: int, log) -> pd.DataFrame:
    rows = []
    log("[scaling] frequency points 10 to 3000 (shooting, rigid)")
    for n in (10, 30, 100, 300, 1000, 3000):
        freqs = np.linspace(1.0, 10.0, n)
        currents = np.resize(FIGURE5_CURRENTS, n)
        timing = time_call(lambda f=freqs, c=currents: sine_response(f, c), repeat)
        rows.append({"series": "frequency points (shooting)", "size": n, "median_s": timing.median_s})
    if records:
        p = identification.vector_of(identification.identify())
        base = records["elcentro"]
        log("[scaling] record length x1 to x8 (El Centro tiled, semi-active)")
        for factor in (1, 2, 4, 8):
            tiled = replace(base, acceleration_g=np.tile(base.acceleration_g, factor))
            timing = time_call(lambda r=tiled: simulation.simulate(r, "semi_active", p), repeat)
            rows.append({"series": "record length (building)", "size": factor, "median_s": timing.median_s})
    frame = pd.DataFrame(rows)
    exponents = {s: _exponent(g["size"], g["median_s"]) for s, g in frame.groupby("series")}
    # Over all sizes a fixed overhead pulls the slope down; the largest three sizes show the growth itself.
    upper = {s: _exponent(g["size"].iloc[-3:], g["median_s"].iloc[-3:]) for s, g in frame.groupby("series")}
    frame["fitted_exponent"] = frame["series"].map(exponents)
    frame["upper_exponent"] = frame["series"].map(upper)
    frame.to_csv(out_dir / "scaling.csv", index=False)
    _scaling_figure(frame, out_dir / "scaling.png")
    for series, exponent in exponents.items():
        log(f"  {series}: time ~ size^{exponent:.2f} over all sizes, ^{upper[series]:.2f} over the largest three")
    return frame


def _scaling_figure(frame: pd.DataFrame, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, frame["series"].nunique(), figsize=(10, 4))
    for ax, (series, group) in zip(np.atleast_1d(axes), frame.groupby("series"), strict=True):
        overall, upper = group["fitted_exponent"].iloc[0], group["upper_exponent"].iloc[0]
        label = f"exponent {overall:.2f} (largest three sizes: {upper:.2f})"
        ax.loglog(group["size"], group["median_s"], "o-", label=label)
        ax.set_xlabel("frequency points" if "frequency" in series else "record length factor")
        ax.set_ylabel("median wall time [s]")
        ax.set_title(series)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


OUTPUTS = ("bench.csv", "scaling.csv", "scaling.png")


def run(out_dir: Path, folder: Path | None, repeat: int = 5, quick: bool = False, commands: bool = True, log=print):
    # Every record is read and checked before anything is timed, so a bad one is refused in a second, not after
    # the device cases; the outputs are written beside the old ones and swapped in only when all are complete.
    loaded = {name: load_record(name, folder) for name in RECORDS} if folder else None
    out_dir.mkdir(parents=True, exist_ok=True)
    repeat = min(repeat, 2) if quick else repeat
    table = Table(log)
    device_cases(table, repeat, quick, log)
    rths_step_cases(table, repeat, log)  # no records needed
    records = building_cases(table, loaded, repeat, log) if loaded else None
    if loaded:
        batch_cases(table, loaded["elcentro"], repeat, quick, log)
    if loaded:
        posterior_cases(table, folder, min(repeat, 3), quick, log)
        study_cases(table, folder, min(repeat, 3), log)
    else:
        log("building cases skipped: no records folder (--records DIR or MRPTMD_RECORDS)")
    law_cases(table, min(repeat, 3), quick, log)
    law_step_cases(table, min(repeat, 3), quick, log)
    design_cases(table, min(repeat, 3), quick, log)  # synthetic motions: no records needed
    if commands and not quick:
        command_cases(table, folder, repeat, log)
    frame = table.frame()
    for leftover in out_dir.glob(".staging-*"):  # a killed bench's (the command line holds the folder's lock)
        shutil.rmtree(leftover, ignore_errors=True)
    staging = Path(tempfile.mkdtemp(prefix=".staging-", dir=out_dir))
    try:
        frame.to_csv(staging / "bench.csv", index=False)
        scaling(staging, records, 3 if quick else repeat, log)
        for name in OUTPUTS:
            os.replace(staging / name, out_dir / name)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    with pd.option_context("display.width", 200, "display.max_colwidth", 60):
        log(frame.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    log(f"bench: {', '.join(str(out_dir / name) for name in OUTPUTS)}")
    return frame
