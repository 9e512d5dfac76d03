"""A device identified from rig data made by the project's own simulator from constants that are not the paper's
(another pendulum, spring, damping and torque scale, with noise): the identified constants recover the truth within
their bands, a design that cannot separate them is reported as such, and the parameter file written runs as the
identified model."""

from __future__ import annotations

import dataclasses
from importlib import import_module

import numpy as np
import pandas as pd
import pytest

from mrptmd.cli import main
from mrptmd.validation.device.forms import FORMS, DeviceForm
from mrptmd.validation.device.rig_data import load_rig
from mrptmd.validation.device.rig_model import model_values
from mrptmd.validation.device.sine import sine_response
from mrptmd.validation.parameters import parameter_vector
from mrptmd.validation.studies.identify import SEARCH, identify, parameter_file_device

# The rig's own device: its pendulum (held: a rig knows it), and the spring, damping and torque scale to find.
HELD = {"m_p": 1.2, "l_p": 0.08}
TRUTH = {"k_t": 2.2, "c_GB": 0.02, "kappa": 0.6}
NOISE = 0.03  # log-normal, 3 % of each transmissibility
# A smaller screen than identify's own where one valley is known to hold (a resonance table, a long time history):
# the same local fit and convergence test, fewer Sobol points before it.
SMALL = dataclasses.replace(SEARCH, screen=4, refine=1)


def _sweep(tmp_path, currents, amplitudes, seed=1, name="sweep.csv"):
    rows = [
        (f, current, amplitude, 1.0, "absolute")
        for amplitude in amplitudes
        for current in currents
        for f in np.linspace(1.5, 7.0, 10)
    ]
    frame = pd.DataFrame(rows, columns=["frequency_hz", "current_a", "amplitude_mm", "transmissibility", "reading"])
    path = tmp_path / name
    frame.to_csv(path, index=False)
    device = {**HELD, "k_t": TRUTH["k_t"], "c_GB": TRUTH["c_GB"]}
    clean = model_values(load_rig(path), device, DeviceForm("torque_scale", kappa=TRUTH["kappa"]))
    frame["transmissibility"] = clean * np.exp(np.random.default_rng(seed).normal(0, NOISE, clean.size))
    frame.to_csv(path, index=False)
    return path


def _chirp(rate_hz=200.0, seconds=9.0):
    """A 1.5-6 Hz chirp of 8 mm on the base, the current stepping 0, 1, 3 A: one test that crosses both resonances."""
    t = np.arange(0.0, seconds, 1.0 / rate_hz)
    phase = 2 * np.pi * np.cumsum(1.5 + 4.5 * t / t[-1]) / rate_hz
    displacement = 0.008 * np.sin(phase)
    acceleration = np.gradient(np.gradient(displacement, 1.0 / rate_hz), 1.0 / rate_hz)
    current = np.where(t < seconds / 3, 0.0, np.where(t < 2 * seconds / 3, 1.0, 3.0))
    return acceleration, current, rate_hz


def _by_name(result):
    return result.constants.set_index("name")


def test_a_sweep_recovers_the_spring_damping_and_torque_scale_within_their_bands(tmp_path):
    result = identify([load_rig(_sweep(tmp_path, (0.0, 0.5, 1.5, 3.0), (5.0, 10.0)))], "torque_scale", HELD)
    assert result.converged
    rows = _by_name(result)
    for name, truth in TRUTH.items():
        row = rows.loc[name]
        assert row["identified"], (name, row["verdict"])
        assert row["low_90"] <= truth <= row["high_90"], (name, truth, row["low_90"], row["high_90"])
    # The truth has no offset: the fit cannot tell a tiny one from none, and says so rather than report a value.
    assert not rows.loc["torque_offset_nm", "identified"]
    assert "its 90 % band reaches 0: the data cannot tell it from none" in rows.loc["torque_offset_nm", "verdict"]
    assert rows.loc["m_p", "verdict"].startswith("held") if "m_p" in rows.index else True
    assert result.notes == ()


def test_one_current_and_one_amplitude_is_reported_as_not_identifying_the_law(tmp_path):
    result = identify([load_rig(_sweep(tmp_path, (1.0,), (10.0,)))], "torque_scale", HELD)
    assert any("one current" in note for note in result.notes)
    assert any("one base amplitude" in note for note in result.notes)
    rows = _by_name(result)
    loose = rows[rows["fitted"] & ~rows["identified"]]
    # At one current the spring and the yield torque both set the one resonance: not both can be fixed.
    assert {"k_t", "kappa"} & set(loose.index), rows[["value", "verdict"]]


def test_a_damper_alone_identifies_the_yield_law_and_holds_what_it_cannot_inform(tmp_path):
    form = DeviceForm("torque_scale", kappa=0.6, torque_offset_nm=0.05)
    rows = []
    rng = np.random.default_rng(3)
    for current in (0.0, 1.0, 2.0, 3.0):
        t = np.linspace(0, 2, 81)
        rotation, rate = 0.5 * np.sin(2 * np.pi * t), 0.5 * 2 * np.pi * np.cos(2 * np.pi * t)
        rows += [(r, w, current, 0.0) for r, w in zip(rotation, rate, strict=True)]
    frame = pd.DataFrame(rows, columns=["rotation_rad", "rate_rad_s", "current_a", "torque_nm"])
    path = tmp_path / "damper.csv"
    frame.to_csv(path, index=False)
    clean = model_values(load_rig(path), HELD, form)
    frame["torque_nm"] = clean * np.exp(rng.normal(0, 0.02, clean.size))
    frame.to_csv(path, index=False)
    result = identify([load_rig(path)], "torque_scale", HELD)
    rows = _by_name(result)
    for name, truth in (("kappa", 0.6), ("torque_offset_nm", 0.05)):
        assert rows.loc[name, "identified"], rows.loc[name, "verdict"]
        assert rows.loc[name, "low_90"] <= truth <= rows.loc[name, "high_90"]
    for name in ("k_t", "c_GB"):
        assert not rows.loc[name, "fitted"] and "no damper data informs it" in rows.loc[name, "verdict"]


@pytest.mark.parametrize("form", FORMS)
def test_every_form_s_parameter_file_is_one_params_check_takes(tmp_path, form):
    """A form's constant the data do not inform is held at its default, an infinite stiffness or dashpot for some:
    the parameter file leaves it out rather than write a value no parameter file holds."""
    from mrptmd.validation.device.rig_synthesis import damper_test
    from mrptmd.validation.studies.parameter_files import load_settings

    frame = damper_test(HELD, DeviceForm("torque_scale", kappa=0.6), (0.0, 1.5, 3.0), seed=2)
    frame.to_csv(tmp_path / "damper.csv", index=False)
    result = identify([load_rig(tmp_path / "damper.csv")], form, HELD)
    path = tmp_path / "identified.toml"
    path.write_text(import_module("mrptmd.validation.api.identify").parameter_text(result, [tmp_path / "damper.csv"]))
    settings = load_settings(path)
    assert settings["form"] is None or settings["form"].name in FORMS


@pytest.mark.parametrize("suffix", [".csv", ".h5"])
def test_a_time_history_recovers_the_constants_in_either_format(tmp_path, suffix):
    import h5py

    from mrptmd.validation.device.rig_synthesis import time_history

    acceleration, current, rate = _chirp()
    truth = {**HELD, "k_t": TRUTH["k_t"], "c_GB": TRUTH["c_GB"]}
    frame = time_history(truth, DeviceForm("torque_scale", kappa=TRUTH["kappa"]), acceleration, current, rate, seed=2)
    path = tmp_path / f"history{suffix}"
    if suffix == ".csv":
        frame.to_csv(path, index=False)
    else:
        with h5py.File(path, "w") as handle:
            for name in frame.columns:
                handle[name] = frame[name].to_numpy()
    data = load_rig(path)
    assert data.kind == "time_history" and data.sample_rate_hz == pytest.approx(rate)
    result = identify([data], "torque_scale", HELD, search=SMALL)
    rows = _by_name(result)
    assert result.converged
    for name, value in TRUTH.items():
        assert rows.loc[name, "identified"] and rows.loc[name, "low_90"] <= value <= rows.loc[name, "high_90"], name
    # No offset in the truth: fitted as it is, it lands at 0 and the verdict says the data push it there.
    offset = rows.loc["torque_offset_nm"]  # against a yield torque of 0.14 N m at 0 A: none, to a thousandth
    assert offset["high_90"] < 1e-3 and offset["low_90"] == 0 and "lower bound (0)" in offset["verdict"]


def test_the_parameter_file_runs_as_the_identified_model(tmp_path):
    """Eq. 5 is linear in the yield-stress coefficients: the torque scale and offset carried into them give the
    identified form's transmissibility exactly, with the paper's element."""
    form = DeviceForm("torque_scale", kappa=0.6, torque_offset_nm=0.03)
    from mrptmd.validation.studies.identify import Identification

    result = Identification(form, {**HELD, "k_t": 2.2}, pd.DataFrame(), pd.DataFrame(), None, ())
    device = parameter_file_device(result)
    f, current = np.array([2.0, 3.0, 4.0, 2.5]), np.array([0.0, 1.0, 3.0, 0.5])
    ours = sine_response(f, current, 0.01, parameter_vector({**HELD, "k_t": 2.2}), device=form)
    carried = sine_response(f, current, 0.01, parameter_vector(device))
    np.testing.assert_allclose(carried.absolute_transmissibility, ours.absolute_transmissibility, rtol=1e-9)


def test_identify_writes_a_parameter_file_that_params_check_takes(tmp_path, capsys):
    from mrptmd.validation.device.rig_synthesis import time_history

    path = _sweep(tmp_path, (0.0, 1.5, 3.0), (10.0,))
    acceleration, current, rate = _chirp(rate_hz=100.0, seconds=3.0)
    truth = {**HELD, "k_t": TRUTH["k_t"], "c_GB": TRUTH["c_GB"]}
    history = time_history(truth, DeviceForm("torque_scale", kappa=TRUTH["kappa"]), acceleration, current, rate)
    history.to_csv(tmp_path / "history.csv", index=False)
    out = tmp_path / "out"
    rig = [str(path), str(tmp_path / "history.csv")]
    args = ["identify", "--rig", *rig, "--set", "m_p=1.2", "--set", "l_p=0.08", "--out", str(out)]
    assert main(args) == 0
    printed = capsys.readouterr().out
    assert "k_t = " in printed and "identified" in printed
    for name in ("identified_constants.csv", "identified_residuals.csv", "identify_facts.json", "report/index.html"):
        assert (out / name).is_file(), name
    figures = sorted(p.name for p in (out / "report" / "figures").glob("*.png"))
    assert figures == ["history.png", "sweep.png"]  # each file drawn against what it varies
    assert main(["params", "--check", str(out / "identified.toml")]) == 0
    assert main(["validate", "--out", str(out), "--quick"]) == 2  # the folder is identify's own
    assert "holds the output of `mrptmd identify`" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("frequency_hz,current_a,amplitude_mm,transmissibility\n2,0,10,1\n", "are no rig data kind's"),
        (
            "frequency_hz,current_a,amplitude_mm,transmissibility,reading\n2,0,10,1,sideways\n",
            "line 2: reading = 'sideways': not a choice",
        ),
        (
            "frequency_hz,current_a,amplitude_mm,transmissibility,reading\n2,4,10,1,absolute\n",
            "line 2: current_a = 4.0 A: out of range; allowed [0, 3] A",
        ),
        (
            "frequency_hz,current_a,amplitude_mm,transmissibility,reading\n2,0,10,-1,absolute\n",
            "transmissibility = -1.0: out of range",
        ),
        (
            "# rig 2\nfrequency_hz,current_a,amplitude_mm,transmissibility,reading\n2,0,10,1,absolute\n3,0,10\n",
            "line 4: 3 fields for the header's 5",
        ),
        (
            "time_s,current_a,base_acceleration_m_s2,pendulum_angle_rad\n0,0,0,0\n0.01,0,0,0\n0.02,0,0,0\n0.04,0,0,0\n",
            "line 5: time_s = 0.04 s: a step of 0.02 s against the file's 0.01 s",
        ),
        (
            "time_s,current_a,pendulum_angle_rad\n0,0,0\n",
            "columns base_displacement_m or base_acceleration_m_s2: give exactly one",
        ),
        ("rotation_rad,rate_rad_s,current_a,torque_nm,colour\n0,1,0,1,red\n", "column colour: not a damper column"),
    ],
)
def test_a_bad_rig_file_is_refused_naming_the_column_and_row(tmp_path, capsys, text, words):
    path = tmp_path / "rig.csv"
    path.write_text(text)
    assert main(["identify", "--rig", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert words in err and str(path) in err, err
    assert not (tmp_path / "out" / "identify_facts.json").exists()


def test_figure_6_resonances_fix_the_spring_and_the_torque_scale(tmp_path):
    """The real case: the paper's rig resonances (Section 3.2: 2.3 Hz at 0 A, 4.6 Hz at 3 A, 2.5 A as 3 A) read as
    a resonance table of the paper's device."""
    text = "current_a,amplitude_mm,resonance_hz,reading\n0,10,2.3,absolute\n2.5,10,4.6,absolute\n3,10,4.6,absolute\n"
    (tmp_path / "figure6.csv").write_text(text)
    result = identify([load_rig(tmp_path / "figure6.csv")], "torque_scale", search=SMALL)
    rows = _by_name(result)
    assert set(rows[rows["fitted"]].index) == {"k_t", "kappa"} and result.converged
    assert "no resonance data informs it" in rows.loc["c_GB", "verdict"]
    # Three resonances for two constants: the fit passes through them, and the verdict says a band needs more.
    for name in ("k_t", "kappa"):
        assert not rows.loc[name, "identified"] and "leave 1 to estimate the noise" in rows.loc[name, "verdict"]
    model = result.residuals["model"].to_numpy()
    np.testing.assert_allclose(model, [2.3, 4.6, 4.6], atol=0.05)  # within the 0.1 Hz the text gives


def test_profiles_and_a_short_posterior_beside_the_laplace_band(tmp_path, capsys):
    """A second and a third method on the damper-alone test: the profile interval holds the truth and agrees with
    the Laplace band; a chain of 30 steps is reported as not converged, never as a result."""
    from mrptmd.validation.device.rig_synthesis import damper_test

    path = tmp_path / "damper.csv"
    damper_test(
        HELD, DeviceForm("torque_scale", kappa=0.6, torque_offset_nm=0.05), (0.0, 1.0, 2.0, 3.0), seed=3
    ).to_csv(path, index=False)
    out = tmp_path / "out"
    args = ["identify", "--rig", str(path), "--set", "m_p=1.2", "--set", "l_p=0.08", "--out", str(out)]
    assert main([*args, "--profiles", "--posterior", "30"]) == 0
    assert "has not converged" in capsys.readouterr().out
    rows = pd.read_csv(out / "identified_constants.csv").set_index("name")
    kappa = rows.loc["kappa"]
    assert kappa["profile_low_90"] <= 0.6 <= kappa["profile_high_90"]
    laplace, profiled = kappa["high_90"] - kappa["low_90"], kappa["profile_high_90"] - kappa["profile_low_90"]
    assert 0.7 < profiled / laplace < 1.4  # the valley is near the parabola the Laplace band assumes
    assert {"posterior_q05", "posterior_q95"} <= set(rows.columns)
    posterior = pd.read_csv(out / "identify_posterior.csv").set_index("name")
    assert (posterior["r_hat"] > 1.01).any() or (posterior["ess_bulk"] < 400).any()
    assert (out / "identify_chain.h5").is_file() and (out / "identify_profiles.csv").is_file()
    assert "NOT converged" in (out / "report" / "index.html").read_text()


def test_a_play_on_a_sweep_is_never_reported_as_identified(tmp_path):
    """A sweep of a device with a play: at some rows its steady state depends on where a run starts (the brake parks
    the pendulum at an angle its history sets; the rattle in the play can be chaotic), and a table does not say how the
    rig reached it. No constant of such a fit may be called identified, and the verdict says why."""
    from mrptmd.validation.device.rig_synthesis import sweep_table
    from mrptmd.validation.studies.identify_play import PlayScreen

    law = DeviceForm("backlash", gap_rad=0.01)
    truth = {**HELD, "k_t": TRUTH["k_t"], "c_GB": TRUTH["c_GB"]}
    frame = sweep_table(truth, law, (0.0, 3.0), (3.0, 10.0), np.linspace(1.5, 7.0, 8), seed=4)
    frame.to_csv(tmp_path / "sweep.csv", index=False)
    result = identify([load_rig(tmp_path / "sweep.csv")], "backlash", HELD, play_screen=PlayScreen(gaps=6, springs=5))
    fitted = _by_name(result)[lambda rows: rows["fitted"]]
    assert not fitted["identified"].any()
    assert fitted["verdict"].str.contains("sweep rows the identified device's steady state depends on where").all()


def test_a_chirp_from_rest_finds_the_play_and_its_bands_hold_the_truth(tmp_path):
    """A time history from rest fixes the history a sweep leaves open. The play screen finds the truth's valley (a
    Sobol design over every bound did not), the starts meet there, the bands settle with the difference step and hold
    the truth. The play and the spring move together (in the play no torque passes, a softer spring looks alike), and
    the verdict says so rather than call each identified."""
    from mrptmd.validation.device.rig_synthesis import time_history

    truth = {**HELD, "k_t": TRUTH["k_t"], "c_GB": TRUTH["c_GB"]}
    acceleration, current, rate = _chirp()
    frame = time_history(truth, DeviceForm("backlash", gap_rad=0.01), acceleration, current, rate, seed=0)
    frame.to_csv(tmp_path / "chirp.csv", index=False)
    result = identify([load_rig(tmp_path / "chirp.csv")], "backlash", HELD)
    assert result.converged and result.calibration.agreeing >= 2
    assert result.play_search is not None and (result.play_search.cells, result.play_search.rounds) == (500, 2)
    rows = _by_name(result)
    for name, value in (("k_t", TRUTH["k_t"]), ("c_GB", TRUTH["c_GB"]), ("gap_rad", 0.01)):
        assert rows.loc[name, "low_90"] <= value <= rows.loc[name, "high_90"], (name, rows.loc[name].to_dict())
    assert rows.loc["c_GB", "identified"], rows.loc["c_GB", "verdict"]
    for name in ("k_t", "gap_rad"):
        assert not rows.loc[name, "identified"]
        assert "moves with" in rows.loc[name, "verdict"], rows.loc[name, "verdict"]
    # The parameter file carries the play in its [form], which seismic runs, and says which values are no result.
    from mrptmd.validation.studies.parameter_files import load_settings

    path = tmp_path / "identified.toml"
    text = import_module("mrptmd.validation.api.identify").parameter_text(result, [tmp_path / "chirp.csv"])
    path.write_text(text)
    assert "# NOT IDENTIFIED: k_t, gap_rad" in text and "# fitted, NOT identified: moves with" in text
    settings = load_settings(path)
    assert settings["form"] == DeviceForm("backlash", gap_rad=rows.loc["gap_rad", "value"])
    assert settings["device"]["k_t"] == pytest.approx(rows.loc["k_t", "value"], rel=1e-12)
