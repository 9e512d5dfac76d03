"""Device forms: derivation, generated code, the Bouc-Wen limit, and a calibration recovering known constants."""

import math

import numpy as np
import pandas as pd
import pytest
import sympy as sp

from mrptmd.derivation import device_forms as derived
from mrptmd.derivation import gearbox
from mrptmd.derivation.symbols import P
from mrptmd.generated import mr_torque
from mrptmd.validation.building import identification, simulation
from mrptmd.validation.device.forms import DeviceForm
from mrptmd.validation.device.sine import sine_response
from mrptmd.validation.numerics.calibration import Search
from mrptmd.validation.parameters import parameter_vector
from mrptmd.validation.studies import model_form_study


def test_carrier_compliance_is_a_spring_in_series_seen_through_the_gearbox():
    k_p = gearbox.pendulum_stiffness()
    k_c_p = derived.carrier_stiffness * (P["N_R"] / (P["N_R"] + P["N_S"])) ** 2
    assert sp.simplify(derived.compliant_stiffness() - k_p * k_c_p / (k_p + k_c_p)) == 0
    assert sp.simplify(sp.limit(derived.compliant_stiffness(), derived.carrier_stiffness, sp.oo) - k_p) == 0


def test_generated_forms_reduce_to_the_published_element():
    p = parameter_vector()
    published = DeviceForm()
    assert published.law == "jenkin"
    assert published.stiffness(p) == pytest.approx(float(mr_torque.pendulum_stiffness(p)))
    currents = np.array([0.0, 1.0, 1.8, 3.0])
    np.testing.assert_allclose(published.yield_torque(currents, p), mr_torque.pendulum_yield_torque(currents, p))
    scaled = DeviceForm("torque_scale", kappa=0.5, torque_offset_nm=0.1)
    np.testing.assert_allclose(scaled.yield_torque(currents, p), 0.5 * published.yield_torque(currents, p) + 0.1)
    stiff = DeviceForm("compliance", carrier_stiffness_nm_per_rad=1e9)
    assert stiff.stiffness(p) == pytest.approx(published.stiffness(p), rel=1e-6)
    soft = DeviceForm("compliance", carrier_stiffness_nm_per_rad=10.0)
    n_s, n_r = (p[mr_torque.PARAM_NAMES.index(n)] for n in ("N_S", "N_R"))
    k_c_p = 10.0 * (n_r / (n_r + n_s)) ** 2
    k_p = published.stiffness(p)
    assert soft.stiffness(p) == pytest.approx(k_p * k_c_p / (k_p + k_c_p))
    assert DeviceForm("bouc_wen", exponent=3.0).law == "bouc_wen"


@pytest.mark.parametrize(
    "values, message",
    [
        ({"name": "magic"}, "device form"),
        ({"kappa": 0.0}, "kappa"),
        ({"torque_offset_nm": -0.1}, "torque_offset_nm"),
        ({"carrier_stiffness_nm_per_rad": float("nan")}, "carrier_stiffness"),
        ({"exponent": -1.0}, "exponent"),
    ],
)
def test_device_forms_refuse_meaningless_constants(values, message):
    with pytest.raises(ValueError, match=message):
        DeviceForm(**values)


def test_bouc_wen_tends_to_the_jenkin_element_and_rounds_it_for_small_exponents():
    frequencies = np.array([2.5, 3.5, 4.3, 6.0])
    jenkin = sine_response(frequencies, 1.8, 0.01).absolute_transmissibility
    sharp = sine_response(frequencies, 1.8, 0.01, device=DeviceForm("bouc_wen", exponent=200.0))
    np.testing.assert_allclose(sharp.absolute_transmissibility, jenkin, rtol=1e-5)
    assert DeviceForm("bouc_wen", exponent=1e4).law == "jenkin"  # beyond 200 the element is the slider itself
    round_ = sine_response(frequencies, 0.5, 0.01, device=DeviceForm("bouc_wen", exponent=0.5))
    jenkin = sine_response(frequencies, 0.5, 0.01).absolute_transmissibility
    assert np.max(np.abs(round_.absolute_transmissibility / jenkin - 1)) > 0.05


def test_device_forms_need_the_shooting_backend():
    with pytest.raises(ValueError, match="only the shooting backend"):
        sine_response([3.0], 1.0, 0.01, backend="event", device=DeviceForm("torque_scale", kappa=0.5))


def test_building_with_a_sharp_bouc_wen_element_is_the_published_building(some_records, building_p):
    record, p = some_records["elcentro"], building_p
    jenkin = simulation.floor_metrics(simulation.simulate(record, "passive_on", p))
    sharp = simulation.floor_metrics(
        simulation.simulate(record, "passive_on", p, device=DeviceForm("bouc_wen", exponent=200.0))
    )
    np.testing.assert_allclose(sharp["rms_disp_mm"], jenkin["rms_disp_mm"], rtol=0.03)


def test_calibration_recovers_known_device_and_building_constants(some_records):
    """Tables made by our own model with known constants: the fit must find them again from a perturbed start."""
    record = some_records["elcentro"]
    truth_device = DeviceForm("torque_scale", kappa=0.3, torque_offset_nm=0.05)
    nominal_f1 = identification.identify()["f_1_hz"]
    truth = identification.design(1.1 * nominal_f1, model_form_study.HELD_ZETA_1, 1.5)
    p, sim = identification.vector_of(truth), simulation.Similitude(amplitude_factor=0.9)
    rows = []
    metrics = {
        m: simulation.floor_metrics(simulation.simulate(record, m, p, sim, device=truth_device))
        for m in ("passive_off", "passive_on")
    }
    for quantity in simulation.QUANTITIES:
        for floor in range(5):
            rows.append(
                {
                    "record": "elcentro",
                    "quantity": quantity,
                    "floor": floor + 1,
                    "passive_off": metrics["passive_off"][quantity][floor],
                    "passive_on": metrics["passive_on"][quantity][floor],
                    "semi_active": 1.0,
                }
            )
    synthetic = pd.DataFrame(rows)
    candidate = next(c for c in model_form_study.CANDIDATES if c.name == "torque_scale")
    held = model_form_study.SETTINGS[0]
    start = np.log([1.1 * 1.05, 1.5 * 0.9, 0.9 * 1.1, 0.3 * 1.3, 0.05 * 0.7])
    # 240: the budget counts every residual call now, the finite differences too (6 per Jacobian here); 40 were
    # least_squares' own evaluations, the Jacobian's not counted.
    fit = model_form_study.calibrate(
        candidate, held, {"elcentro": record}, synthetic, [start], Search(240, refine=0), log=lambda *_: None
    )
    assert fit["cost"] < 1e-6
    assert fit["device"].kappa == pytest.approx(0.3, rel=0.02)
    assert fit["device"].torque_offset_nm == pytest.approx(0.05, rel=0.05)
    assert fit["gain"] == pytest.approx(0.9, rel=0.01)
    assert math.isclose(fit["design"]["first_storey_ratio"], 1.5, rel_tol=0.02)


def test_the_study_writes_its_table_with_fitted_and_predicted_cells_apart(tmp_path, some_records):
    loaded = some_records
    calibrated = dict(identification.identify(), amplitude_factor=1.0)
    candidates = tuple(c for c in model_form_study.CANDIDATES if c.name in ("published", "torque_scale"))
    facts = model_form_study.write_model_form_study(
        tmp_path,
        loaded,
        calibrated,
        search=Search(300, screen=2, refine=1),
        map_currents=(0.0, 1.0, 2.0, 3.0),
        map_amplitudes_mm=(1.0, 10.0),
        controller_scales=(1.0,),
        log=lambda *_: None,
        candidates=candidates,
        settings=model_form_study.SETTINGS[:1],
        constant_current_step_a=1.0,
    )
    summary = pd.read_csv(tmp_path / "model_forms.csv")
    assert tuple(summary.columns[: len(model_form_study.MODEL_FORM_COLUMNS)]) == model_form_study.MODEL_FORM_COLUMNS
    assert len(summary) == 2 and facts["best_model"] in set(summary.loc[summary["converged"], "model"])
    assert summary["fit"].str.startswith(("converged", "failed")).all() and facts["search"]["screen"] == 2
    profiles = pd.read_csv(tmp_path / "model_form_profiles.csv")
    fitted = profiles[profiles["role"] == "fitted"]
    assert set(zip(fitted["record"], fitted["mode"], strict=True)) == set(model_form_study.FITTED_ON)
    assert len(fitted) == 2 * 2 * 20 and len(profiles) == 2 * 6 * 20  # two models, six columns of 20 cells
    published = summary.set_index("form").loc["published"]
    assert published["resonance_0A_hz"] == pytest.approx(2.18, abs=0.02)  # Figure 6's range, the map's 10 mm slice
    assert published["resonance_3A_hz"] == pytest.approx(4.69, abs=0.02)
    controllers = pd.read_csv(tmp_path / "model_form_controllers.csv", dtype={"floor": str})
    assert set(controllers["record"]) == set(loaded)
    # The fits again under another Sobol design and step, compared with these: a verdict whichever way it goes.
    from mrptmd.validation.studies import robustness

    verdict = robustness.model_form_robustness(
        tmp_path,
        loaded,
        calibrated,
        Search(300, screen=2, refine=1),
        None,
        candidates,
        model_form_study.SETTINGS[:1],
        log=lambda *_: None,
    )
    assert verdict["chosen_first"] == facts["best_model"]
    assert verdict["search_second"]["diff_step"] == pytest.approx(1e-5)
    table = pd.read_csv(tmp_path / "model_form_robustness.csv")
    assert list(table["model"]) == list(summary["model"])
    second = pd.read_csv(tmp_path / "model_form_robustness" / "model_forms.csv")
    assert list(table["prediction_misfit_second"]) == list(second["prediction_misfit"])


def test_the_chosen_model_is_the_lowest_aicc_of_the_converged_fits_whatever_it_predicts():
    summary = pd.DataFrame(
        {
            "model": ["fits best", "predicts best", "stopped"],
            "aicc": [-160.0, -110.0, -200.0],
            "prediction_misfit": [0.8, 0.6, 0.1],
            "converged": [True, True, False],
        }
    )
    assert model_form_study.best_model(summary) == "fits best"  # the judged cells never choose
    assert model_form_study.best_model(summary.assign(converged=False)) is None


def test_keeping_figure_6_means_both_ends_near_the_published_range():
    assert model_form_study.keeps_figure_6(2.18, 4.69)  # the derived element: 5 % and 2 % off
    assert not model_form_study.keeps_figure_6(2.19, 2.67)  # a 3 A resonance 42 % low
    assert not model_form_study.keeps_figure_6(1.9, 4.6)


def test_candidates_fitted_as_dask_tasks_are_the_serial_fits(some_records):
    """The pipeline fits the candidates on a Dask client: the same numbers as one after the other."""
    from distributed import Client, LocalCluster

    from mrptmd.validation.published.registry import load_published_tables

    published = load_published_tables()
    calibrated = {"f_1_hz": 3.27, "first_storey_ratio": 2.5, "zeta_1": 0.007, "amplitude_factor": 1.3}
    chosen = [c for c in model_form_study.CANDIDATES if c.name in ("published", "torque_scale")]
    args = (some_records, published, calibrated, Search(8, screen=2, refine=1), chosen, model_form_study.SETTINGS[:1])
    serial = model_form_study.run_model_form_study(*args, log=lambda *_: None)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
        with Client(cluster) as client:
            tasks = model_form_study.run_model_form_study(*args, log=lambda *_: None, client=client)
    pd.testing.assert_frame_equal(tasks["summary"], serial["summary"])
    assert (
        list(tasks["fits"])
        == list(serial["fits"])
        == ["published (zeta_1 held at 1 %)", "torque_scale (zeta_1 held at 1 %)"]
    )
