"""The declared config fields: each kind refuses what it cannot stand for in the same words, names every refused
entry of a list, keeps a long list's refusal to a line, and gives what it accepts the type the program uses."""

from __future__ import annotations

import pytest

from mrptmd.validation.fields import (
    check_table,
    choice,
    choices,
    field,
    field_problem,
    flag,
    numbers,
    shown,
    table,
    text,
)

ROWS = (
    field("population", 2, 1000, "", "individuals", "ours", default=24, lower_open=False, integer=True),
    field("tolerance", 0.0, 1.0, "", "a share", "ours", default=0.002, upper_open=True),
    numbers("scales", 0.0, 20.0, "", "factors", "ours", default=[1.0], most=4),
    numbers("loose", 0.0, 20.0, "", "factors", "ours", default=[1.0], distinct=False),
    flag("search", "search it", "ours", default=True),
    choice("set", ("design", "held_out"), "its set", "ours", default="held_out"),
    choices("controllers", ("passive", "stft"), "searched", "ours", default=["passive"]),
    choices("specs", None, "specs", "ours", default=["a:b"], check=lambda s: None if ":" in s else "has no ':'"),
    text("name", "a name", "ours", forbidden="/"),
    table("device", "its device", "ours"),
)
BY_NAME = {row["name"]: row for row in ROWS}


@pytest.mark.parametrize(
    ("key", "value", "words"),
    [
        ("population", 1, "population = 1: out of range; allowed an integer in [2, 1000] (individuals)"),
        ("population", 2.5, "population = 2.5: not a whole number; allowed an integer in [2, 1000]"),
        ("population", True, "population = true: not a number"),
        ("tolerance", 1.0, "tolerance = 1.0: out of range; allowed (0, 1) (a share)"),
        ("scales", [], "scales = []: not a non-empty list"),
        ("scales", [1, 1.0], "scales = [1, 1.0]: 1.0 given twice"),
        (
            "scales",
            [0.0, 30.0, "x"],
            "scales = [0.0, 30.0, 'x']: 0.0 out of range; 30.0 out of range; 'x' not a number",
        ),
        (
            "scales",
            [1, 2, 3, 4, 5],
            "5 entries, more than 4; allowed a non-empty list of numbers in (0, 20], none twice",
        ),
        ("search", "yes", "search = 'yes': not true or false; allowed true or false"),
        ("set", "train", "set = 'train': not a choice; allowed one of 'design', 'held_out'"),
        ("controllers", ["stft", "stft"], "controllers = ['stft', 'stft']: 'stft' given twice"),
        ("controllers", ["pasive", 3], "controllers = ['pasive', 3]: 'pasive' not a choice; 3 not a string"),
        ("specs", ["ab"], "specs = ['ab']: 'ab' has no ':'; allowed a non-empty list of strings, none twice"),
        ("name", "a/b", "name = 'a/b': holds a character not allowed; allowed a non-empty string without '/'"),
        ("name", " ", "name = ' ': not a non-empty string"),
        ("device", 3, "device = 3: not a table; allowed a table"),
    ],
)
def test_each_kind_refuses_in_the_same_words(key, value, words):
    problem = field_problem("F: [t]", key, value, BY_NAME[key])
    assert problem is not None and words in problem, problem


def test_a_table_gives_every_problem_at_once_and_its_defaults_for_the_rest():
    problems = []
    values = check_table("F: [t]", {"population": 1, "set": "x", "scales": [2, 3], "colour": 1}, ROWS, problems)
    assert [p.split(":")[1].strip().split(" = ")[0] for p in problems] == ["[t] colour", "[t] population", "[t] set"]
    assert values == {"scales": [2.0, 3.0]}
    filled = check_table("F: [t]", {"population": 1, "loose": [1, 1]}, ROWS, [], defaults=True)
    assert filled["population"] == 24 and isinstance(filled["population"], int)  # refused: its default stands in
    assert filled["loose"] == [1.0, 1.0]  # the table checks repeats itself
    assert filled["search"] is True and filled["set"] == "held_out" and "name" not in filled


def test_a_long_list_is_shown_by_its_ends_and_length():
    assert shown(list(range(5000))) == "[0, 1, 2, ..., 4999] (5,000 entries)"
    assert shown([1, 2]) == "[1, 2]" and shown((1,)) == "(1,)"
    assert len(field_problem("F:", "scales", [-1.0] * 100_000, BY_NAME["scales"])) < 300
