"""The seismic section of the report: figures and tables from the seismic result files."""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from .controller_section import add_controller_section  # noqa: E402
from .figures import _save  # noqa: E402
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
    return _save(fig, out)


def _profiles_figure(ours: pd.DataFrame, published: pd.DataFrame, record: str, out: Path) -> Path:
    fig, axes = plt.subplots(1, 4, figsize=(13, 3.8), sharey=True)
    for ax, (quantity, label) in zip(axes, QUANTITY_LABELS.items(), strict=True):
        o = ours[(ours["record"] == record) & (ours["quantity"] == quantity)]
        p = published[(published["record"] == record) & (published["quantity"] == quantity)]
        for k, (mode, mode_label) in enumerate(MODES):
            ax.plot(o[mode], o["floor"], f"C{k}-", label=f"ours, {mode_label}")
            if not p.empty:
                ax.plot(p[mode], p["floor"], f"C{k}o", mfc="none", label=f"published, {mode_label}")
        ax.set(xlabel=label)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("floor")
    axes[0].set_yticks(range(1, 6))
    axes[-1].legend(fontsize=6)
    fig.suptitle(f"{TITLES[record]}: per-floor response (lines ours, calibrated; circles published)")
    return _save(fig, out)


def _controller_figure(controller: pd.DataFrame, out: Path) -> Path:
    records = list(dict.fromkeys(controller["record"]))
    fig, axes = plt.subplots(len(records), 1, figsize=(10, 2.6 * len(records)), squeeze=False)
    for ax, record in zip(axes[:, 0], records, strict=True):
        d = controller[controller["record"] == record]
        est = d.dropna(subset=["estimate_hz"])
        cur = d.dropna(subset=["current_A"])
        ax.plot(est["t_s"], est["estimate_hz"], "C0", lw=0.8, label="dominant frequency (Eq. 23) [Hz]")
        ax.plot(cur["t_s"], cur["current_A"], "C3", lw=0.8, label="current (Eq. 24) [A]")
        ax.set(title=f"{TITLES[record]}: STFT controller", xlabel="model time [s]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    return _save(fig, out)


def add_seismic_section(doc, results: Path, fig_dir: Path) -> None:
    doc.heading("Scale-building seismic study (Section 4, Tables 1-4, Figures 8-13)")
    facts_path = results / "seismic_facts.json"
    if not facts_path.exists():
        doc.paragraph(
            "Not run: the seismic study needs the earthquake records. Run `make validate` with the environment "
            "variable MRPTMD_RECORDS, or `mrptmd validate --records DIR`, pointing at a folder holding "
            "elcentro_1940_ns.dat, mexico_sct_1985_ns_ew_v.txt and northridge_1994_newhall_360.AT2."
        )
        return
    facts = json.loads(facts_path.read_text())
    nominal, calibrated = facts["nominal_building"], facts["calibrated_building"]
    doc.paragraph(
        "Building: five floors of 5.0 kg at 180 mm (Section 4.1), the device frame on floor 5. Storey stiffness and "
        f"damping are not published. Nominal (identified): uniform storeys of {nominal['stiffness'][0]:.0f} N/m put "
        f"the first mode, device held rigid, at {nominal['f_1_hz']:.3f} Hz, Eq. 24's frequency for the 1.8 A "
        f"passive-on tuning; stiffness-proportional damping with an assumed zeta_1 = {nominal['zeta_1']:.3f}. "
        "Calibrated on the El Centro passive-off columns of Tables 1-2 only (first-mode frequency, first-storey "
        f"stiffness ratio, zeta_1 and shaker gain): f_1 = {calibrated['f_1_hz']:.3f} Hz, first storey "
        f"x{calibrated['first_storey_ratio']:.2f}, zeta_1 = {calibrated['zeta_1']:.4f}, gain "
        f"{calibrated['amplitude_factor']:.3f} ({calibrated['evaluations']} evaluations; RMS log error "
        f"{calibrated['rms_log_error']:.3f}, from {np.sqrt(calibrated['nominal_cost'] / 20):.3f} for the nominal "
        "building). Those 20 numbers are fitted; everything else is a prediction. Records are compressed 1:4 in "
        "time; accelerations are scaled by L/T^2 = 0.8 (gravity similitude, 1.0, is shown below). 'No TMD' holds "
        "the pendulum rigid: the device is a mass on floor 5. "
        f"One simulation takes {1000 * facts['seconds_per_simulation_median']:.0f} ms (median)."
    )
    doc.table(
        pd.DataFrame(
            {
                "storey": range(1, 6),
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
        f"half its length, so about 0.5 s in all, the delay the paper measured), {ctrl['initial_current_a']} A until "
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
                _traces_figure(traces, record, fig_dir / f"traces_{record}.png"),
                f"Figure {figure_numbers.split(',')[0]} reproduced: {TITLES[record]}, 5th floor.",
            )
            doc.figure(
                _profiles_figure(ours, published, record, fig_dir / f"profiles_{record}.png"),
                f"Figures {figure_numbers.split(', ')[1]} reproduced: {TITLES[record]} per floor.",
            )
    if "northridge" in set(traces["record"]):
        doc.figure(
            _traces_figure(traces, "northridge", fig_dir / "traces_northridge.png"),
            "Northridge (the authors' earlier record), 5th floor: no published table to compare.",
        )
    doc.figure(
        _controller_figure(pd.read_csv(results / "seismic_controller.csv"), fig_dir / "controller.png"),
        "The controller's frequency estimate and current over time (calibrated building).",
    )
    doc.heading("The paper's headline claims, computed", 3)
    doc.table(pd.read_csv(results / "seismic_claims.csv"), digits=4)
    doc.paragraph(
        "Mechanism. At building-level amplitudes the pendulum's inertial torque is of the order of the damper's "
        "yield torque: at 1.8 A the element mostly sticks, so the 'tuned' TMD behaves as a stiff (about 10 Hz) "
        "pendulum and absorbs little, while at 0 A the low yield torque lets the pendulum slip and dissipate as a "
        "friction damper. The tuned resonance of the device study (10 mm excitation) is therefore not the "
        "resonance at these amplitudes, and the controller's Eq. 24 mapping, derived at 10 mm, detunes it. The slip "
        "shares below show it. A second, independent gap: with the paper's top-floor signal our controller hears "
        "the building's own mode (about 4 Hz) and holds the current near passive-on, so semi-active and passive-on "
        "nearly coincide; with the controller listening to the table (a switch, last rows of the claims) the Mexico "
        "City record drives the current to 0 A and the semi-active case beats passive-on, as the paper reports."
    )
    add_controller_section(doc, results, fig_dir, published)
    add_model_form_section(doc, results, fig_dir, published)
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
    doc.paragraph(
        "With the paper's top-floor signal the estimate sits near the building's own first mode, whatever the "
        "record, so the current stays near the passive-on value; listening to the table (source 'ground') lets the "
        "low-frequency Mexico City record drive the current down, as the paper describes its controller doing."
    )
    doc.table(pd.read_csv(results / "seismic_controller_settings.csv"), digits=4)
