"""Every number in the report's prose comes from a result file: a changed parameter leaves no stale sentence.

The device study runs twice on small grids, at the nominal parameters and with a shorter pendulum (l_p = 50 mm
instead of 70 mm), which moves every resonance, the free and the stuck pendulum's alike. (Before the fix the
sensitivity stage refused that run: its variants were built from the default parameters, not the run's.) The
seismic, controller and model-form studies run on the device as published whatever ``--set`` says (the CLI
passes the overrides to the device study only), so one seismic run, when the records are there, serves both
reports. The report is assembled as a document only: its figures are drawn when it is written, so none is here.
"""

from __future__ import annotations

import ast
import json
import re
import shutil
from pathlib import Path

import pandas as pd
import pytest

from mrptmd.reports.build import report_document

SEISMIC_HEADING = "Scale-building seismic study"
NUMBER = r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?"
HZ = re.compile(rf"({NUMBER})(?:-({NUMBER}))?\s*Hz")


@pytest.fixture(scope="module")
def reports(prose_runs):
    """(nominal document, changed document, nominal results folder), from the session's background runs
    (the quick device study, nominal and with l_p = 50 mm; with the records, one small seismic study)."""
    folders = {}
    for name in ("nominal", "changed", "seismic"):
        if name in prose_runs:
            code, output = prose_runs[name].result(timeout=300)
            assert code == 0, output[-3000:]
            folders[name] = prose_runs[name].out
    if "seismic" in folders:  # the seismic studies run on the published device whatever --set says: one serves both
        for path in folders["seismic"].iterdir():
            for name in ("nominal", "changed"):
                shutil.copy(path, folders[name] / path.name)
    nominal, changed = (report_document(folders[n], folders[n].parent / "report") for n in ("nominal", "changed"))
    return nominal, changed, folders["nominal"]


def _sentences(text: str) -> list[str]:
    return [s for s in re.split(r"(?<!Eq)(?<!al)(?<=[.;])\s+", text) if s]


def _fixed_values(results: Path) -> list[float]:
    """Numbers the change cannot move: the paper's values (checks.csv) and Eq. 24's range and passive-on frequency."""
    facts = json.loads((results / "facts.json").read_text())
    values = pd.read_csv(results / "checks.csv")["published"].tolist()
    return values + list(facts["eq24_range_hz"]) + [facts["passive_on"]["eq24_frequency_hz"]]


def _is_fixed(text: str, fixed: list[float]) -> bool:
    decimals = len(text.split(".")[1]) if "." in text else 0
    return any(round(value, decimals) == float(text) for value in fixed)


def _states_a_result(sentence: str, fixed: list[float]) -> bool:
    """A frequency in it that is not the paper's: a result, which the change should move."""
    return any(not _is_fixed(v, fixed) for match in HZ.findall(sentence) for v in match if v)


def _split(doc) -> tuple[list[tuple[str, str]], list[str]]:
    """(the device sections' prose items, the building sections' sentences that quote the device's stick mode)."""
    prose = doc.prose()
    ends = [k for k, (kind, text) in enumerate(prose) if kind == "heading" and text.startswith(SEISMIC_HEADING)]
    end = ends[0] if ends else len(prose)
    quoting = [s for _, text in prose[end:] for s in _sentences(text) if "stick mode" in s]
    return prose[:end], quoting


def stale_sentences(nominal, changed, fixed: list[float]) -> list[str]:
    """Sentences of the device sections that state a result frequency and read the same after the change (each
    against the sentences of the same item in the other report), and the building sections' sentences quoting
    the device's stick mode that did not move."""
    (before, quoting_before), (after, quoting_after) = _split(nominal), _split(changed)
    assert [k for k, _ in before] == [k for k, _ in after], "the two reports should have the same structure"
    stale = []
    for (_, a), (_, b) in zip(before, after, strict=True):
        kept = set(_sentences(b))
        stale += [s for s in _sentences(a) if s in kept and _states_a_result(s, fixed)]
    return stale + [s for s in quoting_before if s in quoting_after]


def test_no_sentence_keeps_a_frequency_the_change_moved(reports):
    nominal, changed, results = reports
    stale = stale_sentences(nominal, changed, _fixed_values(results))
    assert not stale, "sentences that did not follow l_p = 50 mm (from 70 mm):\n" + "\n".join(stale)


def test_the_change_reaches_the_resonance_sentences(reports):
    """The test above can only pass for the right reason if the sentences about resonances do change."""
    nominal, changed, _ = reports
    moved = [a for (_, a), (_, b) in zip(nominal.prose(), changed.prose(), strict=False) if a != b and "Hz" in a]
    assert any("3 A resonance" in text for text in moved)
    assert any("stick mode" in text for text in moved)


def test_a_document_read_for_its_text_draws_nothing(reports):
    """The figures are drawn when the document is written, so reading its prose costs no plotting."""
    _, _, results = reports
    assert not (results.parent / "report" / "figures").exists()


# Numbers that may be written in the reports' source: definitions and quotations, each with its reason.
DEFINITIONS = (  # phrases first, then the general patterns
    (r"at 10 mm base amplitude only", "the paper's test amplitude, Section 3.2"),
    (r"10 mm: where Eq\. 24 was fitted", "the paper's test amplitude, Section 3.2"),
    (r"10 mm resonance at [03] A", "a design's tuning range, named by the paper's test amplitude (Section 3.2)"),
    (r"0\.5-2 % in free vibration", "a typical damping range of small steel frames (background, not a result)"),
    (r"~500 ms", "quoted from the paper, Section 3.3"),
    (r"Ohtori et al\. 2004", "a citation"),
    (r"gravity similitude, 1\.0,", "gravity similitude is a scale of 1 by definition"),
    (r"\b(?:Eq|Eqs)\. ?\d+(?:-\d+)?", "an equation number or range"),
    (r"\b(?:Table|Tables|Figure|Figures|Section|Sections) \d+(?:\.\d+)?(?:\(a\))?(?:-\d+)?(?:, \d+-\d+)?", "a label"),
    (r"\b\d+(?:th|st|nd|rd)[- ]floor", "a floor"),
    (r"\b0-3 A\b|\b0 and 3 A\b", "the damper's current range (Section 3.2)"),
    (r"(?<![\w.])(?:0|1\.8|2\.5|3) A\b", "currents the paper names: 0 and 3 A, 1.8 A passive-on, the 2.5 A claim"),
    (r"the 10-90 % range", "the study summary's own percentiles, set beside it (study_report.py)"),
    (r"90 % (?:band|bands|intervals)|90 %: ", "the coverage a band is built for (its definition, not a result)"),
)
UNIT = re.compile(rf"(?<![\w.]){NUMBER} (?:Hz|mm|A|s|ms|%|kg|N m|T|(?:\w+ )?(?:numbers|cycles|runs))(?!\w)")


def _prose_literals(path: Path) -> list[tuple[int, str]]:
    """Every string constant (the literal pieces of f-strings too), docstrings left out."""
    tree = ast.parse(path.read_text())
    docstrings = {
        id(node.body[0].value)
        for node in ast.walk(tree)
        if isinstance(node, ast.Module | ast.FunctionDef | ast.ClassDef)
        and node.body
        and isinstance(node.body[0], ast.Expr)
        and isinstance(node.body[0].value, ast.Constant)
    }
    return [
        (node.lineno, node.value)
        for node in ast.walk(tree)
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docstrings
    ]


def test_report_sources_write_no_result_as_a_literal():
    """A number with a unit typed into the reports' prose is a result nobody recomputes (a definition is allowed)."""
    found = []
    for path in sorted((Path(__file__).resolve().parents[2] / "reports").glob("*.py")):
        for line, text in _prose_literals(path):
            rest = text
            for pattern, _ in DEFINITIONS:
                rest = re.sub(pattern, "", rest)
            found += [f"{path.name}:{line}: {m.group(0)!r} in {text[:80]!r}" for m in UNIT.finditer(rest)]
    assert not found, "\n".join(found)
