"""Hostile inputs of the design config's levels, scenarios, stopping rule, baseline, site variants and records: each
refused by ``mrptmd design`` with exit 2, one line per problem naming the key and what is allowed, before any
motion is made or any candidate run; none a traceback, an internal error or a meaningless setting let through.

Tests of the rest of the config (population, objectives, building, gears, variables) are tests/test_design.py's
BAD_CONFIGS.
"""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import pytest

from mrptmd.cli import main
from mrptmd.validation.building.records import MAX_ABS_ACCELERATION_G, MIN_MOTION_G
from mrptmd.validation.design import run as design_run
from mrptmd.validation.design.config import DesignConfigError, load_design

DESIGN = """\
controllers = ["passive"]
objectives = ["p50:rms_disp_top", "p90:peak_drift"]
population = 2
generations = 1
seed = 1
fragility_scales = [1.0]
detuning = [1.0]
"""
MOTIONS = 'site = "firm"\ndesign = 1\nheld_out = 1\nseed = 100\n'
CALIBRATED = {"f_1_hz": 3.27, "zeta_1": 0.0062, "first_storey_ratio": 2.56}
SCENARIO = "[[scenarios]]\n"
FACTS = SCENARIO + 'name = "calibrated"\nfacts = "facts.json"\n'


def _text(design="", building="", baseline="search = false\n", motions=MOTIONS, extra="", base=DESIGN) -> str:
    text = f'[design]\n{base}{design}\n[constraints]\n"max:pendulum_angle_deg" = 60.0\n\n'
    text += f"[baseline]\n{baseline}\n[building]\n{building}\n[[motions]]\n{motions}\n"
    return text + extra


def _generations(n: int, design: str = "", **kwargs) -> str:
    return _text(design, base=DESIGN.replace("generations = 1", f"generations = {n}"), **kwargs)


def _facts(content):
    def write(folder: Path):
        text = content if isinstance(content, str) else json.dumps(content)  # json writes NaN and Infinity
        (folder / "facts.json").write_text(text)

    return write


def _calibrated(**values):
    return _facts({"calibrated_building": {**CALIBRATED, **values}})


def _record(path: Path, peak_g: float, dt: float = 0.01, samples: int = 1500) -> None:
    """A decaying 1 Hz wave of the given peak, in the two-column format (time [s], acceleration [g])."""
    rows = ((k * dt, peak_g * math.exp(-k * dt / 10) * math.sin(2 * math.pi * (k * dt + 0.25))) for k in range(samples))
    path.write_text("".join(f"{t:.4f} {a:.6f}\n" for t, a in rows))


def _records(*files):
    """A folder ``records`` of record files, each (name, peak [g], dt [s]) or (name, text)."""

    def write(folder: Path):
        records = folder / "records"
        records.mkdir()
        for name, *what in files:
            if isinstance(what[0], str):
                (records / name).write_text(what[0])
            else:
                _record(records / name, *what)

    return write


RECORDS = '[records]\nfolder = "records"\n'
# The records' limits (records.py) as a motion at a level or fragility scale meets them.
LARGEST_LEVEL = MAX_ABS_ACCELERATION_G / 0.6
SMALLEST_LEVEL = MIN_MOTION_G / 0.32

# (name, the file's text, what the folder holds beside it, what the message must say: the key and what is allowed)
HOSTILE = [
    # [design]: the stopping rule, the detuning ratios, the seeds
    (
        "tolerance 1 (the hypervolume's growth is never more than all of it)",
        _text("tolerance = 1\n"),
        None,
        ["[design] tolerance = 1:", "allowed (0, 1)", "never more than all of it"],
    ),
    (
        "an equivalence margin of nothing (no difference could ever be shown too small to matter)",
        _text("equivalence_margin = 0\n"),
        None,
        ["[design] equivalence_margin = 0:", "allowed (0, 100] (percentage points of a reduction"],
    ),
    (
        "patience past the generations",
        _generations(4, "patience = 10\n"),
        None,
        ["[design] patience = 10 with generations = 4:", "needs 11 generations", "patience up to 3"],
    ),
    (
        "patience equal to the generations",
        _generations(4, "patience = 4\nmin_generations = 2\n"),
        None,
        ["[design] patience = 4, min_generations = 2 with generations = 4:", "needs 5 generations"],
    ),
    (
        "min_generations past the generations",
        _generations(4, "min_generations = 20\npatience = 1\n"),
        None,
        ["[design] patience = 1, min_generations = 20 with generations = 4:", "allowed min_generations up to 4"],
    ),
    (
        "a tolerance whose default min_generations the generations never reach",
        _generations(4, "tolerance = 0.01\n"),
        None,
        ["[design] tolerance = 0.01 with generations = 4:", "needs 8 generations (min_generations 8"],
    ),
    (
        "a stopping rule with one generation",
        _text("patience = 1\nmin_generations = 1\n"),
        None,
        ["with generations = 1:", "one generation has no stopping rule"],
    ),
    (
        "min_generations past the baseline's generations",
        _generations(12, "min_generations = 10\npatience = 2\n", baseline="search = true\ngenerations = 3\n"),
        None,
        ["[design] patience = 2, min_generations = 10 with [baseline] generations = 3:", "could never hold"],
    ),
    (
        "detuning ratio twice",
        _text(base=DESIGN.replace("detuning = [1.0]", "detuning = [1.0, 1.0]")),
        None,
        ["[design] detuning = [1.0, 1.0]:", "1.0 given twice"],
    ),
    (
        "detuning past the first modes allowed",
        _text(base=DESIGN.replace("detuning = [1.0]", "detuning = [1.0, 5.0]"), building="f_1_hz = 45.0\n"),
        None,
        ["[design] detuning 5: a first mode of 225 Hz;", "allowed (0, 50] Hz", "ratios up to 1.11 here"],
    ),
    (
        "detuning past a coarse record's Nyquist frequency",
        _text(base=DESIGN.replace("detuning = [1.0]", "detuning = [5.0]"), extra=RECORDS),
        _records(("coarse.txt", 0.2, 0.1, 300)),
        ["[design] detuning 5: a first mode of", "Nyquist frequency 20 Hz of coarse.txt", "ratios below 4.7"],
    ),
    (
        "seeds past the most a file may run",
        _text(base=DESIGN.replace("seed = 1", f"seeds = {list(range(5000))}")),
        None,
        ["(5,000 entries): 5,000 entries, more than 100", "at most 100"],
    ),
    # [levels]
    ("level name empty", _text(extra='[levels]\n"" = 1.0\n'), None, ["[levels] '' = 1.0:", "a name without '/'"]),
    ("level name with '/'", _text(extra='[levels]\n"a/b" = 1.0\n'), None, ["[levels] 'a/b' = 1.0:", "without '/'"]),
    (
        "level weights with the worst level",
        _text('level_aggregate = "worst"\n', extra="[levels]\na = { factor = 1.0, weight = 0.7 }\nb = 2.0\n"),
        None,
        ["[levels] a weight = 0.7 with [design] level_aggregate = 'worst':", "takes no weights"],
    ),
    (
        "level too small to be a motion",
        _text(extra="[levels]\nsmall = 1e-9\n"),
        None,
        ["[levels] small = 1e-09: the firm motions (0.32 g)", "no motion", f"allowed above {SMALLEST_LEVEL:.3g}"],
    ),
    (
        "level past the records' limit on a scaled family",
        _text(motions=MOTIONS + "scale = 5.0\n", extra="[levels]\nmaximum = 20.0\n"),
        None,
        ["[levels] maximum = 20: the firm motions (0.32 g x scale 5) x 20 = 32 g", "allowed up to 6.25 here"],
    ),
    (
        "level past the records' limit on a record",
        _text(extra="[levels]\nmaximum = 17.0\n" + RECORDS),
        _records(("strong.txt", 0.6)),
        ["[levels] maximum = 17: strong.txt (0.6 g) x 17 = 10.2 g, past", f"allowed up to {LARGEST_LEVEL:.3g} here"],
    ),
    (
        "fragility scale past the records' limit on a held-out record",
        _text(base=DESIGN.replace("fragility_scales = [1.0]", "fragility_scales = [1.0, 20.0]"), extra=RECORDS),
        _records(("strong.txt", 0.6)),
        ["[design] fragility_scales 20: strong.txt (0.6 g) x 20 = 12 g", "past the 10 g a record may hold"],
    ),
    (
        "level past the records' limit through the shaker's gain",
        _text(building="amplitude_factor = 40.0\n"),
        None,
        ["[levels] design = 1: the firm motions (0.32 g x amplitude_factor 40) x 1 = 12.8 g"],
    ),
    # [[scenarios]]
    (
        "scenario the nominal building itself",
        _text(extra=SCENARIO + 'name = "same"\nf_1_factor = 1.0\n'),
        None,
        ["[[scenarios]] #1 name = 'same': the same building as 'nominal'"],
    ),
    (
        "scenario identified as the nominal building",
        _text(building="f_1_hz = 4.0\n", extra=SCENARIO + 'name = "same"\nf_1_hz = 4.0\n'),
        None,
        ["[[scenarios]] #1 name = 'same': the same building as 'nominal'"],
    ),
    (
        "two scenarios of one building",
        _text(extra=SCENARIO + 'name = "a"\nf_1_factor = 0.9\n' + SCENARIO + 'name = "b"\nf_1_factor = 0.9\n'),
        None,
        ["[[scenarios]] #2 name = 'b': the same building as 'a'"],
    ),
    (
        "scenario damped past the building's range",
        _text(extra=SCENARIO + 'name = "x"\nzeta_factor = 100.0\n'),
        None,
        ["[[scenarios]] #1 zeta_factor = 100.0: the first mode's damping ratio 0.02 x 100 = 2", "up to 49.5"],
    ),
    (
        "scenario stiffened past the first modes allowed",
        _text(building="f_1_hz = 45.0\n", extra=SCENARIO + 'name = "x"\nf_1_factor = 5.0\n'),
        None,
        ["[[scenarios]] x: a first mode of 225 Hz;", "allowed (0, 50] Hz"],
    ),
    (
        "scenario with a bad first storey beside a good mode",
        _text(extra=SCENARIO + 'name = "x"\nf_1_hz = 4.0\nzeta_1 = 0.02\nfirst_storey_ratio = -1.0\n'),
        None,
        ["[[scenarios]] #1 first_storey_ratio = -1.0:", "allowed (0, 100]"],
    ),
    ("facts a folder", _text(extra=FACTS), lambda d: (d / "facts.json").mkdir(), ["facts.json is a folder"]),
    ("facts not JSON", _text(extra=FACTS), _facts("f_1_hz = 3\n"), ["facts.json is not JSON (Expecting value"]),
    ("facts a JSON list", _text(extra=FACTS), _facts([1, 2]), ["holds no calibrated_building table"]),
    ("facts without the building", _text(extra=FACTS), _facts({"records": []}), ["no calibrated_building table"]),
    (
        "facts with a NaN first mode",
        _text(extra=FACTS),
        _calibrated(f_1_hz=float("nan")),
        ["[[scenarios]] #1 facts = 'facts.json': calibrated_building f_1_hz = nan", "allowed (0, 50]"],
    ),
    (
        "facts with an infinite damping ratio",
        _text(extra=FACTS),
        _calibrated(zeta_1=float("inf")),
        ["calibrated_building zeta_1 = inf", "allowed (0, 0.99]"],
    ),
    ("facts with true for a mode", _text(extra=FACTS), _calibrated(f_1_hz=True), ["calibrated_building f_1_hz = true"]),
    ("facts with a text mode", _text(extra=FACTS), _calibrated(f_1_hz="3.27"), ["calibrated_building f_1_hz = '3.27'"]),
    ("facts with a negative mode", _text(extra=FACTS), _calibrated(f_1_hz=-3.0), ["f_1_hz = -3.0", "(0, 50]"]),
    # [baseline]
    (
        "baseline population without its search",
        _text(baseline="search = false\npopulation = 50\n"),
        None,
        ["[baseline] population with search = false:", "give search = true, or leave them out"],
    ),
    # [[motions]] and [records]
    (
        "site variant of the site's own frequency",
        _text(motions=MOTIONS + "site_frequency_hz = 2.0\n"),
        None,
        ["[[motions]] #1 site_frequency_hz = 2.0: the firm site's own"],
    ),
    (
        "a site variant's held-out seeds among another family's design seeds",
        _text(
            motions=MOTIONS
            + "\n[[motions]]\n"
            + MOTIONS.replace("design = 1", "design = 0")
            + "site_frequency_hz = 3.0\n"
        ),
        None,
        ["[[motions]] #2 seed = 100: its held-out seeds 100-100 meet #1's design seeds 100-100", "seeds apart"],
    ),
    ("motions of a text count", _text(motions=MOTIONS.replace("design = 1", 'design = "8"')), None, ["design = '8':"]),
    ("site a list", _text(motions=MOTIONS.replace('"firm"', '["firm"]')), None, ["site = ['firm']:", "'soft', 'firm'"]),
    (
        "records folder with one damaged file",
        _text(extra=RECORDS),
        _records(("good.txt", 0.3), ("damaged.txt", "0.0 0.1\n0.01 abc\n0.02 0.3\n")),
        ["[records] folder", "damaged.txt"],
    ),
    (
        "records set unknown beside a folder",
        _text(extra=RECORDS + 'set = "train"\n'),
        _records(("good.txt", 0.3)),
        ["[records] set = 'train':", "one of 'design', 'held_out'"],
    ),
    # [variables]: a drum searched over one point
    (
        "inner drum held to one radius by the outer one",
        _text(extra="[variables]\nr_i = [0.011, 0.0175]\nr_o = 0.015\n"),
        None,
        ["[variables] r_i = [0.011, 0.0175], r_o = 0.015:", "leaves r_i only 0.011 m to search; fix r_i = 0.011"],
    ),
    # [design] objectives of another type
    (
        "objectives not text",
        _text(base=DESIGN.replace('["p50:rms_disp_top", "p90:peak_drift"]', '[1, ["p50:rms_disp_top"]]')),
        None,
        ["[design] objectives = [1, ['p50:rms_disp_top']]: 1 not a string", "such as 'p50:rms_disp_top'"],
    ),
]


@pytest.fixture
def no_search(monkeypatch):
    """A config let through fails the test at once instead of running a search."""

    def accepted(config, *args, **kwargs):
        raise AssertionError(f"{config.path} was accepted")

    monkeypatch.setattr(design_run, "run_design", accepted)


@pytest.mark.parametrize(("text", "setup", "expected"), [c[1:] for c in HOSTILE], ids=[c[0] for c in HOSTILE])
def test_a_hostile_config_is_refused_naming_the_key_and_what_is_allowed(
    tmp_path, capsys, no_search, text, setup, expected
):
    if setup is not None:
        setup(tmp_path)
    path = tmp_path / "design.toml"
    path.write_text(text)
    out = tmp_path / "out"
    code = main(["design", "--config", str(path), "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2, err
    assert "Traceback" not in err and "internal error" not in err, err
    problems = err.strip().splitlines()[1:]
    assert problems and all(p.strip().startswith(str(path)) for p in problems), err  # one line per problem
    for part in expected:
        assert part in err, f"{part!r} not in:\n{err}"
    assert not out.exists() and not (tmp_path / "motions").exists()  # refused before any motion is made


def test_the_stopping_rule_may_hold_in_the_longest_run_the_file_or_the_command_line_gives(tmp_path, capsys, no_search):
    path = tmp_path / "design.toml"
    path.write_text(_generations(4, "patience = 5\nmin_generations = 10\n"))
    assert main(["design", "--config", str(path), "--out", str(tmp_path / "out"), "--generations", "6"]) == 2
    err = capsys.readouterr().err
    assert "min_generations = 10 with --generations 6: the stopping rule needs 10 generations" in err, err
    assert load_design(path, generations=10).generations == 10  # the command line's cap reaches it
    path.write_text(_generations(40, "patience = 5\nmin_generations = 10\n"))
    assert load_design(path, generations=3).generations == 3  # a look before the file's 40, resumed later


def test_every_new_problem_of_a_file_is_reported_at_once(tmp_path):
    _records(("damaged.txt", "0.0 0.1\n0.01 abc\n"), ("strong.txt", 0.6))(tmp_path)
    text = _text(
        "patience = 10\n",
        base=DESIGN.replace("generations = 1", "generations = 4").replace("[1.0]\n", "[1.0, 1.0]\n"),
        extra='[levels]\n"a/b" = 1.0\nmaximum = 17.0\n' + SCENARIO + 'name = "same"\nf_1_factor = 1.0\n' + RECORDS,
    )
    path = tmp_path / "design.toml"
    path.write_text(text)
    with pytest.raises(DesignConfigError) as caught:
        load_design(path)
    problems = caught.value.problems
    for part in (
        "detuning = [1.0, 1.0]",
        "fragility_scales = [1.0, 1.0]",
        "patience = 10",
        "'a/b'",
        "maximum = 17",
        "name = 'same'",
        "damaged.txt",
    ):
        assert sum(part in p for p in problems) == 1, (part, problems)
    assert len(problems) == 7, problems


def test_the_limits_let_through_what_is_inside_them(tmp_path):
    """Beside each refusal, the setting just inside its limit loads."""
    _records(("strong.txt", 0.6), ("coarse.txt", 0.2, 0.1, 300))(tmp_path)
    _calibrated()(tmp_path)
    base = DESIGN.replace("generations = 1", "generations = 11").replace(
        "detuning = [1.0]", "detuning = [0.8, 1.0, 4.5]"
    )
    text = _text(
        "tolerance = 0.999\npatience = 10\nmin_generations = 11\nequivalence_margin = 100\n",
        base=base,
        baseline="search = true\ngenerations = 11\n",
        # Just inside the limits of the smallest record (coarse.txt, 0.2 g) and the largest (strong.txt, 0.6 g).
        extra=f"[levels]\nsmall = {MIN_MOTION_G / 0.2 * 1.01}\nmaximum = {LARGEST_LEVEL * 0.99}\n"
        + SCENARIO
        + 'name = "softer"\nf_1_factor = 0.9\nzeta_factor = 49.0\n'
        + FACTS
        + RECORDS,
    )
    path = tmp_path / "design.toml"
    path.write_text(text)
    config = load_design(path)
    assert [s.name for s in config.scenarios] == ["nominal", "softer", "calibrated"]
    assert config.scenarios[2].setting.first_mode_hz == pytest.approx(CALIBRATED["f_1_hz"], rel=1e-9)
    assert config.equivalence_margin == 100.0
    assert config.tolerance == 0.999 and config.detuning == (0.8, 1.0, 4.5) and len(config.levels) == 2


@pytest.mark.parametrize("name", ["design.toml", "design_soft.toml", "design_firm.toml"])
def test_the_examples_load(tmp_path, name):
    """The shipped examples pass every check (design_firm.toml's calibrated building from a facts file beside it)."""
    examples = Path(__file__).resolve().parents[2] / "examples"
    folder = tmp_path / "examples"
    folder.mkdir()
    shutil.copyfile(examples / name, folder / name)
    (tmp_path / "build" / "results").mkdir(parents=True)
    _facts({"calibrated_building": CALIBRATED})(tmp_path / "build" / "results")
    (tmp_path / "build" / "results" / "facts.json").rename(tmp_path / "build" / "results" / "seismic_facts.json")
    assert load_design(folder / name).population > 0


BUILDING_VALUES = [
    ("zeta_1", 0.995),
    ("zeta_1", 0.0),
    ("zeta_1", "a"),
    ("f_1_hz", 50.5),
    ("f_1_hz", -1.0),
    ("first_storey_ratio", 101.0),
]


@pytest.mark.parametrize(("key", "value"), BUILDING_VALUES)
def test_a_design_and_a_study_refuse_a_building_value_alike(tmp_path, key, value):
    """The identified building's fields are declared once: a design's [building], its [[scenarios]] and a study's
    [building] refuse the same value with the same words (the damping ratio's range had drifted apart)."""
    from mrptmd.validation.ensemble.config import StudyConfigError, load_study

    line = f"{key} = {json.dumps(value)}\n"  # TOML's string and numbers as JSON writes them
    files = {
        "d.toml": (_text(building=line), load_design, DesignConfigError),
        "c.toml": (_text(extra=f'{SCENARIO}name = "x"\n{line}'), load_design, DesignConfigError),
        "s.toml": (f'[building]\n{line}[[families]]\nsite = "firm"\n', load_study, StudyConfigError),
    }
    messages = []
    for name, (text, load, error) in files.items():
        path = tmp_path / name
        path.write_text(text)
        with pytest.raises(error) as refused:
            load(path)
        problem = next(p for p in refused.value.problems if f" {key} = " in p)
        messages.append(problem.split(f" {key} = ", 1)[1])
    assert messages[0] == messages[1] == messages[2], messages
    assert "allowed (0, 0.99]" in messages[0] if key == "zeta_1" else "allowed (0, " in messages[0]
