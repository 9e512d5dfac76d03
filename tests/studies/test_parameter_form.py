"""A parameter file's [form]: the damper-spring law and its own constants, checked by name and range with every
problem at once; seismic runs it (tests/api/test_api.py), validate names it as a table it does not use."""

from __future__ import annotations

import numpy as np
import pytest

from mrptmd.validation.device.forms import DeviceForm
from mrptmd.validation.parameters import ParameterError
from mrptmd.validation.studies.parameter_files import load_parameter_file, load_settings


def test_a_form_table_is_read_as_its_device_form(tmp_path):
    path = tmp_path / "play.toml"
    path.write_text(
        '[device]\nk_t = 2.0\n[form]\nname = "backlash_rate_dependent"\ngap_rad = 0.004\ncreep_damping_nms = 3.0\n'
    )
    form = load_settings(path)["form"]
    assert form == DeviceForm("backlash_rate_dependent", gap_rad=0.004, creep_damping_nms=3.0)
    plain = tmp_path / "plain.toml"
    plain.write_text("k_t = 2.0\n")
    assert load_settings(plain)["form"] is None  # no [form]: the published element


def test_every_problem_of_a_form_table_is_named_at_once(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('[device]\nm_p = -1\n[form]\nname = "backlash"\ngap_rad = -0.01\nkappa = 0.5\ncolour = 1\n')
    with pytest.raises(ParameterError) as refused:
        load_settings(path)
    problems = "\n".join(refused.value.problems)
    assert "[device] m_p = -1" in problems
    assert "[form] gap_rad = -0.01 rad: out of range; allowed [0, inf) rad" in problems
    assert "[form] kappa: not a constant of the backlash form (its constants: gap_rad)" in problems
    assert "[form] colour: unknown key" in problems


def test_a_form_without_a_name_is_refused_saying_which_names_there_are(tmp_path):
    path = tmp_path / "nameless.toml"
    path.write_text("[form]\ngap_rad = 0.01\n")
    with pytest.raises(ParameterError, match=r"\[form\]: no name; give name = one of published, torque_scale"):
        load_settings(path)


def test_validate_says_it_does_not_use_a_form(tmp_path):
    path = tmp_path / "play.toml"
    path.write_text('[device]\nk_t = 2.0\n[form]\nname = "backlash"\ngap_rad = 0.01\n')
    said = []
    assert load_parameter_file(path, log=said.append) == {"k_t": 2.0}
    assert len(said) == 1 and "not used: [form] name = 'backlash'" in said[0]


def test_a_form_reaches_the_controller_s_own_law():
    """seismic's device laws are mapped for the device's form: a play moves the resonances the law is fitted to."""
    from mrptmd.validation.building.controllers import controller_for_law
    from mrptmd.validation.parameters import parameter_vector

    p = parameter_vector({"k_t": 2.2})
    _, published = controller_for_law("device_10mm", 3.0, p)
    _, with_play = controller_for_law("device_10mm", 3.0, p, DeviceForm("backlash", gap_rad=0.02))
    assert published.shape == with_play.shape
    assert not np.allclose(published.select_dtypes("number"), with_play.select_dtypes("number"))
