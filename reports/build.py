"""Build ``build/report/index.html`` and ``report.md`` from ``build/results/`` (reads files only)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from mrptmd.base.errors import MissingInputError
from mrptmd.validation.result_files import read_results_facts

from . import figures
from .document import Document
from .posterior_section import add_posterior_section, posterior_folders
from .robustness_part import robustness_clause
from .scorecard import conclusion, scorecard
from .seismic_section import add_seismic_section


def _provenance_section(doc, results: Path) -> None:
    """What produced these results (written by `mrptmd validate`; absent when a study is run on its own)."""
    path = results / "provenance.json"
    if not path.exists():
        return
    facts = read_results_facts(path)
    dirty = " (with uncommitted changes)" if facts["git_uncommitted_changes"] else ""
    rows = [
        ("project version", facts["project_version"]),
        ("git commit", facts["git_commit"] + dirty),
        ("parameter vector sha256", facts["parameter_sha256"]),
        ("C compiler", facts["c_compiler"]),
        ("settings", json.dumps(facts["settings"], sort_keys=True)),
    ]
    rows += [(f"record {name}", f"{r['file']} sha256 {r['sha256']}") for name, r in facts["records"].items()]
    rows += [(f"package {name}", version) for name, version in facts["packages"].items()]
    doc.heading("Provenance", 3)
    doc.table(pd.DataFrame(rows, columns=["item", "value"]))


def _read(results: Path, name: str) -> pd.DataFrame:
    path = results / name
    if not path.exists():
        raise MissingInputError(f"{path} is missing: run `mrptmd validate` (or `make validate`) first")
    return pd.read_csv(path)


def build_report(results: Path, report_dir: Path, log=print, posteriors=None) -> tuple[Path, Path]:
    """Render the report; returns (html path, markdown path). ``posteriors``: the ``mrptmd calibrate`` folders to
    include (default: those beside ``results``)."""
    doc = report_document(results, report_dir, posteriors)
    report_dir.mkdir(parents=True, exist_ok=True)
    html_path, md_path = report_dir / "index.html", report_dir / "report.md"
    html_path.write_text(doc.to_html())
    md_path.write_text(doc.to_markdown(report_dir))
    log(f"report: {html_path} and {md_path}")
    return html_path, md_path


def report_document(results: Path, report_dir: Path, posteriors=None) -> Document:
    """The report as a document; its figures are drawn into ``report_dir/figures`` only when it is written.

    Every number in its text is read from the files in ``results``, or is a definition: an equation, table,
    figure or section number, a floor, the paper's 0-3 A current range and the currents its claims name."""
    facts = read_results_facts(results / "facts.json")
    published = _read(results, "checks.csv").set_index("id")["published"].to_dict()
    fig_dir = report_dir / "figures"
    doc = Document("mrptmd: MR-PTMD derivation, device validation and seismic study")

    checks = _read(results, "checks.csv")
    notes = _read(results, "check_notes.csv")
    doc.heading("Scorecard")
    doc.paragraph(conclusion(results))
    doc.table(scorecard(results))
    doc.heading("Summary")
    rejected = checks[checks["kind"] == "rejected_reading"]
    doc.paragraph(
        f"{facts['checks_passed']} of {facts['checks_total']} checks against published numbers pass, "
        f"{(rejected['verdict'] == 'pass').sum()} of them among the {len(rejected)} of the rejected reading of "
        "'transmissibility' (listed, not counted in the scorecard); "
        f"the device study took {facts['wall_time_s']:.0f} s. The reading of 'transmissibility' whose resonances lie "
        f"closest to the published {published['resonance_0A']:g} Hz and {published['resonance_3A']:g} Hz is the "
        f"{facts['definition_reproducing_published']} mass displacement; the I(f) fit and the Eq. 24 comparisons use "
        f"the {facts['definition_used']} one. Every verdict below is computed from the result files; where a check "
        "fails, the note says by how much and why."
    )
    claims_path = results / "seismic_claims.csv"
    if (results / "seismic_facts.json").exists() and claims_path.exists():
        claims = pd.read_csv(claims_path)
        doc.paragraph(
            f"Seismic study: {int((claims['holds'] == 'yes').sum())} of {len(claims)} computed headline claims hold "
            f"in sign and size ({int((claims['sign'] == 'yes').sum())} in sign alone; the size tolerance of each is in "
            "its row) "
            "(calibrated and nominal building, and with the controller switched to the table signal); see the last "
            "section for each claim, the mechanism and the tables beside Tables 1-4."
        )
    controller_claims_path = results / "controller_claims.csv"
    if controller_claims_path.exists():
        held = pd.read_csv(controller_claims_path).groupby("controller", sort=False)
        doc.paragraph(
            "Controller study (calibrated building, records at their own scale): the paper's headline claims hold in "
            "sign and size for "
            + ", ".join(
                f"{(h['holds'] == 'yes').sum()} of {len(h)} (in sign {(h['sign'] == 'yes').sum()}) with the "
                f"{c.replace('_', ' ')} controller"
                for c, h in held
            )
            + "; the section 'Controllers across amplitude' says how much of the gap to the experiments each closes."
        )
    forms_path = results / "model_forms.csv"
    if forms_path.exists():
        forms = pd.read_csv(forms_path)
        form_facts = read_results_facts(results / "model_form_facts.json")
        best_model = form_facts["best_model"]
    if forms_path.exists() and best_model is None:
        doc.paragraph(f"Model-form study: none of the {len(forms)} fits converged, so no device model is named best.")
    elif forms_path.exists():
        best = forms[forms["model"] == best_model].iloc[0]
        published_fits = forms[(forms["form"] == "published") & forms["converged"]]["prediction_misfit"]
        published_misfit = f"{published_fits.min():.3f}" if len(published_fits) else "n/a (its fits failed)"
        doc.paragraph(
            f"Model-form study: of {len(forms)} device models (fitted on the El Centro passive columns only; "
            + (
                f"{len(form_facts['failed_fits'])} fit(s) failed and are not ranked"
                if form_facts["failed_fits"]
                else "every fit converged"
            )
            + (
                f"), the lowest AICc is {best['model']}'s; it predicts "
                if form_facts.get("chosen_by") == "aicc"
                else f"), {best['model']} was chosen on its predictions (an earlier version's choice: rerun validate); "
                "it predicts "
            )
            + f"the other {form_facts['predicted_numbers']} published numbers with an RMS log "
            f"error of {best['prediction_misfit']:.3f} (the published element: {published_misfit}), with "
            f"its 3 A resonance at {form_facts['resonance_amplitude_mm']:g} mm at {best['resonance_3A_hz']:.2f} Hz "
            f"(published {published['resonance_3A']:g} Hz)." + robustness_clause(results, "model_form")
        )
    mechanisms_path = results / "mechanisms.csv"
    if mechanisms_path.exists():
        mechanisms = pd.read_csv(mechanisms_path)
        mechanism_facts = read_results_facts(results / "mechanism_facts.json")
        meeting = mechanism_facts["meets_target"]
        failed = mechanism_facts.get("failed_fits", [])
        opening = (
            f"Mechanism study: {len(mechanisms)} candidates (device laws and test-chain parts) fitted on the rig and "
            "the El Centro passive columns together; "
            + (f"{len(failed)} fit(s) failed ({', '.join(failed)}, not ranked)" if failed else "every fit converged")
            + f"; {len(meeting) or 'none'} meet the target"
            f"{' (' + ', '.join(meeting) + ')' if meeting else ''}."
        )
        if mechanism_facts["defended"] is None:
            doc.paragraph(f"{opening} No fit converged, so no mechanism is defended.")
        else:
            chosen = mechanisms.set_index("model").loc[mechanism_facts["defended"]]
            doc.paragraph(
                f"{opening} The defended one (lowest AICc of the converged fits) is "
                f"{mechanism_facts['defended']}: prediction misfit {chosen['prediction_misfit']:.3f}, rig "
                f"{chosen['resonance_0A_hz']:.2f} / {chosen['resonance_3A_hz']:.2f} Hz, Mexico City 5th-floor peaks "
                f"{chosen['mexico_peak_acc_5_g']} g against the paper's {chosen['mexico_peak_acc_5_paper_g']} g."
                + robustness_clause(results, "mechanism")
            )

    _derivation_section(doc, results)
    _parameter_section(doc, results)
    _mr_section(doc, results, facts, published, fig_dir)
    _resonance_section(doc, results, facts, published, fig_dir)
    _amplitude_section(doc, results, facts, fig_dir)
    _integrator_section(doc, results, facts, fig_dir)
    add_seismic_section(doc, results, fig_dir)
    add_posterior_section(doc, posterior_folders(results) if posteriors is None else posteriors, fig_dir)

    doc.heading("Check list")
    doc.table(checks, digits=5)
    if not notes.empty:
        doc.heading("Why the failing checks fail", 3)
        doc.table(notes)
    doc.heading("Timing", 3)
    if (results / "stage_timing.json").exists():
        stages = pd.DataFrame(json.loads((results / "stage_timing.json").read_text()))
        doc.paragraph(
            f"Wall time of each study of this run ({stages['seconds'].sum():.0f} s in all), then the device study's "
            "own stages."
        )
        doc.table(stages, digits=3)
    doc.table(pd.DataFrame(json.loads((results / "timing.json").read_text())), digits=3)
    _provenance_section(doc, results)
    return doc


def _derivation_section(doc, results):
    equations = pd.DataFrame(json.loads((results / "equations.json").read_text()))
    doc.heading("Derivation against the paper's equations")
    doc.paragraph(
        "Each row: the equation as our SymPy derivation gives it (as a residual or expression), the paper's as "
        "published, and their simplified difference. 'agrees' is computed by SymPy at derive time. Our equations "
        "come from Lagrange's method on absolute kinematics (checked against sympy.physics.mechanics."
        "LagrangesMethod); the gearbox from rolling contact and virtual work."
    )
    table = equations[["equation", "title", "agrees", "difference_latex", "reason"]].rename(
        columns={"difference_latex": "ours minus published"}
    )
    doc.table(table, latex_columns=("ours minus published",))
    doc.heading("The equations side by side", 3)
    doc.table(
        equations[["equation", "derived_latex", "published_latex"]].rename(
            columns={"derived_latex": "derived", "published_latex": "published"}
        ),
        latex_columns=("derived", "published"),
    )


def _parameter_section(doc, results):
    doc.heading("Parameters")
    doc.paragraph(
        "Every parameter with its unit, allowed range and source. Values marked as ours are not in the paper."
    )
    doc.table(_read(results, "parameters.csv").drop(columns=["latex"]), digits=6)


def _mr_section(doc, results, facts, published, fig_dir):
    doc.heading("MR damper: flux, B-H, yield stress and torque (Eq. 1-5)")
    doc.figure(
        lambda: figures.flux_curves(results, published, fig_dir / "flux.png"),
        "Gap flux from Eq. 1-2 with the FEM point values of Section 2.2, and the yield torque chain.",
    )
    doc.paragraph(
        f"Eq. 4 as published has its maximum at H = {facts['yield_stress_vertex_kA_per_m']:.1f} kA/m "
        f"(tau_y = {facts['yield_stress_vertex_Pa'] / 1000:.1f} kPa) and falls beyond it, while the inner gap reaches "
        f"H = {facts['field_inner_3A_kA_per_m']:.0f} kA/m at 3 A; the yield torque still rises with current because "
        f"the outer gap stays below the maximum. Eq. 4 has tau_y(0) > 0, so the damper holds "
        f"{facts['damper_yield_torque_0A_Nm']:.3f} N m at 0 A ({facts['damper_yield_torque_3A_Nm']:.3f} N m at 3 A); "
        f"the pendulum-referred spring is k_p = {facts['pendulum_stiffness_Nm_per_rad']:.2f} N m/rad."
    )
    doc.heading("Fits on synthetic truth (every fit first recovers known coefficients)", 3)
    doc.table(_read(results, "fits_synthetic.csv"), digits=5)
    doc.heading("Fits to samples of the published curves", 3)
    doc.paragraph(
        "The paper tabulates none of the data behind Eq. 1-4 (FEM flux, manufacturer B-H and yield-stress curves), "
        "so these fits use samples of the published curves themselves: they check the fitting pipeline end to end "
        "and recover the published coefficients by construction."
    )
    doc.table(_read(results, "fits_published_samples.csv"), digits=6)


def _resonance_section(doc, results, facts, published, fig_dir):
    amplitude = facts["device_settings"]["amplitude_mm"]
    doc.heading("Frequency response and resonance shift (Figures 5-6, Eq. 24)")
    doc.paragraph(
        f"{amplitude:g} mm sinusoidal base displacement, the frame rigidly coupled to the shaker (the paper's "
        "'arbitrarily high' k_a, c_a as the constraint x_a = 0), periodic steady state found by shooting; "
        "transmissibility = half the peak-to-peak mass displacement over the steady cycle / "
        f"{amplitude:g} mm, for both readings of the paper's definition: relative to the frame and absolute. The "
        "sensitivity table keeps the finite coupling, so that k_a and c_a can be varied, and shows the rigid coupling "
        "as a variant against it."
    )
    doc.figure(lambda: figures.figure5(results, fig_dir / "figure5.png"), "Figure 5 reproduced, both definitions.")
    doc.figure(
        lambda: figures.figure6(results, published, fig_dir / "figure6.png"),
        "Figure 6 reproduced: resonance against current, time domain and describing function, with the "
        "published end points and Eq. 24.",
    )
    doc.heading("Where the resonances differ from the paper, and why", 3)
    sensitivity = _read(results, "sensitivity.csv")
    doc.paragraph(_gaps_paragraph(facts, published, sensitivity, _read(results, "checks.csv"), results))
    doc.table(sensitivity, digits=4)
    doc.heading("Resonance table", 3)
    doc.table(_read(results, "resonance.csv"), digits=4)
    doc.heading("Equivalent-linear (describing function) prediction against the time domain", 3)
    doc.table(_read(results, "df_resonance.csv"), digits=4)
    doc.heading("I(f): our fit against Eq. 24", 3)
    doc.figure(
        lambda: figures.current_frequency(results, fig_dir / "current_frequency.png"),
        "Current needed for a target resonance: our simulated curve and its cubic fit against Eq. 24.",
    )
    low, high = facts["eq24_range_hz"]
    doc.paragraph(
        f"Over {low:g}-{high:g} Hz our cubic and Eq. 24 differ by at most {facts['eq24_curve_max_gap_A']:.2f} A "
        f"(our fit's RMS residual {facts['our_if_fit_rmse_A']:.3f} A). Eq. 24 itself gives "
        f"{facts['eq24_at_2p3_Hz_A']:.3f} A at {low:g} Hz and {facts['eq24_at_4p6_Hz_A']:.3f} A at {high:g} Hz, not "
        f"the {published['eq24_lower_limit']:g} A and {published['eq24_upper_limit']:g} A of its stated saturation."
    )
    doc.table(_read(results, "fit_current_frequency.csv"), digits=5)
    doc.heading("Linear modes (python-control)", 3)
    doc.table(_read(results, "linear_modes.csv"), digits=5)
    doc.figure(
        lambda: figures.linear_response(results, fig_dir / "linear_response.png"),
        "Frequency response of the linear stick (spring engaged) and slip (spring free) modes.",
    )


READINGS = {"absolute": "absolute (ground-frame)", "relative": "relative (to the frame)"}


def _gaps_paragraph(facts, published, sensitivity, checks, results) -> str:
    """Which reading, how far each end point lies from the paper, and what the unpublished settings move."""
    ends, gaps, used = facts["end_point_resonances_hz"], facts["end_point_gaps_hz"], facts["definition_used"]
    if not all("3A" in ends.get(d, {}) and "0A" in gaps.get(d, {}) for d in READINGS):
        return "The 0 A and 3 A resonances were not both located in this run; the tables below show what was."
    other = next(d for d in READINGS if d != used)
    gap0, gap3 = gaps[used]["0A"], gaps[used]["3A"]
    text = (
        f"The {other} reading puts the 3 A resonance at {ends[other]['3A']:.2f} Hz, {abs(gaps[other]['3A']):.2f} Hz "
        f"from the published {published['resonance_3A']:g} Hz, so the paper's 'peak absolute pendulum mass "
        f"displacement' is read as {READINGS[used]} displacement"
    )
    if facts["definition_reproducing_published"] != used:
        text += f" (although here the {facts['definition_reproducing_published']} reading lies closer)"
    text += (
        f". With it, the remaining gaps are {gap0:+.2f} Hz at 0 A and {gap3:+.2f} Hz at 3 A. The resonance of this "
        "stick/slip system is amplitude dependent: the table below re-locates it with one unpublished or loosely "
        "stated setting changed at a time."
    )
    shifts = {c: facts.get(f"sensitivity_max_shift_{c}A_hz") for c in ("0", "3")}
    if None not in shifts.values():
        larger = [shifts["0"] > abs(gap0), shifts["3"] > abs(gap3)]
        verdict = "more than the gaps" if all(larger) else ("less than the gaps" if not any(larger) else "")
        verdict = verdict or f"more than the gap at {'0' if larger[0] else '3'} A only"
        text += (
            f" These move the 0 A resonance by up to {shifts['0']:.2f} Hz and the 3 A one by up to "
            f"{shifts['3']:.2f} Hz, {verdict}; the paper's Figure 5 also gives no frequency step."
        )
        paper_forcing = facts["sensitivity_variants"]["paper_forcing"]
        paper_q2 = sensitivity[sensitivity["variant"] == paper_forcing]["shift_hz"].abs()
        if not paper_q2.empty:
            explains = "may explain part of" if paper_q2.max() >= min(abs(gap0), abs(gap3)) else "does not explain"
            text += (
                " One variant uses the paper's Q_2 (Eq. 15 without cos(theta_p)): it moves the resonances by at most "
                f"{paper_q2.max():.2f} Hz, so that difference {explains} the gap."
            )
    merge = checks.set_index("id")
    if "resonance_2p5_vs_3A" in merge.index:
        row = merge.loc["resonance_2p5_vs_3A"]
        chain = _read(results, "mr_chain.csv")
        t25, t3 = (chain.loc[(chain["current_A"] - c).abs().idxmin(), "damper_yield_torque"] for c in (2.5, 3.0))
        rise = f" (the damper's yield torque {t25:.3f} N m at 2.5 A, {t3:.3f} N m at 3 A)"
        if row["verdict"] == "pass":
            text += (
                f" Between 2.5 A and 3 A our resonance moves by {row['reproduced']:.2f} Hz{rise}: the two curves are "
                "as good as identical, as the paper states."
            )
        else:
            text += (
                f" Between 2.5 A and 3 A our resonance still rises by {row['reproduced']:.2f} Hz{rise}: Eq. 1-5 do not "
                "saturate, so the two curves do not become identical as the paper states."
            )
    return text


def _amplitude_section(doc, results, facts, fig_dir):
    table = _read(results, "amplitude_map.csv")
    absolute = table[table["definition"] == "absolute"]
    linear = _read(results, "linear_modes.csv")
    modes = linear[linear["index"] == 1].set_index("mode")["natural_frequency_hz"]
    doc.heading("Resonance over current and amplitude")
    doc.paragraph(
        "The paper's Figures 5-6 and Eq. 24 are at 10 mm base amplitude only. The same steady-state resonance "
        f"search at {absolute['amplitude_mm'].nunique()} amplitudes from {absolute['amplitude_mm'].min():g} to "
        f"{absolute['amplitude_mm'].max():g} mm and {absolute['current_A'].nunique()} currents (both readings, "
        "amplitude_map.csv) shows how strongly the resonance depends on amplitude: small swings leave the damper "
        f"stuck (the pendulum on its spring: linear stick mode {modes['stick']:.1f} Hz, the map's highest resonance "
        f"{absolute['resonance_hz'].max():.1f} Hz), large ones let it slip (the free pendulum: linear slip mode "
        f"{modes['slip']:.1f} Hz, the map's lowest {absolute['resonance_hz'].min():.1f} Hz)."
    )
    doc.figure(
        lambda: figures.amplitude_heat_map(results, fig_dir / "amplitude_heat_map.png"),
        "Resonance (absolute reading) over current and base amplitude; Eq. 24 knows only the dashed row.",
    )
    on = facts["passive_on"]
    design = absolute[np.isclose(absolute["current_A"], on["current_A"])]
    caption = "Figure 6 at each amplitude, with Eq. 24"
    if not design.empty:
        small = design.loc[design["amplitude_mm"].idxmin()]
        caption += (
            f": at {small['amplitude_mm']:g} mm, {on['current_A']:g} A puts the resonance at "
            f"{small['resonance_hz']:.1f} Hz, where Eq. 24 expects {on['eq24_frequency_hz']:.1f} Hz"
        )
    doc.figure(lambda: figures.figure6_by_amplitude(results, fig_dir / "figure6_by_amplitude.png"), caption + ".")
    collapse = {c["definition"]: c for c in facts["amplitude_collapse"]}
    c, gap = collapse["absolute"], facts["amplitude_df_gap_hz"]
    doc.paragraph(
        "A Jenkin element's describing function depends on current and amplitude only through the yield ratio "
        "r = T_y,p(I) / (k_p theta), theta the pendulum's angle amplitude at resonance. Across every current and "
        f"amplitude one polynomial in log r explains R^2 = {c['r_squared_yield_ratio']:.4f} of the variance of the "
        f"resonance (RMS residual {c['rms_residual_hz']:.3f} Hz, largest {c['max_residual_hz']:.3f} Hz), against "
        f"R^2 = {c['r_squared_current_alone']:.2f} for current alone: the map collapses onto r. The relative "
        f"reading does the same (R^2 = {collapse['relative']['r_squared_yield_ratio']:.4f}). The describing-function "
        f"map of the same sweep (amplitude_df_map.csv) parts from the time domain by "
        f"{gap['rms']:.3f} Hz RMS and at most {gap['max']:.2f} Hz "
        f"(at {gap['worst_current_A']:g} A, {gap['worst_amplitude_mm']:g} mm)."
    )
    doc.figure(
        lambda: figures.amplitude_collapse(results, fig_dir / "amplitude_collapse.png"),
        "Resonance of every current and amplitude against the yield ratio r: one curve.",
    )
    gaps = _read(results, "current_law.csv")
    doc.heading("I(f, A): the current for a target resonance at a given amplitude", 3)
    closest = gaps.loc[gaps["eq24_max_gap_A"].idxmin()]
    low, high = facts["eq24_range_hz"]
    doc.paragraph(
        "Each amplitude's slice of the map is inverted shape-preservingly (PCHIP) and saturated at 0 and 3 A. The law "
        "is a B-spline, cubic in f and linear in log A, whose coefficients are the least-squares fit to those slices "
        "under two constraints (a quadratic programme, CasADi with HiGHS): coefficients rising in f, so the law is "
        "monotone in f everywhere, and within 0-3 A, so it never leaves the damper's range. Put back on the map, "
        f"the law's currents give the mapped resonances within {gaps['law_max_resonance_error_hz'].max():.3f} Hz "
        f"(currents within {gaps['law_max_error_on_map_A'].max():.2f} A, the larger ones where the resonance hardly "
        f"moves with the current); its largest fall in f anywhere is {facts['current_law_largest_decrease_A']:.1e} A. "
        f"Eq. 24 is closest to the {closest['amplitude_mm']:g} mm slice (at most "
        f"{closest['eq24_max_gap_A']:.2f} A apart over {low:g}-{high:g} Hz) and up to "
        f"{gaps['eq24_max_gap_A'].max():.2f} A from the others: at building amplitudes it asks for far more current "
        "than the resonance it aims at needs."
    )
    doc.table(gaps, digits=3)
    if not design.empty:
        doc.heading(f"The passive-on setting ({on['current_A']:g} A) at each amplitude", 3)
        doc.table(design[["amplitude_mm", "resonance_hz", "pendulum_angle_rad"]], digits=4)


def _integrator_section(doc, results, facts, fig_dir):
    core = facts["sweep_core"]
    doc.heading("Integrators")
    doc.paragraph(
        "Reference: CasADi's event integrator (erk plugin) with stick/slip as zero-crossing indicators and a "
        f"transition function, run from rest for {facts['device_settings']['reference_cycles']} cycles. Compiled core "
        "(what the sweeps use): RK4 with the clipped "
        "Jenkin element and a return map over one excitation cycle, generated by CasADi as C, compiled with the "
        "machine's compiler and mapped over runs on every core; Newton's method on that one-cycle map, with its "
        "Jacobian carried through the same steps, finds the periodic steady state, started from the "
        "describing-function prediction. "
        f"In the sweeps ({core['runs']} runs, {core['steps_per_cycle']} steps per cycle, "
        f"{core['coupling']} coupling) Newton needed at most {core['max_newton_iterations']} "
        f"iterations; {core['newton_fallbacks']} runs fell back to marching cycles "
        f"({core['unsettled']} still unsettled after it). Against the reference, per coupling:"
    )
    doc.table(_read(results, "core_agreement.csv"), digits=5)
    doc.paragraph(
        "The NumPy fast path (the same stepper in vectorised NumPy, from rest, finite coupling; kept as a backend "
        "and as the benchmark's baseline) against the same reference: transmissibility, switching times in its "
        "steps, energy balance of the reference and the bound |T_GB| <= T_y,p:"
    )
    doc.table(_read(results, "agreement.csv"), digits=5)
    steady = _read(results, "steady_state.csv")
    doc.heading(
        f"Steady state: a run from rest after {steady['cycles'].iloc[0]} and {steady['long_cycles'].iloc[0]} cycles "
        "against the periodic solution",
        3,
    )
    doc.table(steady, digits=3)
    doc.heading("Locked and free limits against the linear modes", 3)
    doc.table(_read(results, "linear_limits.csv"), digits=5)
    doc.heading("Step refinement", 3)
    doc.table(_read(results, "convergence.csv"), digits=4)
    doc.figure(
        lambda: figures.convergence(results, fig_dir / "convergence.png"),
        "Fourth order where the element does not switch (locked, free); lower and erratic where it does.",
    )
