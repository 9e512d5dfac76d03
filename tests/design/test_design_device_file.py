"""A design around a built device: ``[design] device = FILE`` (a parameter file, as identify writes one) holds the
file's constants that are no design variable (an identified yield law) and runs every candidate with its [form]
(an identified play); the chosen design's parameter file carries both back."""

from __future__ import annotations

import numpy as np
import pytest

from mrptmd.validation.design import evaluate
from mrptmd.validation.design.config import DesignConfigError, load_design, motion_sets
from mrptmd.validation.design.outputs import parameter_file
from mrptmd.validation.device.forms import DeviceForm
from mrptmd.validation.studies.parameter_files import load_settings

DESIGN = (
    '[design]\ncontrollers = ["passive"]\npopulation = 2\ngenerations = 1\nfragility_scales = [1.0]\n'
    'detuning = [1.0]\ndevice = "built.toml"\n[baseline]\nsearch = false\n[building]\n[[motions]]\nsite = "firm"\n'
    "design = 1\nheld_out = 1\nseed = 100\n"
)
BUILT = '[device]\nk_t = 2.2\ntau_0 = 500.0\n[form]\nname = "backlash"\ngap_rad = 0.01\n'


def _design(tmp_path, built=BUILT):
    (tmp_path / "built.toml").write_text(built)
    path = tmp_path / "design.toml"
    path.write_text(DESIGN)
    return path


def test_the_file_s_constants_are_held_and_its_form_runs_every_candidate(tmp_path):
    config = load_design(_design(tmp_path))
    space = config.space
    # k_t is a design variable: the search chooses it, the file's value is not held.
    assert space.hardware == {"tau_0": 500.0} and space.file_variables == ("k_t",)
    assert space.form == {"name": "backlash", "gap_rad": 0.01}
    point = {name: np.mean(space.variable_range(name)) for name in space.names if name not in ("gear", "controller")}
    point |= {"gear": 0} if "gear" in space.names else {}
    candidate = space.candidate(point)
    assert candidate["tau_0"] == 500.0 and candidate["form"] == {"name": "backlash", "gap_rad": 0.01}
    # The form reaches the building run: the same candidate without it moves the floors otherwise.
    motion, _ = motion_sets(config, tmp_path / "motions")["design"][0]
    with_play = evaluate.simulate(candidate, config.setting, motion)
    published = evaluate.simulate({k: v for k, v in candidate.items() if k != "form"}, config.setting, motion)
    assert not np.allclose(with_play.displacement, published.displacement, rtol=1e-3, atol=0)
    # The chosen design's file carries the held constants and the form back, and reads as that form.
    text = parameter_file(config, candidate)
    (tmp_path / "chosen.toml").write_text(text)
    settings = load_settings(tmp_path / "chosen.toml")
    assert settings["form"] == DeviceForm("backlash", gap_rad=0.01)
    assert settings["device"]["tau_0"] == 500.0 and "from built.toml" in text


@pytest.mark.parametrize(
    ("built", "words"),
    [
        ("[device]\nk_t = 2.2\n[building]\nm_f = 5.0\n", "[building]: a design has its own building"),
        ('[form]\nname = "backlash"\ngap_rad = -1\n', "[form] gap_rad = -1 rad: out of range"),
        (None, "no such file"),
    ],
)
def test_a_device_file_the_design_cannot_use_is_refused_naming_it(tmp_path, built, words):
    path = _design(tmp_path, built or BUILT)
    if built is None:
        (tmp_path / "built.toml").unlink()
    with pytest.raises(DesignConfigError) as refused:
        load_design(path)
    said = "\n".join(refused.value.problems)
    assert '[design] device = "built.toml"' in said or "[design] device = 'built.toml'" in said, said
    assert words in said, said
