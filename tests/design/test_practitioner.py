"""The numbers a practitioner checks for every system a design judges: the pendulum's stroke, the damper's torque,
the coils' resistance and energy, the mass ratio mu, and the building's frequency response with and without a TMD.

Each is checked against something it does not compute itself: the damper's torque against its yield torque (Eq. 5)
while it slips and against the spring's reaction through the gearbox (Eq. 6-7) while it holds; the coils'
resistance against a wire table; the frequency responses against the no-TMD building's modal closed form and
against Den Hartog's fixed points of a two-mass TMD.
"""

from __future__ import annotations

import math
from pathlib import Path

import control as ct
import numpy as np
import pandas as pd
import pytest
import scipy.linalg

from mrptmd.base.errors import InputError
from mrptmd.generated import mr_torque
from mrptmd.validation.building import identification, simulation
from mrptmd.validation.building.controllers import StftController
from mrptmd.validation.building.records import Record
from mrptmd.validation.building.synthetic_motions import SITES, family
from mrptmd.validation.design import coil, comparators, demands, evaluate, metrics
from mrptmd.validation.design import frequency_response as fr
from mrptmd.validation.design.space import paper_candidate
from mrptmd.validation.parameters import parameter_values, parameter_vector
from mrptmd.validation.published.registry import load_coil

# AWG 24 annealed copper at 20 degC, from a wire table (ASTM B258 diameters, 84.2 ohm/km): not the coil file's
# resistivity and diameter, so that the estimate is checked against a catalogue value.
AWG24_OHM_PER_M = 0.0842


@pytest.fixture(scope="module")
def setting():
    nominal = identification.identify()
    controller = tuple(sorted(vars(StftController()).items()))
    return evaluate.Setting(tuple(nominal["stiffness"]), tuple(nominal["damping"]), 5.0, 0.18, controller=controller)


def _sine(amplitude_g: float, model_hz: float, seconds: float = 8.0) -> Record:
    """A sine of ``model_hz`` on the model's time axis (the record's time is compressed 1:4 by the similitude)."""
    dt = 0.01
    t = np.arange(0.0, seconds, dt)
    return Record("sine", "", Path("sine"), dt, amplitude_g * np.sin(2 * np.pi * model_hz * simulation.TIME_SCALE * t))


# --- the coils ---------------------------------------------------------------------------------------------------


def test_the_coil_resistance_of_the_papers_drums_matches_a_wire_table():
    p = parameter_vector()
    length = 2 * 120 * math.pi * (0.015 + 0.020)  # two coils of the paper's 120 turns at the drums' mean radius
    assert coil.wire_length_m(p) == pytest.approx(length, rel=1e-12)
    assert coil.resistance_ohm(p) == pytest.approx(AWG24_OHM_PER_M * length, rel=0.01)  # 2.22 ohm


def test_the_resistance_follows_the_drums_and_every_input_has_its_unit_and_source():
    wide = parameter_vector({"r_i": 0.0125, "r_o": 0.0215})
    assert coil.resistance_ohm(wide) / coil.resistance_ohm(parameter_vector()) == pytest.approx(0.034 / 0.035)
    rows = pd.DataFrame(coil.estimate_rows(parameter_vector()))
    assert list(rows["name"]) == [*coil.NEEDED, "wire_length_m", "resistance_ohm"]
    assert rows[["unit", "source"]].map(bool).all().all()
    assert load_coil()["turns_per_coil"].source == "Section 2.2"


def test_a_coil_file_row_without_a_source_is_refused_naming_the_line(tmp_path):
    path = tmp_path / "coil.csv"
    path.write_text("name,value,unit,source,basis\nturns_per_coil,120,turns,,\n")
    with pytest.raises(ValueError, match=r"coil.csv, line 2: turns_per_coil needs a unit, a source"):
        load_coil(path)


def test_the_energy_counts_each_interval_at_the_current_it_ran():
    t = np.arange(5) * 0.5
    current = np.array([2.0, 2.0, 2.0, 1.0, 1.0])  # the step lands on the interval ending at sample 3
    assert coil.energy_j(t, current, 3.0) == pytest.approx(3.0 * 0.5 * (4 + 4 + 1 + 1))
    assert coil.mean_power_w(t, current, 3.0) == pytest.approx(3.0 * 10 * 0.5 / 2.0)
    assert coil.energy_j(t, np.zeros(5), 3.0) == 0.0 and coil.mean_power_w(t[:1], current[:1], 3.0) == 0.0


# --- the damper's torque and the stroke, from runs ---------------------------------------------------------------


def test_the_gearbox_ratio_of_the_damper_torque_is_eq7():
    for n_s, n_r in ((9, 41), (12, 48)):
        p = parameter_vector({"N_S": n_s, "N_R": n_r})
        assert demands.damper_per_pendulum_torque(p) == pytest.approx((n_r + n_s) / n_r, rel=1e-12)


def test_a_slipping_damper_carries_its_yield_torque(setting):
    """At 0 A the sine near the first mode slips the damper: the largest torque is Eq. 5's yield torque at 0 A."""
    p = parameter_vector()
    run = simulation.simulate(
        _sine(0.05, setting.first_mode_hz), simulation.CONSTANT_CURRENT, setting.p_building(None), current_a=0.0
    )
    assert run.slip_fraction > 0.5
    system = paper_candidate("passive") | {"current_a": 0.0}
    found = demands.device_demands(run, system)
    assert found["damper_torque_nm"] == pytest.approx(float(mr_torque.damper_yield_torque(0.0, p)), rel=1e-9)
    assert found["coil_energy_j"] == 0.0 and found["coil_mean_power_w"] == 0.0


def test_a_holding_damper_carries_the_springs_reaction_and_the_stroke_is_the_mass_excursion(setting):
    """At 3 A the same sine never slips the damper: the element is the spring k_t*(N_R/N_S)^2 on theta_p (Eq. 16),
    and the damper holds T_GB*(N_R + N_S)/N_R (Eq. 7)."""
    values = parameter_values()
    run = simulation.simulate(
        _sine(0.05, setting.first_mode_hz), simulation.CONSTANT_CURRENT, setting.p_building(None), current_a=3.0
    )
    assert run.slip_fraction == 0.0
    found = demands.device_demands(run, paper_candidate("passive") | {"current_a": 3.0})
    n_s, n_r = values["N_S"], values["N_R"]
    spring = values["k_t"] * (n_r / n_s) ** 2 * np.abs(run.theta_p).max()
    assert found["damper_torque_nm"] == pytest.approx(spring * (n_r + n_s) / n_r, rel=1e-9)
    assert found["damper_torque_nm"] < float(mr_torque.damper_yield_torque(3.0, parameter_vector()))
    assert found["pendulum_stroke_mm"] == pytest.approx(1000 * values["l_p"] * np.sin(np.abs(run.theta_p).max()))
    duration = run.t[-1] - run.t[0]
    resistance = coil.resistance_ohm(parameter_vector())
    assert found["coil_energy_j"] == pytest.approx(9.0 * resistance * duration, rel=1e-12)
    assert found["coil_mean_power_w"] == pytest.approx(9.0 * resistance, rel=1e-12)


def test_the_no_tmd_building_asks_nothing_of_the_device(setting):
    run = simulation.simulate(_sine(0.05, setting.first_mode_hz), "no_tmd", setting.p_building(None))
    found = demands.device_demands(run, paper_candidate() | {"controller": "no_tmd"})
    assert found == {q: 0.0 for q in found}


def test_a_design_evaluation_carries_the_device_quantities(setting, tmp_path):
    """Through ``evaluate``: every device quantity is a ``metrics`` quantity, finite, and the coil's are 0 at 0 A."""
    motion = family(tmp_path, SITES["firm"], 1, 7)[0]
    cell = evaluate.Cell("nominal", "design", setting, 1.0)
    systems = (paper_candidate("passive") | {"current_a": 0.0}, paper_candidate("passive"))
    evaluations = [evaluate.evaluate(system, (cell,), ((motion, 1.0),)) for system in systems]
    assert [e.status for e in evaluations] == ["ok", "ok"], [e.reason for e in evaluations]
    off, on = (e.per_cell[cell.label] for e in evaluations)
    device = ("pendulum_stroke_mm", "damper_torque_nm", "coil_energy_j", "coil_mean_power_w")
    assert set(device) <= set(metrics.QUANTITIES)
    for quantities in (off, on):
        assert set(quantities) == set(metrics.QUANTITIES)
        assert all(np.isfinite(quantities[q]).all() for q in metrics.QUANTITIES)
    assert off["coil_energy_j"] == [0.0] and off["coil_mean_power_w"] == [0.0]
    resistance = coil.resistance_ohm(parameter_vector())
    assert on["coil_mean_power_w"][0] == pytest.approx(1.8**2 * resistance, rel=1e-12)
    for quantities, current in ((off, 0.0), (on, 1.8)):
        torque = quantities["damper_torque_nm"][0]
        assert 0 < torque <= float(mr_torque.damper_yield_torque(current, parameter_vector())) * (1 + 1e-12)
        angle = math.radians(quantities["pendulum_angle_deg"][0])
        assert quantities["pendulum_stroke_mm"][0] == pytest.approx(70.0 * math.sin(angle))


# --- the mass ratio ----------------------------------------------------------------------------------------------


def test_the_mass_ratio_of_any_system(setting):
    paper = comparators.mass_ratio(paper_candidate("passive"), setting)
    assert paper == pytest.approx(comparators.modal_mass_ratio(setting, 1.75)[0], rel=1e-12)
    # The building it is taken over leaves the pendulum out, so mu is the pendulum's mass over a fixed modal mass.
    heavy = comparators.mass_ratio(paper_candidate("stft") | {"m_p": 3.5}, setting)
    assert heavy / paper == pytest.approx(3.5 / 1.75, rel=1e-10)
    assert comparators.mass_ratio(paper_candidate() | {"controller": "no_tmd"}, setting) == 0.0


# --- the frequency responses -------------------------------------------------------------------------------------


def test_the_no_tmd_response_is_the_modal_closed_form_and_peaks_at_about_one_over_two_zeta(setting):
    m, c, k, g = identification.rigid_device_matrices(setting.p_building(None))
    omega_squared, shapes = scipy.linalg.eigh(k, m)  # mass-normalised; the storey dampers are proportional to K
    zeta = np.diag(shapes.T @ c @ shapes) / (2 * np.sqrt(omega_squared))
    frequency_hz = fr.default_frequencies(setting)
    w = 2 * np.pi * frequency_hz
    participation = shapes[-1] * (shapes.T @ g)
    modal = sum(
        participation[r] / (omega_squared[r] - w**2 + 2j * zeta[r] * np.sqrt(omega_squared[r]) * w) for r in range(5)
    )
    frame, _ = fr.responses(paper_candidate("passive"), setting, stroke_mm=5.0, frequency_hz=frequency_hz)
    ours = frame[frame["system"] == "no_tmd"].set_index(["output", "frequency_hz"])["magnitude"]
    assert np.allclose(ours["top_displacement"].to_numpy(), np.abs(modal), rtol=1e-9)
    assert np.allclose(ours["top_acceleration"].to_numpy(), np.abs(1 - w**2 * modal), rtol=1e-9)
    peak = fr.peaks(frame).set_index(["system", "output"]).loc[("no_tmd", "top_acceleration")]
    assert zeta[0] == pytest.approx(identification.ASSUMED_ZETA_1, rel=1e-9)
    assert peak["peak_hz"] == pytest.approx(setting.first_mode_hz, rel=0.01)
    assert peak["peak_magnitude"] == pytest.approx(-participation[0] / (2 * zeta[0]), rel=0.01)  # 1.21/(2 zeta)


def test_a_two_mass_tmd_meets_den_hartogs_fixed_points():
    """Main mass 1 on k = 1 under a force, TMD of mass mu tuned to 1/(1 + mu): every damping's curve passes through
    two points of height sqrt(1 + 2/mu), and Den Hartog's damping peaks just above them."""
    mu = 0.05
    tuning = 1 / (1 + mu)

    def amplification(zeta, w):
        k_t, c_t = mu * tuning**2, 2 * zeta * mu * tuning
        model = fr.linear_model(
            np.diag([1.0, mu]), [[c_t, -c_t], [-c_t, c_t]], [[1 + k_t, -k_t], [-k_t, k_t]], [1.0, 0.0], top=0
        )
        return np.abs(ct.frequency_response(model, w).complex[0, 0])

    w = np.linspace(0.7, 1.3, 4001)
    fixed = math.sqrt(1 + 2 / mu)
    light, heavy = amplification(0.02, w), amplification(0.4, w)
    gap = light - heavy
    crossings = np.flatnonzero(np.diff(np.sign(gap)) != 0)
    assert len(crossings) == 2
    share = gap[crossings] / (gap[crossings] - gap[crossings + 1])  # the crossing between two samples, linearly
    heights = heavy[crossings] + share * (heavy[crossings + 1] - heavy[crossings])
    assert heights == pytest.approx([fixed, fixed], rel=1e-4)
    optimum = amplification(math.sqrt(3 * mu / (8 * (1 + mu) ** 3)), w).max()
    assert fixed * (1 - 1e-6) <= optimum <= 1.01 * fixed


def test_a_rigid_element_is_the_no_tmd_building_and_a_held_damper_the_locked_one(setting):
    w = 2 * np.pi * fr.default_frequencies(setting)
    system = paper_candidate("passive")
    rigid = ct.frequency_response(fr.tmd_model(setting, system, 1e10, 0.0), w).complex[:, 0, :]
    none = ct.frequency_response(fr.no_tmd_model(setting), w).complex[:, 0, :]
    assert np.abs(rigid - none).max(axis=1) / np.abs(none).max(axis=1) == pytest.approx([0, 0], abs=1e-6)
    frame, held = fr.responses(system, setting, stroke_mm=0.5, current_a=3.0)
    assert held.state == "stick" and held.c_eq_nms_per_rad == 0.0
    by = frame.set_index(["system", "output", "frequency_hz"])["magnitude"]
    assert np.array_equal(by.loc["locked"].to_numpy(), by.loc["mr_equivalent"].to_numpy())
    _, slipping = fr.responses(system, setting, stroke_mm=5.0, current_a=0.0)
    assert slipping.state == "slip" and slipping.theta_yield_rad < slipping.theta_amplitude_rad
    assert 0 < slipping.k_eq_nm_per_rad < held.k_eq_nm_per_rad and slipping.c_eq_nms_per_rad > 0
    assert slipping.reference_hz == setting.first_mode_hz


def test_warburtons_tmd_cuts_the_first_mode_peak_and_the_tables_are_written(setting, tmp_path):
    tmd = comparators.passive_tmd(setting, 1.75, 0.07)
    systems = {"Warburton TMD": tmd, "paper device, passive-on 1.8 A": paper_candidate("passive")}
    responses_path, peaks_path = fr.write(tmp_path, systems, setting, {name: 5.0 for name in systems})
    table = pd.read_csv(responses_path)
    assert list(table.columns) == ["design", *fr.COLUMNS]
    assert set(table["system"]) == set(fr.SYSTEMS) and set(table["output"]) == set(fr.OUTPUTS)
    assert set(table["unit"]) == {"s^2", "-"}  # every unit reads back from the file
    summary = pd.read_csv(peaks_path).set_index(["design", "system", "output"])
    top = summary.loc[("Warburton TMD", slice(None), "top_displacement"), "peak_magnitude"].droplevel([0, 2])
    assert top["locked"] < 0.3 * top["no_tmd"]  # the locked damper makes it the tuned TMD it was built as
    assert summary.loc[("Warburton TMD", "mr_equivalent", "top_displacement"), "state"] == "stick"  # held: a tmd
    assert summary.loc[("Warburton TMD", "locked", "top_displacement"), "mu"] == pytest.approx(tmd["tuning"]["mu"])
    assert summary.loc[("paper device, passive-on 1.8 A", "locked", "top_displacement"), "current_a"] == 1.8
    with pytest.raises(InputError, match=r"stroke_mm: no stroke amplitude for 'Warburton TMD'"):
        fr.write(tmp_path, systems, setting, {"paper device, passive-on 1.8 A": 5.0})


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"stroke_mm": 70.0}, r"stroke_mm = 70.0: the pendulum's stroke amplitude, allowed \(0, 70\) mm"),
        ({"stroke_mm": -1.0}, r"stroke_mm = -1.0: .* allowed \(0, 70\) mm"),
        ({"current_a": 4.0}, r"current_a = 4.0: the damper's current, allowed \[0, 3\] A"),
        ({"current_a": True}, r"current_a = True: the damper's current, allowed \[0, 3\] A"),
        ({"stroke_mm": "5"}, r"stroke_mm = '5': the pendulum's stroke amplitude"),
        ({"frequency_hz": [0.0, 1.0]}, r"frequency_hz: a non-empty list of finite frequencies > 0 Hz"),
        ({"controller": "no_tmd"}, r"controller 'no_tmd': no TMD to linearise"),
    ],
)
def test_bad_input_to_the_frequency_responses_is_refused_naming_it(setting, change, message):
    system = paper_candidate("passive") | {k: v for k, v in change.items() if k == "controller"}
    options = {"stroke_mm": 5.0} | {k: v for k, v in change.items() if k != "controller"}
    with pytest.raises(InputError, match=message):
        fr.responses(system, setting, **options)
