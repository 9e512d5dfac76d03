"""Parameter table and bad-input errors that name the parameter, its unit and the allowed range."""

import math

import numpy as np
import pytest

from mrptmd.derivation.parameters import PARAMETERS
from mrptmd.generated import parameters as generated
from mrptmd.validation.parameters import ParameterError, check_current, parameter_values, parameter_vector


def test_generated_table_is_the_derivation_table():
    assert generated.PARAM_NAMES == tuple(p.name for p in PARAMETERS)
    for row, p in zip(generated.PARAMETER_TABLE, PARAMETERS, strict=True):
        assert row["value"] == p.value and row["unit"] == p.unit and row["source"] == p.source


def test_every_parameter_has_unit_source_and_a_nominal_value_in_range():
    values = parameter_values()
    for row in generated.PARAMETER_TABLE:
        assert row["unit"] and row["source"] and row["description"], row["name"]
        assert row["lower"] <= values[row["name"]] <= row["upper"]


def test_overrides_apply_by_name():
    p = parameter_vector({"m_p": 2.0, "N_R": 43})
    names = generated.PARAM_NAMES
    assert p[names.index("m_p")] == 2.0 and p[names.index("N_R")] == 43.0
    assert p[names.index("m_a")] == 3.2


@pytest.mark.parametrize(
    ("overrides", "pieces"),
    [
        ({"m_p": -1.75}, ["m_p = -1.75 kg", "out of range", "allowed (0, inf) kg"]),
        ({"l_p": 0.0}, ["l_p = 0.0 m", "allowed (0, inf) m"]),
        ({"N_S": 9.5}, ["N_S = 9.5 teeth", "not a whole number", "an integer in [1, 1000] teeth"]),
        ({"N_R": 0}, ["N_R = 0 teeth", "out of range"]),
        ({"c_GB": -0.1}, ["c_GB = -0.1 N*m*s/rad", "allowed [0, inf) N*m*s/rad"]),
        ({"k_t": math.nan}, ["k_t = nan N*m/rad", "not finite"]),
        ({"m_a": "3.2"}, ["m_a = '3.2' kg", "not a number"]),
        ({"mass_pendulum": 1.0}, ["mass_pendulum: unknown parameter", "known parameters are m_a, m_p"]),
        ({"N_R": 8}, ["N_R = 8 teeth must exceed N_S = 9 teeth"]),
        ({"N_R": 40}, ["N_R - N_S = 31 teeth must be even"]),
    ],
)
def test_bad_parameters_raise_named_errors(overrides, pieces):
    with pytest.raises(ParameterError) as err:
        parameter_vector(overrides)
    for piece in pieces:
        assert piece in str(err.value)


def test_all_problems_are_reported_together():
    with pytest.raises(ParameterError) as err:
        parameter_vector({"m_p": -1, "l_p": -1, "nonsense": 3})
    assert len(err.value.problems) == 3


def test_current_outside_the_fitted_range_is_refused():
    np.testing.assert_array_equal(check_current([0.0, 1.8, 3.0]), [0.0, 1.8, 3.0])
    for bad in (-0.1, 3.5, math.nan):
        with pytest.raises(ValueError, match=r"damper current I = .* A is outside the fitted range \[0, 3\] A"):
            check_current(bad)


def test_the_config_references_refusals_are_the_checkers_own_words(tmp_path):
    """Each "a value refused" of the manual's config reference, put in a real file, is refused with those words: by
    a parameter file's check for [device], [building] and [similitude], by a study's for the identified building."""
    from mrptmd.validation.api.reference import config_reference
    from mrptmd.validation.ensemble.config import StudyConfigError, load_study
    from mrptmd.validation.studies.parameter_files import load_settings

    tables = {reference.name: reference for reference in config_reference()}
    files = {
        "`[device]`": ("device", load_settings, ParameterError, ""),
        "`[building]`": ("building", load_settings, ParameterError, ""),
        "`[similitude]`": ("similitude", load_settings, ParameterError, ""),
        "`[building]` of a study or a design": (
            "building",
            load_study,
            StudyConfigError,
            '[[families]]\nsite = "firm"\n',
        ),
    }
    checked = 0
    for name, (section, load, error, rest) in files.items():
        for _, row in tables[name].keys.iterrows():
            words = row["a value refused"].strip("`")
            key = row["key"].strip("`")
            value = words.split(f" {key} = ", 1)[1].split(":")[0].split(" ")[0]
            path = tmp_path / f"{section}_{key}.toml"
            path.write_text(f"[{section}]\n{key} = {value}\n{rest}")
            with pytest.raises(error) as refused:
                load(path)
            assert words.replace("F: ", f"{path}: ", 1) in refused.value.problems, (words, refused.value.problems)
            checked += 1
    assert checked >= len(generated.PARAMETER_TABLE) + 3
