"""The device study (Sections 2.2, 3.2-3.3): runs every check and writes ``build/results/``.

Writes CSV per study, ``checks.csv`` (id, quantity, source, published, reproduced, unit, tolerance,
verdict), ``check_notes.csv`` (why a check fails), ``resonance.csv`` (current_A, definition,
resonance_hz, peak_transmissibility), ``facts.json`` (computed numbers the report quotes) and
``timing.json`` (stage wall times; every CSV is byte-identical between runs with the same inputs). The
report (``mrptmd.reports``) only reads these files.
"""

from __future__ import annotations

import json
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from mrptmd.generated import equations as generated_equations
from mrptmd.generated import mr_torque
from mrptmd.generated import parameters as generated_parameters
from mrptmd.validation.building.identification import DESIGN_CURRENT_A
from mrptmd.validation.device import amplitude_map, current_law, integrator_checks, linear_analysis, sensitivity
from mrptmd.validation.device.resonance import DEFINITIONS, resonance_curve
from mrptmd.validation.fields import allowed_range
from mrptmd.validation.parameters import parameter_vector
from mrptmd.validation.published import eq24
from mrptmd.validation.published.registry import KINDS, Published, check_row, load_published
from mrptmd.validation.studies import fit_study

FIGURE5_CURRENTS = (0.0, 0.5, 1.0, 1.5, 1.8, 2.0, 2.5, 3.0)
CHOSEN_DEFINITION = "absolute"  # the reading that reproduces the published resonances (see the report)


@dataclass(frozen=True)
class DeviceStudyConfig:
    currents: tuple[float, ...] = tuple(np.round(np.arange(0.0, 3.0001, 0.1), 2))
    f_min: float = 1.0
    f_max: float = 10.0
    coarse_step: float = 0.1
    fine_step: float = 0.01
    amplitude_m: float = 0.01
    backend: str = "shooting"  # see validation.sine: shooting (compiled steady state), march, event
    coupling: str = "rigid"  # the frame held to the shaker; "finite" keeps k_a, c_a (Section 3.2)
    cycles: int = 40  # from rest, for the backends that start there (march, event) and the reference
    record_cycles: int = 10
    steps_per_cycle: int = 200
    march_steps_per_cycle: int = 400  # the NumPy fast path, checked against the reference as before
    agreement_cases: tuple = integrator_checks.AGREEMENT_CASES
    convergence_steps: tuple[int, ...] = (200, 400, 800, 1600)
    sensitivity_step: float = 0.02
    limit_span: float = 0.1
    map_currents: tuple[float, ...] = tuple(np.round(np.arange(0.0, 3.0001, 0.1), 2))
    map_amplitudes_mm: tuple[float, ...] = amplitude_map.AMPLITUDES_MM
    overrides: dict = field(default_factory=dict)

    @classmethod
    def quick(cls) -> DeviceStudyConfig:
        """A small configuration for tests: the same pipeline on coarse grids."""
        return cls(
            currents=(0.0, 0.5, 1.0, 2.0, 2.5, 3.0),
            coarse_step=0.25,
            fine_step=0.05,
            f_min=1.5,
            f_max=9.0,  # the relative reading's 3 A resonance lies above 6 Hz: a lower ceiling would be reported as it
            cycles=12,
            record_cycles=4,
            march_steps_per_cycle=200,
            agreement_cases=((3.5, 1.0),),
            convergence_steps=(200, 400),
            sensitivity_step=0.05,
            limit_span=0.03,
            map_currents=(0.0, 1.0, 1.8, 3.0),
            map_amplitudes_mm=(0.5, 2.0, 5.0, 10.0),
        )


class _Stage:
    """Times and logs each named stage of the study: ``with stage("name"): ...``."""

    def __init__(self, log):
        self.log, self.times = log, []

    @contextmanager
    def __call__(self, name):
        start = time.perf_counter()
        self.log(f"[{name}] ...")
        yield
        seconds = time.perf_counter() - start
        self.times.append({"stage": name, "seconds": seconds})
        self.log(f"[{name}] done in {seconds:.1f} s")


def _parameter_table() -> pd.DataFrame:
    return pd.DataFrame(
        [
            {
                "name": r["name"],
                "latex": r["latex"],
                "value": r["value"],
                "unit": r["unit"],
                "allowed_range": allowed_range(r),
                "source": r["source"],
                "description": r["description"],
            }
            for r in generated_parameters.PARAMETER_TABLE + generated_parameters.BUILDING_PARAMETER_TABLE
        ]
    )


def _mr_chain_table(p) -> pd.DataFrame:
    currents = np.linspace(0.0, 3.0, 61)
    names = (
        "flux_inner",
        "flux_outer",
        "field_inner",
        "field_outer",
        "yield_stress_inner",
        "yield_stress_outer",
        "damper_yield_torque",
        "pendulum_yield_torque",
    )
    table = {"current_A": currents}
    for name in names:
        table[name] = np.asarray(getattr(mr_torque, name)(currents, p), dtype=float)
    return pd.DataFrame(table)


def run_device_study(out_dir: Path, config: DeviceStudyConfig | None = None, log=print) -> dict:
    """Run every device study and write the results into ``out_dir``; returns the facts dictionary."""
    config = config or DeviceStudyConfig()
    out_dir.mkdir(parents=True, exist_ok=True)
    stage = _Stage(log)
    started = time.perf_counter()
    p = parameter_vector(config.overrides)
    published = load_published()
    checks, notes, facts = [], [], {}
    # The settings the report's prose quotes (the rest of the configuration is in the tables' columns).
    facts["device_settings"] = {
        "amplitude_mm": 1000 * config.amplitude_m,
        "reference_cycles": config.cycles,
        "backend": config.backend,
        "coupling": config.coupling,
    }
    # Which rows of sensitivity.csv are the paper's own readings, by their label there (for the report).
    facts["sensitivity_variants"] = {"paper_forcing": sensitivity.PAPER_FORCING, "rigid": sensitivity.RIGID}
    facts["passive_on"] = {"current_A": DESIGN_CURRENT_A, "eq24_frequency_hz": float(eq24.frequency(DESIGN_CURRENT_A))}
    sweep_kw = {
        "backend": config.backend,
        "coupling": config.coupling,
        "cycles": config.cycles,
        "record_cycles": config.record_cycles,
        "steps_per_cycle": config.steps_per_cycle,
    }

    with stage("parameters and equations"):
        _parameter_table().to_csv(out_dir / "parameters.csv", index=False)
        (out_dir / "equations.json").write_text(json.dumps(list(generated_equations.EQUATIONS), indent=1))
        _mr_chain_table(p).to_csv(out_dir / "mr_chain.csv", index=False)

    with stage("curve fits"):
        specs = fit_study.curve_specs(p, eq24.COEFFICIENTS)
        fit_study.synthetic_truth(specs).to_csv(out_dir / "fits_synthetic.csv", index=False)
        fit_study.published_curve_samples(specs).to_csv(out_dir / "fits_published_samples.csv", index=False)
        vertex_h, vertex_tau = fit_study.yield_stress_vertex(p)
        facts["yield_stress_vertex_kA_per_m"] = vertex_h
        facts["yield_stress_vertex_Pa"] = vertex_tau
        facts["field_inner_3A_kA_per_m"] = float(mr_torque.field_inner(3.0, p))
        facts["damper_yield_torque_0A_Nm"] = float(mr_torque.damper_yield_torque(0.0, p))
        facts["damper_yield_torque_3A_Nm"] = float(mr_torque.damper_yield_torque(3.0, p))
        facts["pendulum_stiffness_Nm_per_rad"] = float(mr_torque.pendulum_stiffness(p))

    with stage("published point values"):
        b_i, b_o = float(mr_torque.flux_inner(3.0, p)), float(mr_torque.flux_outer(3.0, p))
        checks += [check_row(published["flux_inner_3A"], b_i), check_row(published["flux_outer_3A"], b_o)]
        for key, value in (("flux_inner_3A", b_i), ("flux_outer_3A", b_o)):
            ref = published[key].value
            notes.append(
                (
                    key,
                    f"Eq. {1 if 'inner' in key else 2} at 3 A gives {value:.4f} T, "
                    f"{100 * (value - ref) / ref:+.1f} % from the {ref} T that Section 2.2 quotes from the "
                    "same FEM curve: the quadratic fit does not pass through the curve's 3 A point. "
                    "The model uses Eq. 1-2 as published.",
                )
            )
        low, high = (float(eq24.current(f)) for f in eq24.SATURATION_HZ)
        checks += [check_row(published["eq24_lower_limit"], low), check_row(published["eq24_upper_limit"], high)]
        notes.append(
            (
                "eq24_lower_limit",
                f"Eq. 24 gives {low:.3f} A at 2.3 Hz, not 0 A: the paper is inconsistent "
                "with itself at the stated saturation; a controller must clip.",
            )
        )
        notes.append(
            (
                "eq24_upper_limit",
                f"Eq. 24 gives {high:.3f} A at 4.6 Hz, not 3 A; it reaches 3 A only at {eq24.frequency(3.0):.2f} Hz.",
            )
        )
        facts["eq24_at_2p3_Hz_A"], facts["eq24_at_4p6_Hz_A"] = low, high

    with stage(f"frequency sweeps and resonance ({config.backend}, {config.coupling} coupling)"):
        coarse, resonance = resonance_curve(
            config.currents,
            config.f_min,
            config.f_max,
            config.coarse_step,
            config.fine_step,
            config.amplitude_m,
            p,
            log=log,
            **sweep_kw,
        )
        coarse.to_csv(out_dir / "sweep.csv", index=False)
        stats = resonance.attrs.get("stats", [])
        facts["sweep_core"] = {
            "backend": config.backend,
            "coupling": config.coupling,
            "steps_per_cycle": config.steps_per_cycle,
            "runs": sum(s.runs for s in stats),
            "newton_fallbacks": sum(s.fallbacks for s in stats),
            "unsettled": sum(s.unsettled for s in stats),
            "max_newton_iterations": max((s.newton_iterations for s in stats), default=0),
        }
        resonance.to_csv(out_dir / "resonance.csv", index=False)
        _resonance_checks(resonance, published, checks, notes)
        facts["definition_reproducing_published"] = _closest_definition(resonance, published)
        facts["definition_used"] = CHOSEN_DEFINITION
        facts.update(_end_points(resonance, published))

    with stage("sensitivity of the end-point resonances to unpublished settings"):
        centres = {c: _resonance_at(resonance, c, CHOSEN_DEFINITION)[0] for c in (0.0, 3.0) if c in config.currents}
        spread = sensitivity.resonance_sensitivity(
            centres, config.amplitude_m, step=config.sensitivity_step, p=p, **{**sweep_kw, "coupling": "finite"}
        )
        spread.to_csv(out_dir / "sensitivity.csv", index=False)
        for current in centres:
            shifts = spread[spread["current_A"] == current]["shift_hz"]
            facts[f"sensitivity_max_shift_{current:g}A_hz"] = float(shifts.abs().max())

    with stage("I(f) fit against Eq. 24"):
        table, fit = fit_study.current_frequency_fit(resonance, specs[-1], CHOSEN_DEFINITION)
        table.to_csv(out_dir / "fit_current_frequency.csv", index=False)
        for k in (3, 2, 1, 0):
            checks.append(check_row(published[f"eq24_a{k}"], fit.coefficient(k)))
        f_grid = np.linspace(*eq24.SATURATION_HZ, 47)
        pd.DataFrame({"frequency_hz": f_grid, "eq24_A": eq24.current(f_grid), "our_fit_A": fit.predict(f_grid)}).to_csv(
            out_dir / "current_frequency_curves.csv", index=False
        )
        gap = float(np.abs(fit.predict(f_grid) - eq24.current(f_grid)).max())
        facts["eq24_curve_max_gap_A"] = gap
        facts["eq24_range_hz"] = [float(f_grid[0]), float(f_grid[-1])]
        facts["our_if_fit_rmse_A"] = fit.rmse
        notes.append(
            (
                "eq24_a3",
                "A cubic's coefficients are ill-conditioned: curves that agree closely can have very "
                f"different coefficients. Over 2.3-4.6 Hz our fit and Eq. 24 differ by at most "
                f"{gap:.2f} A.",
            )
        )

    with stage("resonance over current and amplitude"):
        facts.update(_amplitude_studies(out_dir, p, config, log))

    with stage("python-control: linear modes and equivalent-linear prediction"):
        _linear_studies(out_dir, p, config, resonance)

    with stage("integrators: event reference against the compiled core and the NumPy fast path"):
        finite = integrator_checks.reference_runs(config.agreement_cases, config.cycles, p, "finite")
        integrator_checks.core_agreement(
            config.agreement_cases,
            config.cycles,
            config.record_cycles,
            config.steps_per_cycle,
            p,
            references={"finite": finite},
        ).to_csv(out_dir / "core_agreement.csv", index=False)
        integrator_checks.agreement(
            config.agreement_cases, config.cycles, config.record_cycles, config.march_steps_per_cycle, p, finite
        ).to_csv(out_dir / "agreement.csv", index=False)
        integrator_checks.linear_limits(p=p, span=config.limit_span).to_csv(out_dir / "linear_limits.csv", index=False)
        integrator_checks.convergence(config.convergence_steps, p=p).to_csv(out_dir / "convergence.csv", index=False)
        integrator_checks.steady_state(config.agreement_cases, config.cycles, config.record_cycles, 1.5, p=p).to_csv(
            out_dir / "steady_state.csv", index=False
        )

    pd.DataFrame(checks).to_csv(out_dir / "checks.csv", index=False)
    failing = {c["id"] for c in checks if c["verdict"] == "fail"}
    pd.DataFrame([n for n in notes if n[0] in failing], columns=["id", "note"]).to_csv(
        out_dir / "check_notes.csv", index=False
    )
    facts["wall_time_s"] = time.perf_counter() - started
    facts["checks_passed"] = sum(c["verdict"] == "pass" for c in checks)
    facts["checks_total"] = len(checks)
    for kind in KINDS:  # the counts by kind (checks.csv's kind column): the paper against itself, ours against it
        facts[f"checks_{kind}"] = {
            "passed": sum(c["verdict"] == "pass" for c in checks if c["kind"] == kind),
            "made": sum(c["kind"] == kind for c in checks),
        }
    # Wall times vary from run to run: kept out of the CSVs, which are byte-identical for the same inputs.
    (out_dir / "timing.json").write_text(json.dumps(stage.times, indent=1))
    (out_dir / "facts.json").write_text(json.dumps(facts, indent=1, sort_keys=True))
    # What a count is of: some checks set the paper against itself, some a reading of it that the study rejects.
    kinds = {"model_vs_paper": "ours against the paper", "paper_internal": "the paper against itself",
             "rejected_reading": "a rejected reading of the paper"}  # fmt: skip
    by_kind = "; ".join(
        f"{facts[f'checks_{kind}']['passed']}/{facts[f'checks_{kind}']['made']} {words}"
        for kind, words in kinds.items()
        if facts[f"checks_{kind}"]["made"]
    )
    log(
        f"device study: {facts['checks_passed']}/{facts['checks_total']} checks pass ({by_kind}), "
        f"{facts['wall_time_s']:.1f} s; each check beside the paper in checks.csv and the report"
    )
    return facts


def _amplitude_studies(out_dir, p, config, log) -> dict:
    table = amplitude_map.resonance_map(config.map_currents, config.map_amplitudes_mm, p=p, log=log)
    table["yield_ratio"] = amplitude_map.yield_ratio(table, p)
    table.to_csv(out_dir / "amplitude_map.csv", index=False)
    df_map = amplitude_map.describing_function_map(config.map_currents, config.map_amplitudes_mm, p=p)
    df_map.to_csv(out_dir / "amplitude_df_map.csv", index=False)
    absolute = table[table["definition"] == "absolute"].merge(
        df_map, on=["current_A", "amplitude_mm"], suffixes=("", "_df")
    )
    gap = (absolute["resonance_hz_df"] - absolute["resonance_hz"]).abs()
    worst = absolute.loc[gap.idxmax()]
    law = current_law.fit(table)
    current_law.eq24_gaps(law, table).to_csv(out_dir / "current_law.csv", index=False)
    fine_f = np.linspace(*law.frequency_range_hz, 2000)
    drops = [float(-np.diff(law.current(fine_f, a)).min()) for a in np.geomspace(*law.amplitude_grid_mm[[0, -1]], 25)]
    return {
        "current_law_largest_decrease_A": max(0.0, max(drops)),
        "amplitude_collapse": [amplitude_map.collapse(table, d, p) for d in DEFINITIONS],
        "amplitude_df_gap_hz": {
            "rms": float(np.sqrt(np.mean(gap**2))),
            "max": float(gap.max()),
            "worst_current_A": float(worst["current_A"]),
            "worst_amplitude_mm": float(worst["amplitude_mm"]),
        },
    }


def _resonance_at(resonance, current, definition):
    row = resonance[(np.isclose(resonance["current_A"], current)) & (resonance["definition"] == definition)]
    if row.empty:
        return None
    return float(row["resonance_hz"].iloc[0]), float(row["peak_transmissibility"].iloc[0])


def _end_points(resonance, published) -> dict:
    """The 0 A and 3 A resonances of each reading, and their gaps to the published ones [Hz]."""
    out = {"end_point_resonances_hz": {}, "end_point_gaps_hz": {}}
    for definition in DEFINITIONS:
        for current, key in ((0.0, "resonance_0A"), (3.0, "resonance_3A")):
            found = _resonance_at(resonance, current, definition)
            if found:
                label = f"{current:g}A"
                out["end_point_resonances_hz"].setdefault(definition, {})[label] = found[0]
                out["end_point_gaps_hz"].setdefault(definition, {})[label] = found[0] - published[key].value
    return out


def _closest_definition(resonance, published) -> str:
    """The reading of 'transmissibility' whose 0 A and 3 A resonances lie closer to the published ones."""
    gaps = {}
    for definition in DEFINITIONS:
        found = [_resonance_at(resonance, c, definition) for c in (0.0, 3.0)]
        if all(found):
            gaps[definition] = abs(found[0][0] - published["resonance_0A"].value) + abs(
                found[1][0] - published["resonance_3A"].value
            )
    return min(gaps, key=gaps.get) if gaps else "undetermined"


def _resonance_checks(resonance, published, checks, notes):
    for definition in DEFINITIONS:
        suffix = "" if definition == CHOSEN_DEFINITION else f"_{definition}"
        label = f" [{definition} displacement]"
        kind = (
            None
            if definition == CHOSEN_DEFINITION
            else (
                "rejected_reading",
                f"the {definition} reading of 'transmissibility', rejected for the {CHOSEN_DEFINITION} one (whose "
                "resonances lie closer to the published): shown for comparison, not counted",
            )
        )
        at0, at25, at3 = (_resonance_at(resonance, c, definition) for c in (0.0, 2.5, 3.0))
        at05 = _resonance_at(resonance, 0.5, definition)
        if at0 and at3:
            for key, value in (
                ("resonance_0A", at0[0]),
                ("resonance_3A", at3[0]),
                ("resonance_ratio", at3[0] / at0[0]),
            ):
                item = published[key]
                checks.append(check_row(item, value, key + suffix, item.quantity + label, kind))
                notes.append(
                    (
                        key + suffix,
                        f"Ours{label}: {value:.3f} {item.unit} against {item.value:g}; "
                        f"difference {value - item.value:+.3f} {item.unit}. See 'Resonance' in the report.",
                    )
                )
        if at25 and at3:
            item = published["resonance_2p5_vs_3A"]
            checks.append(check_row(item, at3[0] - at25[0], item.id + suffix, item.quantity + label, kind))
            notes.append(
                (
                    item.id + suffix,
                    f"Our 2.5 A and 3 A resonances{label} are {at25[0]:.2f} and {at3[0]:.2f} "
                    "Hz: the torque keeps rising between 2.5 and 3 A in Eq. 1-5, so the curves do not merge.",
                )
            )
        if at0 and at05:
            item = published["peak_drop_0p5A"]
            checks.append(check_row(item, at05[1] / at0[1], item.id + suffix, item.quantity + label, kind))
            notes.append((item.id + suffix, f"Peak{label} {at05[1]:.3f} at 0.5 A against {at0[1]:.3f} at 0 A."))
    for current in (0.5, 1.0, 1.5, 1.8, 2.0, 2.5):
        ours = _resonance_at(resonance, current, CHOSEN_DEFINITION)
        if not ours:
            continue
        item = Published(
            f"resonance_eq24_{current:g}A",
            f"resonance frequency at {current:g} A against Eq. 24 read backwards",
            "Eq. 24 inverted (a cubic fit to the paper's simulated Figure 6)",
            eq24.frequency(current),
            "Hz",
            0.1,
            "abs",
            "Eq. 24 misses its own end points by up to 0.34 A, about 0.1 Hz on this curve",
            "computed from the Eq. 24 coefficients in this file",
            "model_vs_paper",
            f"our simulated rig ({CHOSEN_DEFINITION} reading) against the paper's own I(f) curve, Eq. 24",
        )
        checks.append(check_row(item, ours[0]))
        notes.append((item.id, f"Ours {ours[0]:.2f} Hz against {item.value:.2f} Hz from Eq. 24."))


def _linear_studies(out_dir, p, config, resonance):
    l_p = float(p[generated_parameters.PARAM_NAMES.index("l_p")])
    freqs = np.round(np.arange(0.5, 15.0001, 0.01), 2)
    modes, responses = [], []
    for mode in ("stick", "slip"):
        natural, zeta = linear_analysis.natural_frequencies(mode, p)
        for k, (fn, z) in enumerate(zip(natural, zeta, strict=True)):
            modes.append({"mode": mode, "index": k + 1, "natural_frequency_hz": fn, "damping_ratio": z})
        rel, absolute = linear_analysis.transmissibility(linear_analysis.mode_system(mode, p), freqs, l_p)
        responses.append(pd.DataFrame({"mode": mode, "frequency_hz": freqs, "relative": rel, "absolute": absolute}))
    pd.DataFrame(modes).to_csv(out_dir / "linear_modes.csv", index=False)
    pd.concat(responses).to_csv(out_dir / "linear_response.csv", index=False)
    # The describing-function curve is smooth: a 0.02 Hz grid resolves its peak to the fast path's coarse step.
    df_freqs = np.round(np.arange(config.f_min, config.f_max + 1e-9, max(config.fine_step, 0.02)), 3)
    sweeps, peaks = [], []
    for current in config.currents:
        rel, absolute, amp = linear_analysis.equivalent_linear_sweep(p, current, df_freqs, config.amplitude_m)
        sweeps.append(
            pd.DataFrame(
                {
                    "current_A": current,
                    "frequency_hz": df_freqs,
                    "relative": rel,
                    "absolute": absolute,
                    "pendulum_amplitude_rad": amp,
                }
            )
        )
        for definition, values in (("relative", rel), ("absolute", absolute)):
            td = _resonance_at(resonance, current, definition)
            peaks.append(
                {
                    "current_A": current,
                    "definition": definition,
                    "describing_function_hz": float(df_freqs[np.argmax(values)]),
                    "time_domain_hz": td[0] if td else np.nan,
                }
            )
    pd.concat(sweeps).to_csv(out_dir / "df_sweep.csv", index=False)
    pd.DataFrame(peaks).to_csv(out_dir / "df_resonance.csv", index=False)
