"""The seismic section of the report: figures and tables from the seismic result files."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

from mrptmd.validation.result_files import read_results_facts

from .controller_section import add_controller_section  # noqa: E402
from .figures import save_figure  # noqa: E402
from .mechanism_section import add_mechanism_section  # noqa: E402
from .model_form_section import add_model_form_section  # noqa: E402

MODES = (("passive_off", "passive-off (0 A)"), ("passive_on", "passive-on (1.8 A)"), ("semi_active", "semi-active"))
QUANTITY_LABELS = {
    "peak_disp_mm": "peak displacement [mm]",
    "rms_disp_mm": "RMS displacement [mm]",
    "peak_acc_g": "peak acceleration [g]",
    "rms_acc_g": "RMS acceleration [g]",
}
TITLES = {"elcentro": "El Centro", "mexico": "Mexico City", "northridge": "Northridge"}


def _traces_figure(traces: pd.DataFrame, record: str, out: Path) -> Path:
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(10, 5.5), sharex=True)
    for mode, label in MODES:
        d = traces[(traces["record"] == record) & (traces["mode"] == mode)]
        ax1.plot(d["t_s"], d["floor5_disp_mm"], lw=0.8, label=label)
        ax2.plot(d["t_s"], d["floor5_acc_g"], lw=0.8, label=label)
    ax1.set(ylabel="displacement [mm]", title=f"{TITLES[record]}: 5th floor (calibrated building)")
    ax2.set(xlabel="model time [s]", ylabel="acceleration [g]")
    ax1.legend(fontsize=8)
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
    return save_figure(fig, out)


def _profiles_figure(ours: pd.DataFrame, published: pd.DataFrame, record: str, out: Path) -> Path:
    """Four per-floor panels and, under them, a legend panel of their own: inside a panel the six entries covered
    the data (Mexico City's RMS acceleration). 11 in wide, so the page shows it near full size."""
    from matplotlib.ticker import MaxNLocator

    fig = plt.figure(figsize=(11, 4.4))
    grid = fig.add_gridspec(2, 4, height_ratios=(1, 0.2))
    first = fig.add_subplot(grid[0, 0])
    axes = [first] + [fig.add_subplot(grid[0, c], sharey=first) for c in range(1, 4)]
    for ax, (quantity, label) in zip(axes, QUANTITY_LABELS.items(), strict=True):
        o = ours[(ours["record"] == record) & (ours["quantity"] == quantity)]
        p = published[(published["record"] == record) & (published["quantity"] == quantity)]
        for k, (mode, mode_label) in enumerate(MODES):
            ax.plot(o[mode], o["floor"], f"C{k}-", label=f"ours, {mode_label}")
            if not p.empty:
                ax.plot(p[mode], p["floor"], f"C{k}o", mfc="none", label=f"published, {mode_label}")
        ax.set(xlabel=label)
        ax.xaxis.set_major_locator(MaxNLocator(nbins=4, min_n_ticks=3))
        ax.grid(alpha=0.3)
        if ax is not first:
            ax.tick_params(labelleft=False)
    first.set_ylabel("floor")
    first.set_yticks(range(1, 6))
    key = fig.add_subplot(grid[1, :])
    key.axis("off")
    key.legend(*first.get_legend_handles_labels(), loc="center", ncol=3, fontsize=9, frameon=False)
    fig.suptitle(f"{TITLES[record]}: per-floor response (lines ours, calibrated; circles published)")
    return save_figure(fig, out)


def _controller_figure(controller: pd.DataFrame, out: Path) -> Path:
    """Frequency estimate and current: two quantities in two units, so each has its own y axis, labelled and
    coloured as its line (one shared axis read Hz and A off the same numbers)."""
    records = list(dict.fromkeys(controller["record"]))
    # each record on its own time axis: a shared one squeezes the short records into a quarter of the width
    fig, axes = plt.subplots(len(records), 1, figsize=(10, 2.8 * len(records)), squeeze=False)
    twins = []
    for ax, record in zip(axes[:, 0], records, strict=True):
        d = controller[controller["record"] == record]
        est = d.dropna(subset=["estimate_hz"])
        cur = d.dropna(subset=["current_A"])
        ax.plot(est["t_s"], est["estimate_hz"], "C0", lw=0.9, label="dominant frequency (Eq. 23)")
        ax.set_ylabel("frequency [Hz]", color="C0")
        ax.tick_params(axis="y", colors="C0")
        amps = ax.twinx()
        twins.append(amps)
        amps.plot(cur["t_s"], cur["current_A"], "C3", lw=0.9, label="current (Eq. 24)")
        amps.set_ylabel("current [A]", color="C3")
        amps.tick_params(axis="y", colors="C3")
        amps.set_ylim(-0.1, 3.1)  # the damper's whole 0-3 A range: a saturated controller shows as such
        ax.set_title(f"{TITLES[record]}: STFT controller", loc="left")
        ax.set_xlabel("model time [s]")
        ax.grid(alpha=0.3)
    # one legend, above the first panel's data: the axis colours carry it to the others
    lines = axes[0, 0].get_lines() + twins[0].get_lines()
    axes[0, 0].legend(
        lines, [line.get_label() for line in lines], fontsize=9, ncol=2, loc="lower right", bbox_to_anchor=(1, 1)
    )
    return save_figure(fig, out)


def _span(values: pd.Series) -> str:
    """'low-high' of a column, or the one value when they agree at the printed precision."""
    low, high = f"{values.min():.2f}", f"{values.max():.2f}"
    return low if low == high else f"{low}-{high}"


def _overrides_note(results: Path) -> str:
    """Under ``--set`` only the device study sees the changed parameters (provenance.json records them)."""
    path = results / "provenance.json"
    overrides = read_results_facts(path)["settings"].get("overrides", {}) if path.exists() else {}
    if not overrides:
        return ""
    return (
        "This run set "
        + ", ".join(f"{name} = {value:g}" for name, value in sorted(overrides.items()))
        + " for the device study only: the building studies below simulate the device with its published "
        "parameters (the amplitude-aware controller's I(f, A) excepted, fitted to the device study's map)."
    )


def _mechanism(results: Path, facts: dict, settings: pd.DataFrame) -> str:
    """Why the derived device misses the headlines: stick/slip at building amplitudes, and the controller's signal."""
    on, ctrl = facts["passive_on_current_A"], facts["controller"]
    state = pd.read_csv(results / "seismic_damper_state.csv")
    slip = state[state["building"] == "calibrated"].groupby("mode")["slip_fraction"].max()
    modes = pd.read_csv(results / "linear_modes.csv")
    stick = modes[(modes["mode"] == "stick") & (modes["index"] == 1)]["natural_frequency_hz"].iloc[0]
    amplitude = read_results_facts(results / "facts.json")["device_settings"]["amplitude_mm"]
    text = (
        "Mechanism. At building-level amplitudes the pendulum's inertial torque is of the order of the damper's "
        f"yield torque: at {on:g} A the element slips in at most {100 * slip['passive_on']:.1f} % of the record steps "
        f"(calibrated building), so the 'tuned' TMD behaves as a stiff pendulum (its stick mode is at {stick:.1f} Hz) "
        "and absorbs little, while at 0 A the low yield torque lets the pendulum slip (in up to "
        f"{100 * slip['passive_off']:.0f} % of the steps) and dissipate as a friction damper. The tuned resonance of "
        f"the device study ({amplitude:g} mm excitation) is therefore not the resonance at these amplitudes, and the "
        "controller's Eq. 24 mapping, read off the paper's Figure 6, detunes it. The slip shares below show it."
    )
    claims = pd.read_csv(results / "seismic_claims.csv")
    alike = claims[(claims["id"] == "elcentro_rms_disp_alike_on") & claims["claim"].str.startswith("[calibrated]")]
    estimate = pd.read_csv(results / "seismic_controller.csv")["estimate_hz"].dropna()
    chosen = settings[(settings["window_s"] == ctrl["window_s"]) & (settings["delay_s"] == ctrl["delay_s"])]
    top = chosen[chosen["source"] == "top_floor"]["median_current_A"]
    if alike.empty or estimate.empty or top.empty:
        return text
    alike = alike.iloc[0]
    text += (
        " A second, independent gap: with the paper's top-floor signal our controller hears the building's own "
        f"mode (f_1 = {facts['calibrated_building']['f_1_hz']:.2f} Hz; its estimate's median {estimate.median():.2f} "
        f"Hz) and holds the median current at {_span(top)} A, near passive-on's {on:g} A, so "
        f"semi-active and passive-on {'nearly coincide' if alike['sign'] == 'yes' else 'still differ'} "
        f"({alike['ours']:.1f} % apart in El Centro's 5th-floor RMS displacement)"
    )
    switch = claims[claims["claim"].str.contains("controller on the table signal", regex=False)]
    ground = chosen[(chosen["source"] == "ground") & (chosen["record"] == "mexico")]["median_current_A"]
    if not switch.empty and not ground.empty:
        beats = (switch["sign"] == "yes").all()
        text += (
            "; with the controller listening to the table (a switch, last rows of the claims) the Mexico City record "
            f"drives the median current to {ground.iloc[0]:.2f} A and the semi-active case "
            f"{'beats' if beats else 'does not beat'} passive-on ("
            + " and ".join(f"{v:+.1f} %" for v in switch["ours"])
            + " in 5th-floor peak displacement and acceleration; the paper: "
            + " and ".join(f"{v:+.1f} %" for v in switch["published"])
            + ")"
        )
    return text + "."


def _calibration_note(results: Path, calibrated: dict) -> str:
    """The calibration's convergence record (seismic_calibration.csv and the facts), and the model-form check."""
    path, c = results / "seismic_calibration.csv", calibrated.get("convergence") or {}
    if not path.exists() or not c:
        return ""
    starts = pd.read_csv(path)
    ends = ", ".join(f"{r.cost:.3f}{' (best)' if r.best else ''}" for r in starts.itertuples())
    bounds = ", ".join(c["active_bounds"]) or "none"
    verdict = "converged" if c["converged"] else "stopped at its budget"
    note = (
        f"Calibration: bounded least squares from {len(starts)} starts ({int(starts['converged'].sum())} converged "
        f"to the relative tolerance {c['tolerance']:g}, budget {c['max_evaluations_per_start']} evaluations per "
        f"start, finite-difference step {c['diff_step']:g} in log space); end costs {ends}. The best start "
        f"{verdict} ({c['status']}) after {c['evaluations']} evaluations in all, final step {c['final_step']:.2g}, "
        f"cost change over its last {c['last_iterations']} iterations {c['cost_change_last_iterations']:.3g}; "
        f"bounds active: {bounds}. The starts end in different minima: the misfit is multimodal, and the "
        "lowest end is kept."
    )
    model_forms = results / "model_form_facts.json"
    mf = read_results_facts(model_forms) if model_forms.exists() else {}
    if check := mf.get("published_building"):
        b = check["building"]
        note += (
            f" The model-form study calibrates the published device on the same problem with the same routine "
            f"({check['starts']} starts): f_1 = {b['f_1_hz']:.3f} Hz, gain {b['amplitude_factor']:.3f}, "
            f"{'the same building' if check['same_as_seismic'] else 'not the same building'} (largest relative "
            f"difference {check['largest_relative_difference']:.1e}, tolerance {check['rtol']:g})."
        )
        if other := check.get("from_own_fit"):
            o = other["building"]
            note += (
                f" Started instead from its own fit of the published element ({other['model']}, "
                f"{mf['fitted_numbers']} numbers), the routine ends at cost {o['cost']:.4f} (the shared starts' best: "
                f"{b['cost']:.4f}), f_1 = {o['f_1_hz']:.3f} Hz, "
                f"gain {o['amplitude_factor']:.3f}: {100 * other['largest_relative_difference']:.1f} % away at most, "
                "which is how sharply the 20 passive-off numbers fix the building."
            )
    return note


def _synthetic_section(doc, results: Path) -> None:
    """Without the records: the building on the project's synthetic motions, and what needs the records."""
    facts = read_results_facts(results / "synthetic_facts.json")
    doc.paragraph(
        "The paper's records are not on this machine, so the building study ran on the project's seeded synthetic "
        "motions instead (" + "; ".join(r["description"] for r in facts["records"].values()) + f"), on the "
        f"{facts['building']} building. These are not the paper's tests: no number here is compared with Tables "
        "1-4. Needs the records: " + "; ".join(facts["needs_records"]) + ". Supply them with `mrptmd records fetch`, "
        "`--records DIR` or the environment variable MRPTMD_RECORDS (the manual's records page says where each comes "
        "from)."
    )
    doc.heading("Synthetic motions: ours in the layout of Tables 1-4 (reductions of the semi-active mode)", 3)
    doc.table(pd.read_csv(results / "synthetic_tables.csv"), digits=4)


def add_seismic_section(doc, results: Path, fig_dir: Path) -> None:
    doc.heading("Scale-building seismic study (Section 4, Tables 1-4, Figures 8-13)")
    facts_path = results / "seismic_facts.json"
    if not facts_path.exists() and (results / "synthetic_facts.json").exists():
        _synthetic_section(doc, results)
        return
    if not facts_path.exists():
        doc.paragraph(
            "Not run: the seismic study needs the earthquake records. Run `make validate` with the environment "
            "variable MRPTMD_RECORDS, or `mrptmd validate --records DIR`, pointing at a folder holding "
            "elcentro_1940_ns.dat, mexico_sct_1985_ns_ew_v.txt and northridge_1994_newhall_360.AT2."
        )
        return
    facts = read_results_facts(facts_path)
    if note := _overrides_note(results):
        doc.paragraph(note)
    nominal, calibrated = facts["nominal_building"], facts["calibrated_building"]
    floors, on = len(nominal["stiffness"]), facts["passive_on_current_A"]
    building = pd.read_csv(results / "parameters.csv").set_index("name")["value"]
    similitude = facts["similitude"]
    doc.paragraph(
        f"Building: {floors} floors of {building['m_f']:g} kg at {1000 * building['h_f']:g} mm (Section 4.1), the "
        f"device frame on floor {floors}. Storey stiffness and damping are not published. Nominal (identified): "
        f"uniform storeys of {nominal['stiffness'][0]:.0f} N/m put the first mode, device held rigid, at "
        f"{nominal['f_1_hz']:.3f} Hz, Eq. 24's frequency for the {on:g} A passive-on tuning; stiffness-proportional "
        f"damping with an assumed zeta_1 = {nominal['zeta_1']:.3f}. "
        "Calibrated on the El Centro passive-off columns of Tables 1-2 only (first-mode frequency, first-storey "
        f"stiffness ratio, zeta_1 and shaker gain): f_1 = {calibrated['f_1_hz']:.3f} Hz, first storey "
        f"x{calibrated['first_storey_ratio']:.2f}, zeta_1 = {calibrated['zeta_1']:.4f}, gain "
        f"{calibrated['amplitude_factor']:.3f} ({calibrated['evaluations']} evaluations; RMS log error "
        f"{calibrated['rms_log_error']:.3f}, from {calibrated['nominal_rms_log_error']:.3f} for the nominal "
        f"building). Those {calibrated['fitted_numbers']} numbers are fitted; everything else is a prediction. "
        f"Records are compressed 1:{1 / similitude['time_scale']:g} in time; accelerations are scaled by L/T^2 = "
        f"{similitude['acceleration_scale']:g} (gravity similitude, 1.0, is shown below). 'No TMD' holds the "
        f"pendulum rigid: the device is a mass on floor {floors}. "
        f"One simulation takes {1000 * facts['seconds_per_simulation_median']:.0f} ms (median)."
    )
    if line := _calibration_note(results, calibrated):
        doc.paragraph(line)
    doc.table(
        pd.DataFrame(
            {
                "storey": range(1, floors + 1),
                "nominal k [N/m]": nominal["stiffness"],
                "nominal c [N s/m]": nominal["damping"],
                "calibrated k [N/m]": calibrated["stiffness"],
                "calibrated c [N s/m]": calibrated["damping"],
            }
        ),
        digits=5,
    )
    ctrl = facts["controller"]
    doc.paragraph(
        f"Controller defaults (model time): window {ctrl['window_s']} s (Hann), hop {ctrl['hop_s']} s, Eq. 23 over "
        f"{ctrl['band_hz'][0]}-{ctrl['band_hz'][1]} Hz, extra delay {ctrl['delay_s']} s (the window itself adds about "
        f"half its length, so about {ctrl['window_s'] / 2 + ctrl['delay_s']:g} s in all; the paper, Section 3.3, "
        f"measured 'a time delay of up to ~500 ms'), {ctrl['initial_current_a']} A until "
        f"the first full window, saturation below {ctrl['saturation_hz'][0]} Hz and above {ctrl['saturation_hz'][1]} "
        "Hz as Section 3.3 states. The paper gives no window, hop or band; these are ours."
    )
    traces = pd.read_csv(results / "seismic_traces.csv")
    ours = pd.read_csv(results / "seismic_tables.csv")
    from mrptmd.validation.published.registry import load_published_tables  # data file only, no physics

    published = load_published_tables()
    for record, figure_numbers in (("elcentro", "8, 10-11"), ("mexico", "9, 12-13")):
        if record in set(traces["record"]):
            doc.figure(
                lambda record=record: _traces_figure(traces, record, fig_dir / f"traces_{record}.png"),
                f"Figure {figure_numbers.split(',')[0]} reproduced: {TITLES[record]}, 5th floor.",
            )
            doc.figure(
                lambda record=record: _profiles_figure(ours, published, record, fig_dir / f"profiles_{record}.png"),
                f"Figures {figure_numbers.split(', ')[1]} reproduced: {TITLES[record]} per floor.",
            )
    if "northridge" in set(traces["record"]):
        doc.figure(
            lambda: _traces_figure(traces, "northridge", fig_dir / "traces_northridge.png"),
            "Northridge (the authors' earlier record), 5th floor: no published table to compare.",
        )
    doc.figure(
        lambda: _controller_figure(pd.read_csv(results / "seismic_controller.csv"), fig_dir / "controller.png"),
        "The controller's frequency estimate and current over time (calibrated building).",
    )
    doc.heading("The paper's headline claims, computed", 3)
    doc.table(pd.read_csv(results / "seismic_claims.csv"), digits=4)
    settings = pd.read_csv(results / "seismic_controller_settings.csv")
    doc.paragraph(_mechanism(results, facts, settings))
    add_controller_section(doc, results, fig_dir, published)
    add_model_form_section(doc, results, fig_dir, published)
    add_mechanism_section(doc, results, fig_dir)
    doc.heading("How often the damper slips (share of record steps) and the largest pendulum angle", 3)
    doc.table(pd.read_csv(results / "seismic_damper_state.csv"), digits=3)
    doc.heading("Ours beside Tables 1-4 (calibrated building; role says fitted or prediction)", 3)
    comparison = pd.read_csv(results / "seismic_comparison.csv")
    doc.table(comparison[comparison["building"] == "calibrated"].drop(columns=["building"]), digits=4)
    doc.heading("Tables 1-4 layout, ours (calibrated building)", 3)
    doc.table(ours, digits=4)
    doc.heading("Benchmark indices (Ohtori et al. 2004 style; each over the no-TMD response)", 3)
    doc.table(pd.read_csv(results / "seismic_indices.csv"), digits=4)
    doc.heading("Acceleration similitude: L/T^2 against gravity similitude (nominal building)", 3)
    doc.table(pd.read_csv(results / "seismic_similitude.csv"), digits=4)
    doc.heading("Controller window, delay and signal (calibrated building, semi-active)", 3)
    top, ground = (settings[settings["source"] == source] for source in ("top_floor", "ground"))
    text = (
        "With the paper's top-floor signal the estimate sits near the building's own first mode, whatever the "
        f"record, so the median current stays at {_span(top['median_current_A'])} A over these windows and delays "
        f"(passive-on: {on:g} A)"
    )
    low = ground[ground["record"] == "mexico"]["median_current_A"]
    if not low.empty:
        text += (
            "; listening to the table (source 'ground') lets the low-frequency Mexico City record drive the median "
            f"current to {_span(low)} A, as the paper describes its controller doing"
        )
    doc.paragraph(text + ".")
    doc.table(settings, digits=4)
