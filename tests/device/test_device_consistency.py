"""A device of in-range values that cannot be built, a setting the command does not use, a parameter given twice:
each refused before any work, naming the keys."""

from __future__ import annotations

import numpy as np
import pytest

import mrptmd
from mrptmd.cli import main
from mrptmd.generated import parameters as table
from mrptmd.validation.building.simulation import UNUSED_DEVICE_PARAMETERS
from mrptmd.validation.parameters import ParameterError, parameter_values


@pytest.mark.parametrize(
    ("overrides", "words"),
    [
        ({"tau_0": -1e6}, "tau_0 = -1e+06: the damper's yield torque (Eq. 5) is -49.32 N*m at I = 0 A"),
        ({"tau_1": 1.0}, "tau_1 = 1: the damper's yield torque (Eq. 5) is -0.007989 N*m at I = 1.6 A"),
        ({"r_i": 0.03}, "r_i = 0.03 m, r_o = 0.02 m: the inner drum must sit inside the outer"),
        ({"r_o": 0.018}, "r_i = 0.015 m, r_o = 0.018 m: the inner drum must sit inside the outer with the coil's 4 mm"),
    ],
)
def test_an_unbuildable_device_is_refused_naming_its_parameters(overrides, words, capsys):
    with pytest.raises(ParameterError) as refused:
        parameter_values(overrides)
    assert any(words in problem for problem in refused.value.problems), refused.value.problems
    name, value = next(iter(overrides.items()))
    assert main(["seismic", "--record", "elcentro", "--set", f"{name}={value}"]) == 2
    assert words in capsys.readouterr().err


def test_the_paper_device_and_a_buildable_change_pass():
    assert parameter_values({"r_o": 0.021, "tau_0": 0.0})["r_o"] == 0.021  # a yield torque of 0 at 0 A is a damper


def test_seismic_refuses_the_device_parameters_its_building_does_not_use(capsys):
    assert main(["seismic", "--record", "elcentro", "--set", "k_a=0"]) == 2
    assert "k_a = 0 N/m: the building model holds the device's frame rigidly" in capsys.readouterr().err


def test_the_unused_parameters_are_exactly_those_a_building_run_ignores():
    """Each device parameter changed in turn on a short run: only ``UNUSED_DEVICE_PARAMETERS`` leave every floor
    number as it was (their declaration is what the building model does, not a guess)."""
    from mrptmd.validation.building import identification, simulation

    # Strong enough for the damper to slip at 1.8 A (passive_on): at rest, or at 0 A (no flux), the MR chain's
    # coefficients would not show.
    t = 0.01 * np.arange(800)
    motion = mrptmd.record_from_array(0.5 * np.sin(2 * np.pi * 1.05 * t) * np.minimum(1.0, t / 2), 0.01, "sine")
    nominal = dict(zip(table.PARAM_NAMES, table.NOMINAL_VALUES, strict=True))
    storeys = identification.identify()  # held: only the device changes

    def floors(device):
        p = identification.building_vector(storeys["stiffness"], storeys["damping"], device_overrides=device)
        run = simulation.simulate(motion, "passive_on", p, simulation.Similitude())
        return run.displacement

    base = floors({})
    ignored = []
    for name in table.PARAM_NAMES:
        changed = nominal[name] + 2 if name in ("N_S", "N_R") else nominal[name] * (0.9 if name == "r_i" else 1.1)
        if np.array_equal(floors({name: changed}), base):
            ignored.append(name)
    assert tuple(ignored) == UNUSED_DEVICE_PARAMETERS


def test_a_parameter_given_twice_is_refused_naming_both_values(tmp_path, capsys):
    assert main(["seismic", "--record", "elcentro", "--set", "m_p=1", "--set", "m_p=2"]) == 2
    assert "--set m_p=1, --set m_p=2: m_p given more than once" in capsys.readouterr().err
    assert main(["validate", "--set", "m_p=1", "--set", "m_p=2", "--out", str(tmp_path / "v")]) == 2
    assert "m_p given more than once" in capsys.readouterr().err
    path = tmp_path / "twice.toml"
    path.write_text("m_p = 1.0\n[device]\nm_p = 2.0\n")
    assert main(["params", "--check", str(path)]) == 2
    assert f"{path}: m_p = 1.0 and [device] m_p = 2.0: given twice" in capsys.readouterr().err


def test_a_study_variant_that_changes_an_unused_parameter_is_refused(tmp_path):
    from mrptmd.validation.ensemble.config import StudyConfigError, load_study

    path = tmp_path / "s.toml"
    path.write_text('[[families]]\nsite = "firm"\n[[variants]]\nname = "v"\ndevice = { c_a = 5.0 }\n')
    with pytest.raises(StudyConfigError, match=r"\[\[variants\]\] #1 device: c_a = 5 N\*s/m: the building model"):
        load_study(path)


def test_a_window_and_delay_past_the_records_end_are_refused(capsys):
    assert main(["seismic", "--record", "elcentro", "--window", "7", "--delay", "1"]) == 2
    err = capsys.readouterr().err
    assert "--window 7 with --delay 1: the first current would be set at 8 s" in err and "never act" in err


def test_a_semi_active_run_whose_controller_never_acts_says_so(tmp_path, capsys):
    """Settings each in range that leave the current where it started: the run is the constant-current one, and
    the command says so instead of printing a passive table as the controller's."""
    path = tmp_path / "c.toml"
    path.write_text("[controller]\nsaturation_hz = [0.1, 0.2]\ninitial_current_a = 3.0\n")
    assert main(["seismic", "--record", "elcentro", "--params", str(path)]) == 0
    assert "notice: the controller never changed the current (held 3 A throughout)" in capsys.readouterr().err
    assert main(["seismic", "--record", "elcentro"]) == 0
    assert "never changed the current" not in capsys.readouterr().err


@pytest.mark.parametrize(("setting", "blamed"), [("m_p=1e-6", "the device's m_p = 1e-06"), ("k_t=1e6", "k_t = 1e+06")])
def test_an_in_range_extreme_is_refused_at_once_naming_the_value(setting, blamed, capsys):
    """A value in its range that makes the building's stiffest mode kilohertz would have a core compiled for minutes
    and then blamed the record; it is refused before, naming the value."""
    import time

    started = time.monotonic()
    assert main(["seismic", "--record", "elcentro", "--set", setting]) == 2
    err = capsys.readouterr().err
    assert blamed in err and "RK4 substeps per record interval" in err and time.monotonic() - started < 60


PHYSICAL = ("m_p", "l_p", "k_t", "c_GB", "r_o", "w_i", "w_o", "tau_0", "tau_1", "B_i1", "B_o1")


def test_random_in_range_devices_are_refused_clearly_or_run_to_a_finite_result(tmp_path):
    """Random combinations of in-range device values (each 0.8-1.25 times the paper's) through `params --check`
    and a short building run: a clear refusal (exit 2, an InputError) or finite floor numbers, never a bug."""
    from hypothesis import HealthCheck, given, settings
    from hypothesis import strategies as st

    from mrptmd.base.errors import InputError

    nominal = dict(zip(table.PARAM_NAMES, table.NOMINAL_VALUES, strict=True))
    t = 0.01 * np.arange(300)
    motion = mrptmd.record_from_array(0.3 * np.sin(2 * np.pi * 1.05 * t), 0.01, "sine")
    factors = st.fixed_dictionaries({name: st.floats(0.8, 1.25) for name in PHYSICAL})

    @settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
    @given(factors)
    def check(chosen):
        device = {name: nominal[name] * factor for name, factor in chosen.items()}
        path = tmp_path / "device.toml"
        path.write_text("[device]\n" + "".join(f"{name} = {value!r}\n" for name, value in device.items()))
        code = main(["params", "--check", str(path)])
        assert code in (0, 2)
        if code == 2:
            return
        try:
            run = mrptmd.seismic(motion, "passive_on", mrptmd.Building.identified(device=mrptmd.Device(device)))
        except InputError:
            return
        assert np.isfinite(run.metrics.drop(columns="floor").to_numpy()).all()

    check()
