"""Checks of the integrators: the compiled steady-state core and the NumPy fast path against the event
reference, the locked and free limits against the linear modes, convergence under step refinement, and
how far a run from rest still is from the periodic steady state."""

from __future__ import annotations

import numpy as np
import pandas as pd

from mrptmd.generated import device_stick
from mrptmd.validation.device import hybrid, linear_analysis, period_map, shooting
from mrptmd.validation.device.march import simulate_sine_batch, switch_times
from mrptmd.validation.device.sine import sine_response
from mrptmd.validation.parameters import parameter_vector

AGREEMENT_CASES = ((2.2, 0.0), (1.5, 0.0), (3.5, 1.0), (4.3, 1.8), (6.0, 1.5), (4.7, 3.0))
# Overrides that make the element always stick (huge yield stress) or never resist (zero yield stress).
LOCKED = {"tau_0": 1.0e9}
FREE = {"tau_0": 0.0, "tau_1": 0.0, "tau_2": 0.0}


def reference_runs(cases=AGREEMENT_CASES, cycles=40, p=None, coupling="finite") -> list[hybrid.HybridRun]:
    """The event-located reference from rest for each (frequency, current) case."""
    p = parameter_vector() if p is None else p
    return [hybrid.simulate_sine(f, c, p=p, cycles=cycles, coupling=coupling) for f, c in cases]


def core_agreement(
    cases=AGREEMENT_CASES,
    cycles=40,
    record_cycles=10,
    steps_per_cycle=200,
    p=None,
    couplings=("rigid", "finite"),
    references: dict | None = None,
) -> pd.DataFrame:
    """The compiled shooting core against the event integrator (from rest, ``cycles`` cycles), per coupling.

    ``references`` maps a coupling to its ``reference_runs`` where they were already computed.
    """
    p = parameter_vector() if p is None else p
    references = references or {}
    freqs = np.array([c[0] for c in cases], dtype=float)
    currents = np.array([c[1] for c in cases], dtype=float)
    rows = []
    for coupling in couplings:
        core = sine_response(freqs, currents, p=p, coupling=coupling, steps_per_cycle=steps_per_cycle)
        events = references.get(coupling) or reference_runs(cases, cycles, p, coupling)
        for run, ((freq, current), event) in enumerate(zip(cases, events, strict=True)):
            rel_e, abs_e = (a / event.amplitude_m for a in event.amplitudes(record_cycles))
            rel_s, abs_s = core.relative_transmissibility[run], core.absolute_transmissibility[run]
            rows.append(
                {
                    "coupling": coupling,
                    "frequency_hz": freq,
                    "current_A": current,
                    "relative_event": rel_e,
                    "relative_shooting": rel_s,
                    "absolute_event": abs_e,
                    "absolute_shooting": abs_s,
                    "relative_diff_pct": 100 * abs(rel_s - rel_e) / rel_e,
                    "absolute_diff_pct": 100 * abs(abs_s - abs_e) / abs_e,
                    "energy_balance_error": event.energy_balance_error(),
                    "newton_iterations": core.stats.newton_iterations,
                    "fallbacks": core.stats.fallbacks,
                }
            )
    return pd.DataFrame(rows)


def agreement(
    cases=AGREEMENT_CASES, cycles=40, record_cycles=10, steps_per_cycle=400, p=None, references=None
) -> pd.DataFrame:
    """NumPy fast path against the event integrator (finite coupling, or ``references`` of it): transmissibility,
    switching times and energy balance."""
    p = parameter_vector() if p is None else p
    events = references or reference_runs(cases, cycles, p, "finite")
    freqs = np.array([c[0] for c in cases], dtype=float)
    currents = np.array([c[1] for c in cases], dtype=float)
    fast = simulate_sine_batch(
        freqs,
        currents,
        p=p,
        cycles=cycles,
        record_cycles=record_cycles,
        steps_per_cycle=steps_per_cycle,
        keep_history=True,
    )
    rows = []
    for run, ((freq, current), event) in enumerate(zip(cases, events, strict=True)):
        rel_e, abs_e = (a / event.amplitude_m for a in event.amplitudes(record_cycles))
        rel_b, abs_b = fast.relative_transmissibility[run], fast.absolute_transmissibility[run]
        dt = 1.0 / (freq * steps_per_cycle)
        t_record = (cycles - record_cycles) / freq
        event_switches = event.switch_times()
        event_switches = event_switches[event_switches >= t_record]
        batch_switches = switch_times(fast, p, run)
        batch_switches = batch_switches[batch_switches >= t_record - dt]
        if event_switches.size and batch_switches.size:
            nearest = np.abs(batch_switches[None, :] - event_switches[:, None]).min(axis=1)
            worst_steps = float(nearest.max() / dt)
        else:
            worst_steps = 0.0 if event_switches.size == batch_switches.size else np.inf
        rows.append(
            {
                "frequency_hz": freq,
                "current_A": current,
                "relative_event": rel_e,
                "relative_batch": rel_b,
                "absolute_event": abs_e,
                "absolute_batch": abs_b,
                "relative_diff_pct": 100 * abs(rel_b - rel_e) / rel_e,
                "absolute_diff_pct": 100 * abs(abs_b - abs_e) / abs_e,
                "switches_recorded": int(event_switches.size),
                "worst_switch_offset_steps": worst_steps,
                "energy_balance_error": event.energy_balance_error(),
                "max_torque_over_yield": float(np.abs(event.gearbox_torque()).max() / event.yield_torque),
            }
        )
    return pd.DataFrame(rows)


def _with_overrides(p, overrides):
    values = dict(zip(device_stick.PARAM_NAMES, p, strict=True))
    values.update(overrides)
    return parameter_vector(values)


def linear_limits(amplitude_m=0.00005, p=None, span=0.1) -> pd.DataFrame:
    """Resonance of the locked and free limits (steady state, small amplitude) against python-control."""
    p = parameter_vector() if p is None else p
    l_p = float(p[device_stick.PARAM_NAMES.index("l_p")])
    limits = (("locked", LOCKED, "stick"), ("free", FREE, "slip"))
    grids, columns, linear = [], [], []
    for _, overrides, mode in limits:
        p_limit = _with_overrides(p, overrides)
        natural, zeta = linear_analysis.natural_frequencies(mode, p_limit)
        freqs = np.round(np.arange(natural[0] * (1 - span), natural[0] * (1 + span), 0.01), 2)
        grids.append(freqs)
        columns.append(np.repeat(p_limit[:, None], freqs.size, axis=1))
        system = linear_analysis.mode_system(mode, p_limit)
        linear.append((natural[0], zeta[0], *linear_analysis.transmissibility(system, freqs, l_p)))
    sim = sine_response(np.concatenate(grids), 0.0, amplitude_m, p=np.hstack(columns), coupling="finite")
    rows, start = [], 0
    for (name, _, mode), freqs, (f0, zeta, lin_rel, lin_abs) in zip(limits, grids, linear, strict=True):
        part = slice(start, start + freqs.size)
        start += freqs.size
        for definition, lin, td in (
            ("relative", lin_rel, sim.relative_transmissibility[part]),
            ("absolute", lin_abs, sim.absolute_transmissibility[part]),
        ):
            rows.append(
                {
                    "limit": name,
                    "mode": mode,
                    "definition": definition,
                    "natural_frequency_hz": f0,
                    "damping_ratio": zeta,
                    "linear_resonance_hz": float(freqs[np.argmax(lin)]),
                    "time_domain_resonance_hz": float(freqs[np.argmax(td)]),
                    "linear_peak": float(lin.max()),
                    "time_domain_peak": float(td.max()),
                }
            )
    return pd.DataFrame(rows)


def convergence(steps=(200, 400, 800, 1600), cycles=6, p=None, coupling="rigid") -> pd.DataFrame:
    """Final-angle error against a reference at 4x the finest step as the step is halved, and the order.

    Cases (one batch per step size, the compiled stepper from rest): the locked and free limits, where RK4
    should show order 4, and a switching case, where the switch inside a step lowers the order. Steps are
    multiples of the compiled chunk; on the finite coupling the coarsest must already be stable for the
    frame mode, or the stepper raises it and the levels would no longer halve.
    """
    p = parameter_vector() if p is None else p
    cases = (("locked", LOCKED, 4.0, 0.0), ("free", FREE, 2.0, 0.0), ("hybrid", {}, 3.5, 1.0))
    p_cases = np.column_stack([_with_overrides(p, c[1]) for c in cases])
    freqs = np.array([c[2] for c in cases])
    currents = np.array([c[3] for c in cases])

    def final_angles(n):
        _, _, x = shooting.march(freqs, currents, 0.01, p_cases, coupling, steps_per_cycle=n, cycles=cycles)
        return x[period_map.layout(coupling, False).pendulum]

    reference = final_angles(4 * max(steps))
    errors = np.array([np.abs(final_angles(n) - reference) for n in steps])  # (levels, cases)
    rows = []
    for c, (name, *_rest) in enumerate(cases):
        # Least-squares slope of log(error) against log(step): robust where a switch makes single ratios erratic.
        fitted = np.polyfit(np.log(1.0 / np.asarray(steps, dtype=float)), np.log(errors[:, c]), 1)[0]
        for k, n in enumerate(steps):
            order = np.log2(errors[k - 1, c] / errors[k, c]) if k and errors[k, c] > 0 else np.nan
            rows.append(
                {
                    "case": name,
                    "steps_per_cycle": n,
                    "final_angle_error_rad": errors[k, c],
                    "observed_order": order,
                    "fitted_order": fitted,
                }
            )
    return pd.DataFrame(rows)


def steady_state(cases=AGREEMENT_CASES, cycles=40, record_cycles=10, factor=2.0, p=None) -> pd.DataFrame:
    """How far a run from rest is from the periodic steady state after ``cycles`` (and ``factor`` times as
    many) cycles: the compiled stepper from rest against the shooting solution of the same stepper."""
    p = parameter_vector() if p is None else p
    freqs = np.array([c[0] for c in cases], dtype=float)
    currents = np.array([c[1] for c in cases], dtype=float)
    periodic = sine_response(freqs, currents, p=p)
    long_cycles = int(factor * cycles)
    short_rel, short_abs, _ = shooting.march(freqs, currents, 0.01, p, cycles=cycles, record_cycles=record_cycles)
    long_rel, long_abs, _ = shooting.march(freqs, currents, 0.01, p, cycles=long_cycles, record_cycles=record_cycles)
    periodic_abs, periodic_rel = periodic.absolute_amplitude, periodic.relative_amplitude
    return pd.DataFrame(
        {
            "frequency_hz": freqs,
            "current_A": currents,
            "cycles": cycles,
            "long_cycles": long_cycles,
            "absolute_change_pct": 100 * np.abs(short_abs / long_abs - 1),
            "relative_change_pct": 100 * np.abs(short_rel / long_rel - 1),
            "absolute_from_periodic_pct": 100 * np.abs(short_abs / periodic_abs - 1),
            "relative_from_periodic_pct": 100 * np.abs(short_rel / periodic_rel - 1),
        }
    )
