"""The design search (``mrptmd design``): its config refuses every bad input naming the key and what is allowed;
its gears, space and store keys are what they claim; a search resumes from its store, goes further with more
generations, reuses nothing for another building, finishes with failed or infeasible candidates, and ``fresh``
removes only its own files.

The searches are tiny (population 4, 1-2 generations, one design and one held-out firm motion, one fragility
scale, the passive controller) on the session's in-process cluster (tests/design/conftest.py); most start from a
copy of one base run's folder, whose store answers what they share with it.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
import shutil
import types
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from mrptmd.base.errors import InputError
from mrptmd.cli import main
from mrptmd.validation.design import evaluate, outputs, search
from mrptmd.validation.design import run as design_run
from mrptmd.validation.design.config import DesignConfigError, load_design, motion_sets
from mrptmd.validation.design.evaluate import Evaluation
from mrptmd.validation.design.gears import refusal
from mrptmd.validation.design.run import OUTPUTS, run_design
from mrptmd.validation.design.space import COIL_GAP_M, PAPER_GEAR, allowed_gears, paper_candidate
from mrptmd.validation.design.store import Store, evaluation_key, row_of, run_key

DESIGN = """\
controllers = ["passive"]
objectives = ["p50:rms_disp_top", "p90:peak_drift"]
population = 4
generations = 2
seed = 1
fragility_scales = [1.0]
detuning = [1.0]
"""
MOTIONS = """\
site = "firm"
design = 1
held_out = 1
seed = 100
"""
CONSTRAINTS = '"max:pendulum_angle_deg" = 60.0\n'
# The baseline search as small as the design's (it runs after every tiny search that chooses a design).
BASELINE = "population = 4\ngenerations = 1\n"


def _text(
    design=DESIGN, constraints=CONSTRAINTS, building="", motions=MOTIONS, extra="", top="", baseline=BASELINE
) -> str:
    sections = [top, f"[design]\n{design}", f"[constraints]\n{constraints}"]
    sections += [f"[building]\n{building}", f"[baseline]\n{baseline}"]
    if motions is not None:
        sections.append(f"[[motions]]\n{motions}")
    return "\n".join([*sections, extra])


def _write(folder: Path, text: str, name: str = "tiny.toml") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    path.write_text(text)
    return path


def _design(old: str, new: str) -> str:
    assert old in DESIGN
    return DESIGN.replace(old, new)


# --- the config: every bad input refused, naming the key and what is allowed ------------------------------------

OBJECTIVES = 'objectives = ["p50:rms_disp_top", "p90:peak_drift"]'
CONTROLLERS = 'controllers = ["passive"]'
SPEC = "'statistic:quantity' with a statistic of p50, p90, max, mean"
VARIABLE = "a number, or [low, high] with low < high, in"
STOREYS = "5 finite numbers"
PAIRS = "a non-empty list of [N_S, N_R] tooth counts"
NO_DESIGN = "no design motions: give [[motions]] with design > 0"
NO_HELD_OUT = "no held-out motions: give [[motions]] with held_out > 0"

FIXED_ALL = {
    "m_p": 1.75,
    "l_p": 0.07,
    "k_t": 1.67,
    "c_GB": 0.015,
    "r_i": 0.015,
    "w_i": 0.01,
    "r_o": 0.02,
    "w_o": 0.014,
    "current_a": 1.8,
}
# (name, the file's text, what the message must say: the key and what is allowed)
BAD_CONFIGS = [
    (
        "population a string",
        _text(_design("population = 4", 'population = "4"')),
        ["population = '4'", "an integer in [2, 1000]"],
    ),
    (
        "population 1",
        _text(_design("population = 4", "population = 1")),
        ["[design] population = 1:", "an integer in [2, 1000]"],
    ),
    (
        "population not whole",
        _text(_design("population = 4", "population = 4.5")),
        ["population = 4.5", "an integer in [2, 1000]"],
    ),
    (
        "population true",
        _text(_design("population = 4", "population = true")),
        ["population = true:", "an integer in [2, 1000]"],
    ),
    (
        "generations 0",
        _text(_design("generations = 2", "generations = 0")),
        ["generations = 0:", "an integer in [1, 1000]"],
    ),
    (
        "seed negative",
        _text(_design("seed = 1", "seed = -1")),
        ["[design] seed = -1:", "an integer in [0, 4294967295]"],
    ),
    ("unknown design key", _text(DESIGN + "populaton = 4\n"), ["[design] populaton: unknown key", "population"]),
    ("unknown table", _text(extra="[desing]\npopulation = 4\n"), ["desing: unknown key", "design"]),
    (
        "controllers empty",
        _text(_design(CONTROLLERS, "controllers = []")),
        ["controllers = []:", "not a non-empty list", "'passive', 'stft'"],
    ),
    ("controller unknown", _text(_design(CONTROLLERS, 'controllers = ["lqr"]')), ["['lqr']", "amplitude_aware"]),
    (
        "controller twice",
        _text(_design(CONTROLLERS, 'controllers = ["passive", "passive"]')),
        ["controllers = ['passive', 'passive']:", "given twice"],
    ),
    ("objectives empty", _text(_design(OBJECTIVES, "objectives = []")), ["objectives = []:", "a non-empty list"]),
    (
        "objectives a string",
        _text(_design(OBJECTIVES, 'objectives = "p50:rms_disp_top"')),
        ["objectives = 'p50:rms_disp_top':", "a non-empty list"],
    ),
    (
        "objective p95:x",
        _text(_design(OBJECTIVES, 'objectives = ["p95:x"]')),
        ["objectives = ['p95:x']: 'p95:x' is not an objective", SPEC],
    ),
    (
        "objective without statistic",
        _text(_design(OBJECTIVES, 'objectives = ["rms_disp_top"]')),
        ["objectives = ['rms_disp_top']: 'rms_disp_top' is not an objective", SPEC],
    ),
    (
        "objective twice",
        _text(_design(OBJECTIVES, 'objectives = ["p90:peak_drift", "p90:peak_drift"]')),
        ["[design] objectives = ", "given twice"],
    ),
    (
        "choose a non-objective",
        _text(DESIGN + 'choose = "max:peak_current_a"\n'),
        ["[design] choose = 'max:peak_current_a':", "'knee' or one of the objectives"],
    ),
    (
        "fragility scales empty",
        _text(_design("fragility_scales = [1.0]", "fragility_scales = []")),
        ["fragility_scales = []:", "(0, 20]"],
    ),
    (
        "fragility scale negative",
        _text(_design("fragility_scales = [1.0]", "fragility_scales = [-1.0]")),
        ["fragility_scales = [-1.0]:", "(0, 20]"],
    ),
    ("drift threshold 0", _text(DESIGN + "drift_threshold = 0\n"), ["drift_threshold = 0:", "(0, 0.5]"]),
    ("constraint bad spec", _text(constraints='"max:angle" = 30.0\n'), ["[constraints] 'max:angle'", SPEC]),
    (
        "constraint limit a string",
        _text(constraints='"max:pendulum_angle_deg" = "30"\n'),
        ["[constraints] 'max:pendulum_angle_deg' = '30':", "a finite number"],
    ),
    (
        "building k with f_1_hz",
        _text(building="f_1_hz = 4.0\nk = [1e4, 1e4, 1e4, 1e4, 1e4]\nc = [1, 1, 1, 1, 1]\n"),
        ["[building] k, c with f_1_hz", "not both"],
    ),
    ("building k without c", _text(building="k = [1e4, 1e4, 1e4, 1e4, 1e4]\n"), ["[building] k without c"]),
    (
        "building k of 4 values",
        _text(building="k = [1e4, 1e4, 1e4, 1e4]\nc = [1, 1, 1, 1, 1]\n"),
        ["[building] k = [10000.0, 10000.0, 10000.0, 10000.0]:", STOREYS],
    ),
    (
        "building damping negative",
        _text(building="k = [1e4, 1e4, 1e4, 1e4, 1e4]\nc = [-1, 1, 1, 1, 1]\n"),
        ["[building] c = [-1, 1, 1, 1, 1]:", f"{STOREYS} >= 0"],
    ),
    (
        "building stiffer than any identified one",
        _text(building="k = [1e12, 1e12, 1e12, 1e12, 1e12]\nc = [0, 0, 0, 0, 0]\n"),
        ["[building] k = ", "a first mode of 1.733e+04 Hz", "allowed (0, 50] Hz"],
    ),
    ("building zeta_1 negative", _text(building="zeta_1 = -0.02\n"), ["[building] zeta_1 = -0.02:", "(0, 0.99]"]),
    ("building f_1_hz a string", _text(building='f_1_hz = "4.2"\n'), ["[building] f_1_hz = '4.2':", "(0, 50]"]),
    ("building unknown key", _text(building="f1 = 4.2\n"), ["[building] f1: unknown key", "f_1_hz"]),
    ("building not a table", "building = 3\n" + _text().replace("[building]\n", ""), ["building = 3:", "a table"]),
    (
        "motions a table",
        _text(motions=None, extra="[motions]\n" + MOTIONS),
        ["[motions] is a table", "write [[motions]]"],
    ),
    ("motions a number", "motions = 3\n" + _text(motions=None), ["motions = 3:", "[[motions]] sections"]),
    ("no motions", _text(motions=None), [NO_DESIGN, NO_HELD_OUT]),
    ("design 0 and held_out 0", _text(motions='site = "firm"\ndesign = 0\nheld_out = 0\n'), [NO_DESIGN, NO_HELD_OUT]),
    ("site unknown", _text(motions='site = "rock"\ndesign = 1\nheld_out = 1\n'), ["site = 'rock':", "'soft', 'firm'"]),
    ("site missing", _text(motions="design = 1\nheld_out = 1\n"), ["[[motions]] #1 site: missing", "soft, firm"]),
    (
        "design motions not whole",
        _text(motions='site = "firm"\ndesign = 1.5\nheld_out = 1\n'),
        ["[[motions]] #1 design = 1.5:", "not a whole number", "an integer in [0, 2000]"],
    ),
    (
        "site twice",
        _text(motions=MOTIONS + "\n[[motions]]\n" + MOTIONS),
        ["[[motions]] site 'firm' twice", "one family per site"],
    ),
    (
        "records folder missing",
        _text(extra='[records]\nfolder = "no/such/folder"\n'),
        ["[records] folder = 'no/such/folder':", "no folder"],
    ),
    ("records folder empty", _text(extra='[records]\nfolder = "empty"\n'), ["[records] folder = 'empty':", ".at2"]),
    ("records set without folder", _text(extra='[records]\nset = "design"\n'), ["[records] set = 'design' without"]),
    ("records set unknown", _text(extra='[records]\nset = "train"\n'), ["[records] set = 'train':", "'held_out'"]),
    ("variable unknown", _text(extra="[variables]\nmass = [1, 2]\n"), ["[variables] mass: unknown key", "m_p"]),
    (
        "bounds reversed",
        _text(extra="[variables]\nk_t = [6.0, 0.4]\n"),
        ["[variables] k_t = [6.0, 0.4]:", VARIABLE, "[0.4, 6] N*m/rad"],
    ),
    (
        "bounds outside the buildable range",
        _text(extra="[variables]\nk_t = [0.1, 6.0]\n"),
        ["[variables] k_t = [0.1, 6.0]:", "[0.4, 6] N*m/rad"],
    ),
    (
        "fixed value outside the buildable range",
        _text(extra="[variables]\nm_p = 10.0\n"),
        ["[variables] m_p = 10.0:", "[0.5, 3.5] kg"],
    ),
    ("three bounds", _text(extra="[variables]\nl_p = [0.05, 0.06, 0.07]\n"), ["l_p = [0.05, 0.06, 0.07]:", VARIABLE]),
    (
        "semi-active with no current",
        _text(_design(CONTROLLERS, 'controllers = ["passive", "stft"]'), extra="[variables]\ncurrent_a = 0.0\n"),
        ["[variables] current_a = 0.0:", "stft", "allowed (0, 3] A"],
    ),
    (
        "drums without the coil's room",
        _text(extra="[variables]\nr_i = [0.017, 0.0175]\nr_o = [0.015, 0.0205]\n"),
        ["[variables] r_i = [0.017, 0.0175], r_o = [0.015, 0.0205]:", "r_o - r_i >= 0.004 m"],
    ),
    (
        "gears with no buildable pair",
        _text(extra="[gears]\nsun = [9, 9]\nring = [40, 40]\n"),
        ["[gears] sun [9, 9], ring [40, 40], 2 planets:", "no gearbox can be built"],
    ),
    ("gear pair of odd difference", _text(extra="[gears]\npairs = [[9, 40]]\n"), ["[gears] pairs = [[9, 40]]:", PAIRS]),
    ("gear pairs empty", _text(extra="[gears]\npairs = []\n"), ["[gears] pairs = []:", PAIRS]),
    ("gear pair twice", _text(extra="[gears]\npairs = [[9, 41], [9, 41]]\n"), ["[gears] pairs = ", "given twice"]),
    (
        "gear pair unbuildable with its planets",
        _text(extra="[gears]\npairs = [[9, 41]]\nplanets = 3\n"),
        ["[gears] pairs = [[9, 41]]:", "cannot be built with 3 planets"],
    ),
    (
        "gear pairs with tooth limits",
        _text(extra="[gears]\npairs = [[9, 41]]\nsun = [9, 21]\n"),
        ["[gears] pairs with sun", "not both"],
    ),
    ("planets 0", _text(extra="[gears]\nplanets = 0\n"), ["[gears] planets = 0:", "1-12"]),
    ("seed with seeds", _text(DESIGN + "seeds = [1, 2]\n"), ["[design] seed and seeds: give one"]),
    ("seeds empty", _text(_design("seed = 1", "seeds = []")), ["[design] seeds = []:", "a non-empty list of integers"]),
    ("seed twice", _text(_design("seed = 1", "seeds = [1, 1]")), ["[design] seeds = [1, 1]:", "given twice"]),
    (
        "level aggregate unknown",
        _text(DESIGN + 'level_aggregate = "mean"\n'),
        ["[design] level_aggregate = 'mean':", "'weighted', 'worst'"],
    ),
    (
        "scenario aggregate unknown",
        _text(DESIGN + 'scenario_aggregate = "best"\n'),
        ["[design] scenario_aggregate = 'best':", "'median', 'worst'"],
    ),
    ("tolerance 0", _text(DESIGN + "tolerance = 0\n"), ["[design] tolerance = 0:", "(0, 1)"]),
    ("patience 0", _text(DESIGN + "patience = 0\n"), ["[design] patience = 0:", "an integer in [1, 1000]"]),
    (
        "level factor negative",
        _text(extra="[levels]\nservice = -0.5\n"),
        ["[levels] service factor = -0.5:", "(0, 20]"],
    ),
    (
        "level weight zero",
        _text(extra="[levels]\nservice = { factor = 0.5, weight = 0 }\n"),
        ["[levels] service weight = 0:", "(0, 1e+06]"],
    ),
    ("level unknown key", _text(extra="[levels]\nservice = { factor = 0.5, wieght = 1 }\n"), ["wieght: unknown key"]),
    ("two levels alike", _text(extra="[levels]\na = 1.0\nb = 1.0\n"), ["[levels]", "two levels of the same factor"]),
    ("scenarios a table", _text(extra="[scenarios]\nname = 'x'\n"), ["[scenarios] is a table", "[[scenarios]]"]),
    (
        "scenario without a building",
        _text(extra="[[scenarios]]\nname = 'x'\n"),
        ["[[scenarios]] #1: give f_1_factor and/or zeta_factor"],
    ),
    ("scenario named nominal", _text(extra="[[scenarios]]\nname = 'nominal'\nf_1_factor = 0.9\n"), ["given twice"]),
    (
        "scenario scaled and identified",
        _text(extra="[[scenarios]]\nname = 'x'\nf_1_factor = 0.9\nf_1_hz = 3.0\n"),
        ["f_1_factor with f_1_hz", "not both"],
    ),
    (
        "scenario factor out of range",
        _text(extra="[[scenarios]]\nname = 'x'\nf_1_factor = 9.0\n"),
        ["f_1_factor = 9.0", "(0.2, 5]"],
    ),
    (
        "scenario facts missing",
        _text(extra="[[scenarios]]\nname = 'calibrated'\nfacts = 'no/such.json'\n"),
        ["[[scenarios]] #1 facts = 'no/such.json':", "run `mrptmd validate` first"],
    ),
    ("baseline unknown key", _text(baseline="populaton = 4\n"), ["[baseline] populaton: unknown key"]),
    (
        "baseline population 1",
        _text(baseline="population = 1\n"),
        ["[baseline] population = 1:", "an integer in [2, 1000]"],
    ),
    (
        "mass objective with a baseline",
        _text(_design(OBJECTIVES, 'objectives = ["p50:rms_disp_top", "pendulum_mass_kg"]')),
        ["'pendulum_mass_kg' with [baseline] search = true"],
    ),
    (
        "detuning out of range",
        _text(_design("detuning = [1.0]", "detuning = [0.1]")),
        ["[design] detuning = [0.1]:", "(0.2, 5]"],
    ),
    ("not TOML", "this is [not toml\n", ["not a TOML file"]),
    ("an array of [[design]] tables", "[[design]]\npopulation = 4\n", ["design = [", "must be a table ([design])"]),
    (
        "a floor mass for the identified building",
        _text(building="f_1_hz = 4.22\nm_f = 12.0\n"),
        ["[building] m_f without k and c", "give the storeys (k and c) with them"],
    ),
    (
        "nothing left to search",
        _text(
            extra="[variables]\n"
            + "".join(f"{name} = {value}\n" for name, value in FIXED_ALL.items())
            + "[gears]\npairs = [[9, 41]]\n"
        ),
        ["every variable fixed, one gear pair and one controller: nothing is left to search"],
    ),
]


@pytest.mark.parametrize(("text", "expected"), [c[1:] for c in BAD_CONFIGS], ids=[c[0] for c in BAD_CONFIGS])
def test_a_bad_config_is_refused_naming_the_key_and_what_is_allowed(tmp_path, capsys, text, expected):
    (tmp_path / "empty").mkdir()  # a records folder holding no record file
    path = _write(tmp_path, text)
    out = tmp_path / "out"
    assert main(["design", "--config", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and "internal error" not in err, err
    assert str(path) in err, err
    for part in expected:
        assert part in err, f"{part!r} not in:\n{err}"
    assert not out.exists()  # refused before any work


def test_every_problem_of_a_file_is_reported_at_once(tmp_path):
    text = _text(_design("population = 4", "population = 1"), building="zeta_1 = -1\n", extra="[gears]\nplanets = 0\n")
    with pytest.raises(DesignConfigError) as caught:
        load_design(_write(tmp_path, text))
    problems = caught.value.problems
    assert len(problems) == 3 and all(p.startswith(str(tmp_path / "tiny.toml")) for p in problems), problems


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda p: p.write_bytes(_text().encode().replace(b"firm", b"f\xffrm")), "not UTF-8 text (byte 0xff)"),
        (lambda p: p.mkdir(), "is a folder, not a file"),
        (lambda p: None, "does not exist"),
    ],
    ids=["not UTF-8", "a folder", "missing"],
)
def test_a_config_that_is_not_a_utf8_toml_file_is_refused(tmp_path, capsys, make, message):
    path = tmp_path / "design.toml"
    make(path)
    assert main(["design", "--config", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert message in err and str(path) in err and "Traceback" not in err, err


@pytest.mark.parametrize(
    ("option", "message"),
    [(["--generations", "0"], "--generations 0: allowed 1-1000"), (["--workers", "0"], "--workers 0: allowed 1-256")],
)
def test_a_bad_option_is_refused_before_any_work(tmp_path, capsys, option, message):
    out = tmp_path / "out"
    assert main(["design", "--config", str(_write(tmp_path, _text())), "--out", str(out), *option]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err, err
    assert not out.exists()


def test_the_config_keeps_what_it_was_given(tmp_path):
    text = _text(
        _design(CONTROLLERS, 'controllers = ["passive", "amplitude_aware"]'),
        extra="[variables]\nk_t = [1.0, 2.0]\nm_p = 1.5\n[gears]\npairs = [[10, 40], [9, 41]]\n",
    )
    config = load_design(_write(tmp_path, text))
    assert config.space.bounds["k_t"] == (1.0, 2.0) and config.space.fixed == {"m_p": 1.5}
    assert config.space.gears == ((10, 40), (9, 41))  # by ratio
    assert config.space.names == (
        "l_p", "k_t", "c_GB", "r_i", "w_i", "r_o_share", "w_o", "current_a", "gear", "controller"
    )  # fmt: skip
    assert config.seeds == (1,) and [c.label for c in config.cells] == ["design/nominal"]
    assert config.setting.tuning_hz == pytest.approx(config.setting.first_mode_hz)


# --- gears, space, keys, store ----------------------------------------------------------------------------------


def _counted(n_s: int, n_r: int, planets: int) -> bool:
    """Whole planet teeth (at least 9) and equal spacing, afresh; the cut gears' rules are tests/test_gears.py's."""
    if n_r <= n_s or (n_r - n_s) % 2:
        return False
    n_p = (n_r - n_s) // 2
    return not (n_s + n_r) % planets and n_p >= 9  # the planet no smaller than the paper's 9-tooth sun


def test_the_papers_gearbox_is_allowed_with_two_planets_only():
    assert PAPER_GEAR in allowed_gears(planets=2)
    for planets in range(3, 13):
        assert PAPER_GEAR not in allowed_gears(planets=planets), planets
    assert allowed_gears((9, 9), (41, 41), 5) == []  # 50/5 is whole, but five planets of 16 teeth collide


@pytest.mark.parametrize("planets", [1, 2, 3, 4, 5, 6])
def test_every_allowed_gear_pair_can_be_built_and_none_is_left_out(planets):
    pairs = allowed_gears(planets=planets)
    assert pairs, planets
    counted = {(s, r) for s in range(9, 22) for r in range(30, 64) if _counted(s, r, planets)}
    assert set(pairs) <= counted
    assert all(refusal(pair, planets) for pair in counted - set(pairs))  # each one left out for a stated reason
    ratios = [r / s for s, r in pairs]
    assert ratios == sorted(ratios) and len(set(pairs)) == len(pairs)
    assert (10, 38) in allowed_gears(planets=3) and (10, 40) not in allowed_gears(planets=5)


@pytest.fixture(scope="module")
def full_space(tmp_path_factory):
    folder = tmp_path_factory.mktemp("space")
    controllers = 'controllers = ["passive", "stft", "amplitude_aware"]'
    return load_design(_write(folder, _text(_design(CONTROLLERS, controllers)))).space


def _points(space, n: int, seed: int = 0) -> list[dict]:
    from pymoo.core.mixed import MixedVariableSampling
    from pymoo.core.problem import Problem

    problem = Problem(vars=space.variables(), n_obj=1)
    return MixedVariableSampling()._do(problem, n, random_state=np.random.default_rng(seed))


def test_every_point_is_a_buildable_candidate_and_round_trips(full_space):
    space = full_space
    assert space.names[-2:] == ("gear", "controller")
    for point in _points(space, 200):
        candidate = space.candidate(point)
        assert (int(candidate["N_S"]), int(candidate["N_R"])) in space.gears
        # the drums leave the coil its room by construction, within their bounds
        assert candidate["r_o"] - candidate["r_i"] >= COIL_GAP_M - 1e-15
        for name in ("r_i", "r_o"):
            low, high = space.bounds[name]
            assert low <= candidate[name] <= high + 1e-15
        if candidate["controller"] == "tmd":  # its drums and current are the paper's whatever the point said
            continue
        back = space.point(candidate)
        assert back.keys() == point.keys() and back["controller"] == point["controller"]
        assert {n: v for n, v in back.items() if n != "controller"} == pytest.approx(
            {n: v for n, v in point.items() if n != "controller"}, rel=1e-12, abs=1e-12
        )
    for controller in space.controllers:
        paper = paper_candidate(controller)
        again = space.candidate(space.point(paper))
        assert again["controller"] == controller
        assert {n: v for n, v in again.items() if n != "controller"} == pytest.approx(
            {n: v for n, v in paper.items() if n != "controller"}
        )


def test_a_fixed_variable_is_in_every_candidate_and_not_in_the_point(tmp_path):
    config = load_design(_write(tmp_path, _text(extra="[variables]\nm_p = 1.5\n[gears]\npairs = [[9, 41]]\n")))
    space = config.space
    assert "m_p" not in space.names and "gear" not in space.names and "controller" not in space.names
    (point,) = _points(space, 1)
    candidate = space.candidate(point)
    assert candidate["m_p"] == 1.5 and (candidate["N_S"], candidate["N_R"]) == (9.0, 41.0)
    assert space.point(candidate) == pytest.approx(point)


def test_a_point_the_space_cannot_hold_is_none(full_space):
    assert full_space.point({**paper_candidate(), "k_t": 100.0}) is None
    assert full_space.point({**paper_candidate(), "N_S": 9.0, "N_R": 40.0}) is None  # no planet of whole teeth


@pytest.fixture(scope="module")
def keyed(tmp_path_factory):
    """A config's cells and two design motions (not written: a synthetic motion is known by its generator inputs)."""
    folder = tmp_path_factory.mktemp("keys")
    config = load_design(_write(folder, _text(motions='site = "firm"\ndesign = 2\nheld_out = 1\nseed = 100\n')))
    motions = motion_sets(config, folder / "motions")["design"]
    return config.cells, tuple(m for m, _ in motions)


def test_an_evaluation_key_changes_with_all_that_changes_the_numbers(keyed):
    cells, (first, second) = keyed
    (cell,) = cells
    setting = cell.setting
    candidate = paper_candidate("passive")
    key = evaluation_key(candidate, cells, ((first, 1.0),))
    assert key == evaluation_key(dict(reversed(candidate.items())), cells, ((first, 1.0),))  # not dict order
    last_bit = {**candidate, "k_t": math.nextafter(candidate["k_t"], math.inf)}
    stiffer = dataclasses.replace(setting, stiffness=(setting.stiffness[0] * 1.001, *setting.stiffness[1:]))
    louder = dataclasses.replace(setting, amplitude_factor=1.1)
    retuned = dataclasses.replace(setting, tuning_hz=setting.tuning_hz * 1.01)

    def with_cell(**change):
        return (dataclasses.replace(cell, **change),)

    changed = {
        "a candidate value's last bit": evaluation_key(last_bit, cells, ((first, 1.0),)),
        "the controller": evaluation_key({**candidate, "controller": "stft"}, cells, ((first, 1.0),)),
        "the building": evaluation_key(candidate, with_cell(setting=stiffer), ((first, 1.0),)),
        "the shaker's gain": evaluation_key(candidate, with_cell(setting=louder), ((first, 1.0),)),
        "the controllers' tuning": evaluation_key(candidate, with_cell(setting=retuned), ((first, 1.0),)),
        "the motion": evaluation_key(candidate, cells, ((second, 1.0),)),
        "another motion too": evaluation_key(candidate, cells, ((first, 1.0), (second, 1.0))),
        "the scale": evaluation_key(candidate, cells, ((first, 1.5),)),
        "the level's factor": evaluation_key(candidate, with_cell(factor=2.0), ((first, 1.0),)),
        "the level's name": evaluation_key(candidate, with_cell(level="maximum"), ((first, 1.0),)),
        "another cell too": evaluation_key(candidate, (cell, dataclasses.replace(cell, factor=2.0)), ((first, 1.0),)),
    }
    assert key not in changed.values() and len(set(changed.values())) == len(changed), changed
    assert run_key(candidate, setting, ((first, 1.0),)) != run_key(candidate, setting, ((first, 1.0),), 2.0)


def _evaluation(status: str, value: float) -> Evaluation:
    reason = "" if status == "ok" else "InputError: refused"
    cells = {"design/nominal": {"rms_disp_top": [value]}} if status == "ok" else {}
    return Evaluation(status, reason, 0.5, cells, ["m1"])


def test_the_store_survives_a_reload_and_a_later_parts_row_wins(tmp_path):
    candidate = paper_candidate("passive")
    store = Store(tmp_path)
    store.add(row_of("a", "design", candidate, _evaluation("failed", 0.0)))
    store.add(row_of("b", "design", candidate, _evaluation("ok", 0.7)))
    store.flush()
    store.add(row_of("a", "design", candidate, _evaluation("ok", 0.9)))  # a failure retried
    store.flush()
    store.flush()  # nothing pending: no empty part
    assert [p.name for p in store.parts()] == ["part-00000.parquet", "part-00001.parquet"]
    assert not list((tmp_path / "evaluations").glob(".*"))  # no staging file left
    again = Store(tmp_path)
    assert set(again.rows) == {"a", "b"}
    stored = json.loads(again.get("a")["per_motion"])["cells"]
    assert again.get("a")["status"] == "ok" and stored["design/nominal"]["rms_disp_top"] == [0.9]
    assert again.get("b")["status"] == "ok" and json.loads(again.get("b")["candidate"]) == candidate
    assert again.get("c") is None


def test_an_unreadable_store_part_is_refused_naming_it(tmp_path):
    folder = tmp_path / "evaluations"
    folder.mkdir()
    (folder / "part-00000.parquet").write_text("not parquet")
    with pytest.raises(InputError, match="part-00000.parquet: unreadable"):
        Store(tmp_path)


# --- searches: resume, more generations, another building, fresh, no feasible design, failed candidates ----------


@dataclasses.dataclass
class Base:
    config: object
    out: Path
    run: object
    log: list


@pytest.fixture(scope="module")
def base(client, tmp_path_factory) -> Base:
    """The tiny search run once, uninterrupted."""
    folder = tmp_path_factory.mktemp("design_base")
    config = load_design(_write(folder, _text()))
    log: list[str] = []
    run = run_design(config, folder / "out", client=client, log=log.append, progress=None)
    return Base(config, folder / "out", run, log)


def _interrupted(after: str):
    """A log that stops the run (as Ctrl-C would) once it has said ``after``."""
    lines: list[str] = []

    def log(message):
        lines.append(message)
        if after in message:
            raise KeyboardInterrupt

    return log, lines


def _generation(lines, number: int) -> tuple[int, int]:
    """(run, from the store) of a generation's log line."""
    found = [re.search(rf"\] generation {number}/\d+: (\d+) run, (\d+) from the store", line) for line in lines]
    found = [m for m in found if m]
    assert len(found) == 1, lines
    return int(found[0][1]), int(found[0][2])


def _copy(base: Base, tmp_path: Path) -> Path:
    out = tmp_path / "out"
    shutil.copytree(base.out, out)
    return out


def _keys(out: Path) -> set[str]:
    return set(Store(out).rows)


def test_the_base_search_ran_and_wrote_its_files(base):
    run = base.run
    first, stored = _generation(base.log, 1)
    assert first == 4 and stored == 0
    assert run.evaluations_run == len(_keys(base.out))
    # the drums are buildable by construction: no candidate is refused for them
    search = pd.read_csv(base.out / "search.csv")
    failed = search[search["status"] != "ok"]
    assert run.failed == len(set(failed["key"]))
    assert not failed["reason"].astype(str).str.startswith("unbuildable").any()
    assert run.front_size >= 1 and run.chosen is not None and (base.out / "chosen.toml").is_file()
    pareto = pd.read_csv(base.out / "pareto.csv")
    assert len(pareto) == run.front_size and pareto["chosen"].sum() == 1
    design_rows = search[search["search"] == "design"]
    assert set(design_rows["generation"]) == {1, 2} and set(design_rows["seed"]) == {1}
    assert set(search[search["search"] == "baseline"]["controller"]) == {"tmd"}
    convergence = pd.read_csv(base.out / "convergence.csv")
    assert list(convergence[convergence["search"] == "design"]["generation"]) == [1, 2]
    assert not convergence["search_converged"].any()  # 2 generations: short of the stopping rule's 8
    assert (np.diff(convergence[convergence["search"] == "design"]["hypervolume"]) >= 0).all()
    facts = json.loads((base.out / "design_facts.json").read_text())
    assert facts["convergence"]["design"] == {"1": {"generations": 2, "converged": False}}
    assert facts["baseline"].startswith("best passive TMD") and facts["verdict"]["against"] == facts["baseline"]
    assert any("not converged: stopped at its cap of 2 generations" in line for line in base.log)


def test_an_interrupted_search_resumes_running_only_what_is_not_stored(base, client, tmp_path):
    out = tmp_path / "out"
    # The held-out answers (the front's, the comparators', the paper's choices) are the base run's, so that this
    # test pays for the search alone; the search's own answers are all asked afresh.
    held_out = Store(out)
    for row in Store(base.out).rows.values():
        if row["set"] == "held_out":
            held_out.add(row)
    held_out.flush()
    copied = len(held_out.rows)
    log, lines = _interrupted("generation 1/")
    with pytest.raises(KeyboardInterrupt):
        run_design(base.config, out, client=client, log=log, progress=None)
    stored = _keys(out)
    assert len(stored) - copied == _generation(lines, 1)[0] == 4 and not (out / "pareto.csv").exists()
    lines = []
    again = run_design(base.config, out, client=client, log=lines.append, progress=None)
    assert _generation(lines, 1) == (0, 4)
    assert again.evaluations_run == base.run.evaluations_run - len(stored)
    assert again.evaluations_stored == base.run.evaluations_stored + len(stored)
    assert len(_keys(out)) == len(stored) + again.evaluations_run  # every one it ran was new
    assert (out / "pareto.csv").read_bytes() == (base.out / "pareto.csv").read_bytes()
    assert (out / "chosen.toml").read_text() == (base.out / "chosen.toml").read_text()


def test_more_generations_continue_from_the_store(base, client, tmp_path):
    out = _copy(base, tmp_path)
    before = _keys(out)
    log, lines = _interrupted("generation 3/")  # the judging after it is the base run's, tested there
    with pytest.raises(KeyboardInterrupt):
        run_design(dataclasses.replace(base.config, generations=3), out, client=client, log=log, progress=None)
    for generation in (1, 2):
        assert _generation(lines, generation) == (0, sum(_generation(base.log, generation)))
    ran, stored = _generation(lines, 3)
    assert ran >= 1 and len(_keys(out)) == len(before) + ran


def test_another_building_reuses_nothing(base, client, tmp_path):
    out = _copy(base, tmp_path)
    config = load_design(_write(tmp_path, _text(building="zeta_1 = 0.03\n")))
    log, lines = _interrupted("generation 1/")
    with pytest.raises(KeyboardInterrupt):
        run_design(config, out, client=client, log=log, progress=None)
    assert _generation(lines, 1) == (4, 0)
    assert len(_keys(out)) == len(_keys(base.out)) + 4


def test_fresh_removes_only_the_files_of_a_design(base, client, tmp_path):
    out = _copy(base, tmp_path)
    (out / "notes.txt").write_text("mine")
    (out / "mine").mkdir()
    (out / "mine" / "pareto.csv").write_text("mine too")
    listed = sorted(p.name for p in out.iterdir() if p.name in OUTPUTS)
    assert {"pareto.csv", "chosen.toml", "search.csv", "verification", "evaluations"} <= set(listed)
    log, lines = _interrupted("generation 1/")
    with pytest.raises(KeyboardInterrupt):
        run_design(base.config, out, client=client, log=log, progress=None, fresh=True)
    assert any("--fresh: removed" in line and "pareto.csv" in line for line in lines), lines
    assert (out / "notes.txt").read_text() == "mine" and (out / "mine" / "pareto.csv").read_text() == "mine too"
    left = {p.name for p in out.iterdir()}
    assert left & set(OUTPUTS) <= {"design.toml", "evaluations", "motions"}, left  # made again before the stop
    assert _generation(lines, 1) == (4, 0) and len(_keys(out)) == 4


def test_a_search_with_no_feasible_design_finishes_and_says_so(base, client, tmp_path):
    out = _copy(base, tmp_path)
    assert (out / "chosen.toml").exists()
    config = load_design(_write(tmp_path, _text(constraints='"max:pendulum_angle_deg" = 0.0\n')))
    lines: list[str] = []
    run = run_design(config, out, client=client, log=lines.append, progress=None)
    assert run.front_size == 0 and run.chosen is None
    assert not (out / "chosen.toml").exists()  # the earlier run's choice is not left standing for this one
    pareto = pd.read_csv(out / "pareto.csv")
    assert pareto.empty and "key" in pareto.columns and "held_out p90:peak_drift" in pareto.columns
    assert not pd.read_csv(out / "search.csv")["feasible"].any()
    facts = json.loads((out / "design_facts.json").read_text())
    assert facts["front_size"] == 0 and "chosen" not in facts
    assert any("no feasible design" in line and "no chosen.toml" in line for line in lines), lines


def _finished(out: Path) -> dict[str, bytes]:
    """Every finished file of a design's folder (its stored runs and motions aside), by its path in it."""
    return {
        str(p.relative_to(out)): p.read_bytes()
        for p in sorted(out.rglob("*"))
        if p.is_file() and p.relative_to(out).parts[0] in design_run.FINISHED
    }


def test_a_run_stopped_while_writing_its_files_leaves_the_earlier_ones_whole(base, client, tmp_path, monkeypatch):
    out = _copy(base, tmp_path)
    (out / "report").mkdir()
    (out / "report" / "index.html").write_text("the earlier run's report")
    before = _finished(out)
    assert {"pareto.csv", "chosen.toml", "design.toml", "design_facts.json", "report/index.html"} <= set(before)
    # Nothing feasible: every file it writes differs from the earlier run's, and it writes no chosen.toml.
    path = _write(tmp_path, _text(constraints='"max:pendulum_angle_deg" = 0.0\n'), "none.toml")
    config = load_design(path)
    real, written = outputs.write_design_file, []

    def stopped_after_five(folder, name, frame):
        if len(written) == 5:
            raise KeyboardInterrupt
        written.append(name)
        return real(folder, name, frame)

    monkeypatch.setattr(outputs, "write_design_file", stopped_after_five)
    with pytest.raises(KeyboardInterrupt):
        run_design(config, out, client=client, log=lambda _: None, progress=None)
    assert len(written) == 5 and _finished(out) == before  # byte for byte, the report too
    assert not list(out.glob(".staging-*"))
    monkeypatch.undo()
    staged = {}

    def report(staging):  # as the command line's report is drawn: in the staging folder, before the swap
        (staging / "report").mkdir()
        (staging / "report" / "index.html").write_text("this run's report")
        staged.update(_finished(staging))

    run = run_design(config, out, client=client, log=lambda _: None, progress=None, finish=report)
    assert run.chosen is None and run.evaluations_run == 0  # every answer from the store
    after = _finished(out)
    assert after == staged  # replaced whole: the new run's files and nothing of the earlier run's beside them
    assert "chosen.toml" not in after and after["design.toml"] == path.read_bytes()
    assert json.loads(after["design_facts.json"])["front_size"] == 0
    assert not list(out.glob(".staging-*"))


def test_a_design_killed_while_it_swapped_its_files_in_is_put_back_by_the_next_run(base, client, tmp_path):
    out = _copy(base, tmp_path)
    before = _finished(out)
    killed = out / ".staging-killed"  # the earlier pareto.csv set aside, the new one not yet moved in
    killed.mkdir()
    (out / "pareto.csv").rename(killed / "previous-pareto.csv")
    log, lines = _interrupted("generation 1/")
    with pytest.raises(KeyboardInterrupt):
        run_design(base.config, out, client=client, log=log, progress=None)
    assert _finished(out) == before and not killed.exists()
    assert any(f"removed {killed}, left by an earlier design" in line for line in lines), lines


def _held_out_record(folder: Path, peak_g: float = 0.3) -> Path:
    """A [records] folder of one record file: a decaying 1 Hz wave (time [s], acceleration [g]), 15 s."""
    folder.mkdir(parents=True, exist_ok=True)
    rows = (
        (k * 0.01, peak_g * math.exp(-k * 0.01 / 10) * math.sin(2 * math.pi * (k * 0.01 + 0.25))) for k in range(1500)
    )
    path = folder / "wave.txt"
    path.write_text("".join(f"{t:.4f} {a:.6f}\n" for t, a in rows))
    return path


def test_a_held_out_record_changed_during_the_search_is_refused_naming_it(base, client, tmp_path):
    import hashlib

    out = _copy(base, tmp_path)
    record = _held_out_record(tmp_path / "records")
    checked = hashlib.sha256(record.read_bytes()).hexdigest()
    config = load_design(_write(tmp_path, _text(extra='[records]\nfolder = "records"\n')))
    assert dict(config.record_digests) == {"wave.txt": checked}
    lines = []

    def log(message):  # the file rewritten once the design search has its front, before the judging
        lines.append(message)
        if "] front:" in message:
            _held_out_record(tmp_path / "records", peak_g=0.31)

    with pytest.raises(evaluate.RecordChangedError) as caught:
        run_design(config, out, client=client, log=log, progress=None)
    now = hashlib.sha256(record.read_bytes()).hexdigest()
    message = str(caught.value)
    assert isinstance(caught.value, InputError) and str(record) in message and "during the search" in message
    assert checked in message and now in message and "put the checked file back" in message
    assert any("] front:" in line for line in lines) and not any("held-out front" in line for line in lines)
    assert _finished(out) == _finished(base.out)  # nothing judged on it, nothing written


def test_a_record_changed_before_the_run_or_on_a_worker_is_refused(base, tmp_path):
    record = _held_out_record(tmp_path / "records")
    config = load_design(_write(tmp_path, _text(extra='[records]\nfolder = "records"\n')))
    _held_out_record(tmp_path / "records", peak_g=0.31)  # between the design file's check and the run
    with pytest.raises(evaluate.RecordChangedError, match="wave.txt: this \\[records\\] file changed since"):
        motion_sets(config, tmp_path / "motions")
    (tmp_path / "records" / "more.txt").write_bytes(record.read_bytes())
    with pytest.raises(evaluate.RecordChangedError, match="more.txt added"):
        motion_sets(config, tmp_path / "motions")
    # On a worker, the file read for an evaluation: refused, not stored as a failed candidate.
    stale = evaluate.RecordMotion(record, dict(config.record_digests)["wave.txt"])
    with pytest.raises(evaluate.RecordChangedError, match="SHA-256"):
        evaluate.evaluate(paper_candidate("passive"), config.cells, ((stale, 1.0),))


# The hostile search: only the spring varies (the rest is the paper's device), so its candidates are new to the
# base run's store while the paper's choices and comparators are found there.
SPRING_ONLY = """\
[variables]
m_p = 1.75
l_p = 0.07
c_GB = 0.015
r_i = 0.015
w_i = 0.01
r_o = 0.02
w_o = 0.014
current_a = 1.8
[gears]
pairs = [[9, 41]]
"""


def _hostile(refused: set, diverging: set, fail_all: bool = False):
    """``evaluate.evaluate`` with some candidates made hostile: their spring negative (the parameter table refuses
    it) or their building's first storey damped far past what the integrator holds (the simulation diverges)."""
    real = evaluate.evaluate

    def hostile(candidate, cells, motions):
        if fail_all or candidate.get("k_t") in refused:
            candidate = {**candidate, "k_t": -candidate["k_t"]}
        elif candidate.get("k_t") in diverging:
            cells = tuple(
                dataclasses.replace(c, setting=dataclasses.replace(c.setting, damping=(1e6, *c.setting.damping[1:])))
                for c in cells
            )
        return real(candidate, cells, motions)

    return types.SimpleNamespace(evaluate=hostile, motion_record=evaluate.motion_record)


def test_failed_candidates_are_reported_and_the_search_still_finishes(base, client, tmp_path, monkeypatch):
    out = _copy(base, tmp_path)
    config = load_design(_write(tmp_path, _text(extra=SPRING_ONLY)))
    assert config.space.names == ("k_t",)
    first = [c["k_t"] for c in search.first_population(config)]
    assert len(first) == 4 and first[0] == paper_candidate()["k_t"]  # the paper's device, then random springs
    refused, diverging = first[1], first[2]
    monkeypatch.setattr(search, "evaluate", _hostile({refused}, {diverging}))
    run = run_design(config, out, client=client, log=lambda _: None, progress=None)
    asked = pd.read_csv(out / "search.csv")
    asked = asked[asked["search"] == "design"]
    assert set(asked["generation"]) == {1, 2}  # the search went on past its failures
    first_generation = asked[asked["generation"] == 1]

    def row(k_t):
        (index,) = np.flatnonzero(np.isclose(first_generation["k_t"], k_t, rtol=1e-12, atol=0))
        return first_generation.iloc[index]

    assert row(refused)["status"] == "failed" and not row(refused)["feasible"]
    assert "k_t = -" in row(refused)["reason"] and "out of range" in row(refused)["reason"]
    assert np.isnan(row(refused)["p50:rms_disp_top"])
    assert row(diverging)["status"] == "failed" and not row(diverging)["feasible"]
    assert "DivergedError" in row(diverging)["reason"] and "diverged" in row(diverging)["reason"]
    assert row(first[0])["status"] == row(first[3])["status"] == "ok"
    assert run.failed >= 2 and run.front_size >= 1 and (out / "chosen.toml").is_file()
    failed_keys = set(asked[asked["status"] == "failed"]["key"])
    assert not failed_keys & set(pd.read_csv(out / "pareto.csv")["key"])
    reasons = json.loads((out / "design_facts.json").read_text())["failure_reasons"]
    assert any("DivergedError" in r for r in reasons) and any("out of range" in r for r in reasons)


def test_a_search_none_of_whose_candidates_runs_is_refused(client, tmp_path, monkeypatch):
    config = load_design(_write(tmp_path, _text(extra=SPRING_ONLY)))
    monkeypatch.setattr(search, "evaluate", _hostile(set(), set(), fail_all=True))
    with pytest.raises(InputError, match=r"every one of the \d+ candidates asked failed") as caught:
        run_design(config, tmp_path / "out", client=client, log=lambda _: None, progress=None)
    assert str(config.path) in str(caught.value) and "out of range" in str(caught.value)
    assert not (tmp_path / "out" / "pareto.csv").exists()


def test_a_system_the_verification_cannot_run_is_recorded_and_the_outputs_still_written(
    base, client, tmp_path, monkeypatch
):
    out = _copy(base, tmp_path)
    shutil.rmtree(out / "verification")  # asked again; everything else is found in the store
    real = evaluate.verification_rows

    def diverging(system, setting, motions, factor):
        if system["controller"] != "no_tmd":
            setting = dataclasses.replace(setting, damping=(1e6, *setting.damping[1:]))
        return real(system, setting, motions, factor)

    monkeypatch.setattr(design_run, "evaluate", types.SimpleNamespace(verification_rows=diverging))
    lines = []
    run_design(base.config, out, client=client, log=lines.append, progress=None)
    facts = json.loads((out / "design_facts.json").read_text())
    failures = facts["verification_failures"]
    assert len(failures) == 5 and all("at 1 x the held-out motions" in f and "diverged" in f for f in failures)
    assert sum("verification failed:" in line for line in lines) == 5
    # the search's outputs are all there, and only the no-TMD building is in the curves and profiles
    assert (out / "pareto.csv").read_bytes() == (base.out / "pareto.csv").read_bytes()
    assert set(pd.read_parquet(out / "verification.parquet")["system"]) == {"no TMD"}
    from mrptmd.reports.design_report import build_design_report

    assert build_design_report(out).is_file()  # the report draws what there is


def test_a_planet_smaller_than_the_papers_sun_is_not_buildable():
    assert (9, 11) not in allowed_gears((9, 9), (11, 11), 1) and (16, 34) in allowed_gears((16, 16), (34, 34), 1)


def test_the_law_of_a_resonance_that_falls_back_with_current_follows_its_rising_envelope():
    """A slice whose resonance dips at a middle current (as some stiff designs' do at small amplitude) used to stop
    the law's fit (the inverse needs a rising f); its inverse now skips the dip."""
    import pandas as pd

    from mrptmd.validation.device import current_law

    currents = [0.0, 0.5, 1.0, 1.8, 3.0]
    rows = []
    for amplitude, resonances in ((2.0, [2.0, 2.6, 2.4, 2.5, 3.3]), (10.0, [1.8, 2.2, 2.6, 3.0, 3.4])):
        rows += [
            {"current_A": c, "amplitude_mm": amplitude, "definition": "absolute", "resonance_hz": f}
            for c, f in zip(currents, resonances, strict=True)
        ]
    law = current_law.fit(pd.DataFrame(rows))
    frequencies = np.linspace(1.8, 3.4, 60)
    for amplitude in (2.0, 10.0):
        values = law.current(frequencies, amplitude)
        assert np.all(np.diff(values) >= -1e-9) and values[0] == 0.0 and values[-1] == 3.0


def test_a_pendulum_past_horizontal_is_a_failed_evaluation(monkeypatch):
    from mrptmd.validation.design import evaluate, space

    quantities = {q: 0.5 for q in evaluate.metrics.QUANTITIES} | {"pendulum_angle_deg": 120.0}
    monkeypatch.setattr(evaluate, "simulate", lambda *args, **kwargs: None)
    monkeypatch.setattr(evaluate, "motion_quantities", lambda *args, **kwargs: quantities)

    class Motion:
        name = "m.txt"

    setting = evaluate.Setting((1.0,) * 5, (0.0,) * 5, 5.0, 0.18)
    cells = (evaluate.Cell("nominal", "design", setting, 1.0),)
    result = evaluate.evaluate(space.paper_candidate("passive"), cells, ((Motion(), 1.0),))
    assert result.status == "failed" and "swung to 120 deg, past the 90 deg" in result.reason


def test_every_choice_of_the_gear_and_the_controller_is_drawn_alike(full_space):
    """The first population's random part draws each gear pair and each controller equally often (the end ones
    too): the gear an integer over the pairs' indices, the controller a categorical choice."""
    points = _points(full_space, 30000, seed=3)
    controllers = pd.Series([p["controller"] for p in points]).value_counts()
    assert set(controllers.index) == set(full_space.controllers)
    assert controllers.max() - controllers.min() <= 0.05 * controllers.mean()
    gears = pd.Series([int(p["gear"]) for p in points]).value_counts()
    assert set(gears.index) == set(range(len(full_space.gears)))
    from scipy.stats import chisquare

    assert chisquare(gears.to_numpy()).pvalue > 1e-3  # one uniform draw over the pairs (end ones included)


def test_the_controller_is_crossed_as_a_choice_and_the_gear_as_an_integer(full_space):
    variables = full_space.variables()
    from pymoo.core.variable import Choice, Integer, Real

    assert isinstance(variables["controller"], Choice) and isinstance(variables["gear"], Integer)
    assert variables["gear"].bounds == (0, len(full_space.gears) - 1)
    assert all(isinstance(v, Real) for n, v in variables.items() if n not in ("gear", "controller"))


def test_a_motion_file_of_another_seed_is_never_read_for_this_one(tmp_path):
    """Two families of one site and index share a file name; each motion is made afresh, not read from the file."""
    from mrptmd.validation.building.synthetic_motions import SITES, family
    from mrptmd.validation.design import evaluate

    first = family(tmp_path, SITES["firm"], 1, 100)[0]
    second = family(tmp_path, SITES["firm"], 1, 200)[0]
    assert first.path == second.path and first.sha256 != second.sha256
    a = evaluate.motion_record(first).acceleration_g.copy()
    b = evaluate.motion_record(second).acceleration_g
    assert not np.array_equal(a, b)


def test_workers_with_a_scheduler_is_refused(tmp_path, capsys):
    path = _write(tmp_path, _text())
    assert main(["design", "--config", str(path), "--workers", "2", "--scheduler", "tcp://127.0.0.1:1"]) == 2
    assert "--workers 2 with --scheduler" in capsys.readouterr().err


def test_a_device_whose_resonance_no_current_moves_has_no_law_and_says_so():
    from mrptmd.validation.device import current_law

    currents = [0.0, 0.5, 1.0, 1.8, 3.0]
    rows = [
        {"current_A": c, "amplitude_mm": a, "definition": "absolute", "resonance_hz": f}
        for a, resonances in ((0.5, [6.46] * 5), (10.0, [1.8, 2.2, 2.6, 3.0, 3.4]))
        for c, f in zip(currents, resonances, strict=True)
    ]
    with pytest.raises(InputError, match=r"no current law: at 0.5 mm the device's resonance does not rise"):
        current_law.fit(pd.DataFrame(rows))
