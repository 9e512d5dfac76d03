"""Parameter table and bad-input errors that name the parameter, its unit and the allowed range."""

import json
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


def _toml(value) -> str:
    """A value as a TOML file writes it (the reference's refused values are numbers, words, flags and lists)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    return repr(value)


STUDY_REST = '[[families]]\nsite = "firm"\n'
DESIGN_REST = (
    '[design]\ncontrollers = ["passive"]\npopulation = 2\ngenerations = 1\nfragility_scales = [1.0]\n'
    'detuning = [1.0]\n[baseline]\nsearch = false\n[building]\n[[motions]]\nsite = "firm"\ndesign = 1\n'
    "held_out = 1\nseed = 100\n"
)


def _family(key: str, value: str) -> str:
    site = "" if key == "site" else 'site = "firm"\n'
    return f"[[families]]\n{site}{key} = {value}\n"


def _reference_files():
    """For each table of the config reference: the loader, its error, and the file holding ``key = value`` there."""
    from mrptmd.validation.design.config import DesignConfigError, load_design
    from mrptmd.validation.ensemble.config import StudyConfigError, load_study
    from mrptmd.validation.studies.parameter_files import load_settings

    def section(name, rest=""):
        return lambda key, value: f"[{name}]\n{key} = {value}\n{rest}"

    parameter = (load_settings, ParameterError)
    study, designs = (load_study, StudyConfigError), (load_design, DesignConfigError)
    return {
        "`[device]`": (*parameter, section("device")),
        "`[building]`": (*parameter, section("building")),
        "`[similitude]`": (*parameter, section("similitude")),
        "`[form]`": (*parameter, section("form")),
        "`[building]` of a study or a design": (*study, section("building", STUDY_REST)),
        "`[study]`": (*study, section("study", STUDY_REST)),
        "`[[families]]` of a study": (*study, _family),
        "`[[variants]]` of a study": (*study, lambda key, value: f"{STUDY_REST}[[variants]]\n{key} = {value}\n"),
        "`[design]`": (*designs, None),
        "`[baseline]` of a design": (*designs, None),
        "`[[motions]]` of a design": (*designs, None),
        "`[records]` of a design": (*designs, None),
        "`[levels]` of a design": (*designs, None),
        "`[[scenarios]]` of a design": (*designs, None),
    }


def _design_file(table: str, key: str, value: str) -> str:
    """The small design file with ``key = value`` in ``table`` (a design's every table but [design] is replaced)."""
    lines = {
        "design": [
            'controllers = ["passive"]',
            "population = 2",
            "generations = 1",
            "fragility_scales = [1.0]",
            "detuning = [1.0]",
        ],
        "baseline": ["search = false"],
        "motions": ['site = "firm"', "design = 1", "held_out = 1", "seed = 100"],
    }
    body = {name: {line.split(" = ")[0]: line for line in given} for name, given in lines.items()}
    text = ""
    for name in ("design", "baseline", "motions"):
        entries = dict(body[name])
        if name == table:
            entries[key] = f"{key} = {value}"
            if key == "search":
                entries = {key: entries[key]}
        header = "[[motions]]" if name == "motions" else f"[{name}]"
        text += header + "\n" + "\n".join(entries.values()) + "\n"
    text += "[building]\n"
    if table == "records":
        text += f"[records]\n{key} = {value}\n"
    elif table == "levels":
        text += f"[levels]\nservice = {{ {key} = {value} }}\n" if key != "factor" else f"[levels]\nservice = {value}\n"
    elif table == "scenarios":
        name = "" if key == "name" else 'name = "x"\n'
        text += f"[[scenarios]]\n{name}{key} = {value}\n"
    return text


def test_the_config_references_refusals_are_the_checkers_own_words(tmp_path):
    """Each "a value refused" of the manual's config reference, put in a real file of its table, is refused with
    those words by that file's loader: parameter files, studies and designs, every declared table."""
    from mrptmd.validation.api.reference import config_reference, refused_value

    tables = {reference.name: reference for reference in config_reference()}
    files = _reference_files()
    # [controller] is checked by the controller's own code (its keys depend on each other), not by declared fields.
    assert set(files) == {name for name, table in tables.items() if table.rows}, "a declared table without a file"
    declared = {
        "`[design]`": "design",
        "`[baseline]` of a design": "baseline",
        "`[[motions]]` of a design": "motions",
        "`[records]` of a design": "records",
        "`[levels]` of a design": "levels",
        "`[[scenarios]]` of a design": "scenarios",
    }
    checked = 0
    for name, (load, error, write) in files.items():
        rows = {row["name"]: row for row in tables[name].rows}
        for _, row in tables[name].keys.iterrows():
            words = row["a value refused"].strip("`")
            key = row["key"].strip("`")
            value = _toml(refused_value(rows[key]))
            text = _design_file(declared[name], key, value) if write is None else write(key, value)
            path = tmp_path / f"{checked}.toml"
            path.write_text(text)
            with pytest.raises(error) as refused:
                load(path)
            assert words.replace("F: ", f"{path}: ", 1) in refused.value.problems, (words, refused.value.problems)
            checked += 1
    assert checked >= len(generated.PARAMETER_TABLE) + 40
