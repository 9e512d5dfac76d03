"""The design search's report (``mrptmd design``, reports/design_report.py), built from small output folders.

The folders are written by the search's own writer (``validation.design.outputs.write_all``) from made-up
evaluations, so they have exactly the files and columns a real search leaves; no simulation runs. The made-up
per-motion values are chosen so that the verdict is known in advance (the MR design better in one cell, worse in
another, no different in the rest). The last tests read the report of the real small example search (the
``design_run`` background job). The numbers the report states are checked against the files they come from.
"""

from __future__ import annotations

import json
import re
import types
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from report_links import page_problems

from mrptmd.base.errors import InputError, MissingInputError
from mrptmd.cli import main
from mrptmd.reports import (
    design_cells,
    design_convergence,
    design_labels,
    design_practice,
    design_report,
    design_response_figures,
    design_summary,
    design_table_section,
    design_tables,
    design_verdict,
)
from mrptmd.reports.design_figures import FIGURES, convergence_lines, seed_outcome, truthy
from mrptmd.reports.design_files import read_design
from mrptmd.reports.design_verification import floor_profiles, fragility
from mrptmd.reports.document import Document
from mrptmd.validation.design import comparators, metrics, outputs
from mrptmd.validation.design.config import load_design
from mrptmd.validation.design.evaluate import Evaluation
from mrptmd.validation.design.run import PAPER_CURRENTS_A, PAPER_SPRING_FACTORS, baseline_config
from mrptmd.validation.design.run import judged_systems as run_systems
from mrptmd.validation.design.search import SearchResult, choose, objective_values, pareto
from mrptmd.validation.design.space import paper_candidate
from mrptmd.validation.design.store import row_of
from mrptmd.validation.device.amplitude_map import MAP_COLUMNS
from mrptmd.validation.result_files import DETUNING_RUN_COLUMNS, VERIFICATION_COLUMNS

ROOT = Path(__file__).resolve().parents[2]
DESIGN_MOTIONS = ("firm_100.txt", "firm_101.txt", "firm_102.txt")
# the last held-out motion stands for one of the paper's real records (records.csv holds it alone)
RECORD = "elcentro_1940_ns.dat"
HELD_OUT = ("firm_103.txt", "firm_104.txt", "firm_105.txt", RECORD)
FACTORS = (0.5, 1.0, 2.0)
THRESHOLD = 0.004
# Each system's ratio to no TMD per cell (level/scenario): the chosen design reduces more than the best passive
# TMD at the design level in the nominal building, less at the maximum level there, and as much in the softer one.
CHOSEN_RATIOS = {"design/nominal": 0.40, "maximum/nominal": 0.60, "design/softer": 0.50, "maximum/softer": 0.50}
TMD_RATIOS = dict.fromkeys(CHOSEN_RATIOS, 0.50)
CLOSED_FORM_RATIOS = dict.fromkeys(CHOSEN_RATIOS, 0.55)
# The closed form retuned to the softer building: better than the nominal one there, worse where it was tuned.
RETUNED_RATIOS = {"design/nominal": 0.58, "maximum/nominal": 0.58, "design/softer": 0.45, "maximum/softer": 0.45}
PAPER_RATIOS = dict.fromkeys(CHOSEN_RATIOS, 0.95)
RATIO_QUANTITIES = ("rms_disp_top", "peak_disp_top", "peak_drift", "peak_acc", "rms_acc_top")
# The trade-off along a front: t in [-1, 1] moves the displacement up and the drift down.
TRADE = 0.03
# Made-up hardware: the pendulum's length (the stroke is l_p sin(angle)), the damper's torque, the coils' resistance.
LENGTH_MM, TORQUE_NM, COIL_OHM = 70.0, 0.3, 4.0
# The closed-form TMDs of the performance against the mass ratio: their masses and their ratio in every cell.
CURVE = {1.0: 0.70, 2.0: 0.60, 3.0: 0.52}


@pytest.fixture(scope="module")
def config():
    return load_design(ROOT / "examples" / "design.toml")


@pytest.fixture(scope="module")
def small(config, tmp_path_factory):
    """The made-up search's folder and its report's page, written once for the tests that only read them."""
    out = write_output(tmp_path_factory.mktemp("small") / "out", config)
    return out, design_report.build_design_report(out).read_text()


def _evaluation(cells, motions, ratios: dict, t: float = 0.0, angle: float = 10.0, current: float = 1.8):
    """Made-up per-motion quantities: ratios about ``ratios[cell]`` (1 % apart over the motions, so the paired
    intervals are tight), the displacement and the drift traded against each other by ``t``; the stroke the angle's
    on a pendulum of LENGTH_MM, the coils' power the current's in COIL_OHM."""
    per_cell = {}
    for c, cell in enumerate(cells):
        base = ratios[cell.label]
        spread = np.array([1 + 0.01 * m for m in range(len(motions))])
        angles = angle + c + spread
        demands = {
            "pendulum_angle_deg": angles,
            "peak_current_a": np.full(len(motions), current),
            "current_range_a": np.zeros(len(motions)),
            "pendulum_stroke_mm": LENGTH_MM * np.sin(np.radians(angles)),
            "damper_torque_nm": TORQUE_NM * spread,
            "coil_mean_power_w": np.full(len(motions), current**2 * COIL_OHM),
            "coil_energy_j": np.full(len(motions), 10.0 * current**2 * COIL_OHM),
        }
        values = {}
        for quantity in metrics.QUANTITIES:
            if quantity in demands:
                values[quantity] = list(demands[quantity])
            else:
                trade = {"rms_disp_top": 1 + TRADE * t, "peak_drift": 1 - TRADE * t}.get(quantity, 1.0)
                values[quantity] = list(base * trade * spread)
        per_cell[cell.label] = values
    return Evaluation("ok", "", 1.5, per_cell, list(motions))


def _row(key, set_name, candidate, evaluation):
    return row_of(key, set_name, candidate, evaluation)


class _Search:
    """Made-up searches: every candidate's answers on the design and held-out motions, asked per seed."""

    def __init__(self, config):
        self.config, self.held = config, {}
        self.keys = 0

    def entry(self, candidate, seed, generation, ratios, t=0.0, angle=10.0, failed=False):
        self.keys += 1
        key = f"key{self.keys:03d}"
        cells = self.config.cells
        if failed:
            design = Evaluation("failed", "DivergedError: the step diverged", 0.5, {}, list(DESIGN_MOTIONS))
        else:
            design = _evaluation(cells, DESIGN_MOTIONS, ratios, t, angle, candidate["current_a"])
        row = _row(key, "design", candidate, design)
        self.held[key] = _row(f"{key}h", "held_out", candidate, _evaluation(cells, HELD_OUT, ratios, t, angle))
        f, g = objective_values(self.config, candidate, row)
        return {"generation": generation, "seed": seed, "candidate": candidate, "row": row, "F": f, "G": g}

    def result(self, seed, asked, converged, controllers=None):
        out = SearchResult(seed, asked=asked, converged=converged)
        controllers = self.config.controllers if controllers is None else controllers
        for generation in sorted({e["generation"] for e in asked}):
            out.generations.append(
                {
                    "seed": seed,
                    "generation": generation,
                    "evaluated": sum(e["generation"] == generation for e in asked),
                    "run": 0,
                    "stored": 4,
                    "failed": sum(e["generation"] == generation and e["row"]["status"] != "ok" for e in asked),
                    "feasible_so_far": 2 * generation,
                    "front_size": generation,
                    "hypervolume": 0.3 + 0.05 * generation + 0.01 * seed,
                    **{
                        f"asked {c}": sum(
                            e["generation"] == generation and e["candidate"]["controller"] == c for e in asked
                        )
                        for c in controllers
                    },
                    "seconds": 1.0,
                    **{f"best {s}": 0.5 for s in self.config.objectives},
                }
            )
        return out


def _mr(m_p: float, t: float, controller: str = "passive") -> dict:
    return {**paper_candidate(controller), "m_p": m_p, "k_t": 2.0 + t, "current_a": 2.2, "c_GB": 0.2}


def _mass_curve(config, length: float) -> list[tuple[dict, dict]]:
    """The closed-form TMDs of CURVE's masses on the design motions (as ``run`` hands them to the writer)."""
    out = []
    for k, (mass, ratio) in enumerate(CURVE.items()):
        system = comparators.passive_tmd(config.setting, mass, length)
        bare = {n: v for n, v in system.items() if n != "tuning"}
        evaluation = _evaluation(config.cells, DESIGN_MOTIONS, dict.fromkeys(CHOSEN_RATIOS, ratio), current=0.0)
        out.append((system, _row(f"curve{k}", "design", bare, evaluation)))
    return out


def _verification(names) -> pd.DataFrame:
    rows = []
    for s, name in enumerate(names):
        for factor in FACTORS:
            for m, motion in enumerate(HELD_OUT):
                pga = 0.32 * factor * (1 + 0.1 * m)
                if name != "no TMD":
                    rows += [(name, factor, motion, pga, q, 0.0, 0.5) for q in ("rms_disp_top", "peak_drift")]
                for floor in range(1, 6):
                    level = (1 + 0.2 * s) * factor * (1 + 0.05 * m)
                    rows.append((name, factor, motion, pga, "peak_disp_mm", float(floor), level * floor))
                    rows.append((name, factor, motion, pga, "peak_acc_g", float(floor), 0.1 * level + 0.01 * floor))
                    rows.append((name, factor, motion, pga, "peak_drift_ratio", float(floor), 0.0035 * level / floor))
    return pd.DataFrame(rows, columns=list(VERIFICATION_COLUMNS))


def _detuning(config, names) -> pd.DataFrame:
    rows = []
    for s, name in enumerate(names):
        if name == "no TMD":
            continue  # the no-TMD building has no ratio to itself (as the search writes it)
        for ratio in config.detuning:
            for m, motion in enumerate(HELD_OUT):
                for quantity in metrics.QUANTITIES:
                    value = 0.4 + 0.1 * s + 0.5 * abs(ratio - 1.0) + 0.01 * m
                    rows.append((name, ratio, config.reference_level.name, motion, 0.32, quantity, 0.0, value))
    return pd.DataFrame(rows, columns=list(DETUNING_RUN_COLUMNS))


def _maps(names) -> pd.DataFrame:
    rows = []
    for name in names:
        for current in (0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0):
            for amplitude in (1.0, 2.0, 5.0, 10.0, 20.0):
                for definition in ("absolute", "relative"):
                    hz = (3.0 + current) / amplitude**0.2 + (0.5 if definition == "relative" else 0.0)
                    rows.append((name, current, amplitude, definition, round(hz, 2), 1.4, 0.01))
    return pd.DataFrame(rows, columns=["system", *MAP_COLUMNS])


def write_output(
    folder: Path, config, feasible: bool = True, converged=(True, False), ran: int = 0, records: bool = True
) -> Path:
    """A design search's output folder, written by ``outputs.write_all`` from made-up answers: two seeds of two
    generations (a front of five passive MR designs, one infeasible and one failed candidate each), the baseline
    search of the chosen mass, the comparators, the paper's choices, the verification, detuning and maps. With
    ``feasible`` False every MR candidate breaks the stroke limit: no front, no choice, no baseline. With ``records``
    False the last held-out motion is not a real record: records.csv is empty."""
    folder.mkdir(parents=True, exist_ok=True)
    search = _Search(config)
    angle = 10.0 if feasible else 40.0
    asked = {
        1: [(1, _mr(2.0, -1.0), -1.0), (1, _mr(2.4, 0.0), 0.0), (2, _mr(2.1, 1.0), 1.0)],
        2: [(1, _mr(2.2, -0.5), -0.5), (2, _mr(2.3, 0.1), 0.1), (2, _mr(2.5, 0.5), 0.5)],
    }
    results = []
    for (seed, entries), done in zip(asked.items(), converged, strict=True):
        rows = [search.entry(c, seed, g, CHOSEN_RATIOS, t, angle) for g, c, t in entries]
        # past the stroke limit, the only amplitude-aware one: that controller dies out after generation 1
        rows.append(search.entry(_mr(3.0, 0.0, "amplitude_aware"), seed, 1, CHOSEN_RATIOS, 0.0, angle=40.0))
        rows.append(search.entry(_mr(3.1, 0.0), seed, 2, CHOSEN_RATIOS, failed=True))
        results.append(search.result(seed, rows, done))
    front = pareto(config, results)
    chosen_index = choose(config, front) if front else None
    chosen = front[chosen_index]["candidate"] if front else None
    mass, length = (chosen["m_p"], chosen["l_p"]) if chosen else (1.75, 0.07)
    baseline = None
    if chosen is not None:
        derived = baseline_config(config, mass)
        # two passive TMDs of the chosen mass, the first the baseline's knee (a front of two: the first is nearest)
        tmds = [
            ({**paper_candidate(), "controller": "tmd", "m_p": mass, "k_t": k, "current_a": 0.0}, t)
            for k, t in ((1, 0.0), (2, 0.4))
        ]
        base_results = [
            search.result(seed, [search.entry(tmd, seed, 1, TMD_RATIOS, t) for tmd, t in tmds], False, ("tmd",))
            for seed in config.seeds
        ]
        base_front = pareto(derived, base_results)
        index = choose(derived, base_front)
        baseline = {
            "config": derived,
            "results": base_results,
            "front": base_front,
            "chosen_index": index,
            "chosen": base_front[index]["candidate"],
        }
    systems = run_systems(config, chosen, baseline)
    bare = {name: {k: v for k, v in s.items() if k != "tuning"} for name, s in systems.items()}
    ratios = {
        "chosen design": CHOSEN_RATIOS,
        "best passive TMD": TMD_RATIOS,
        outputs.RETUNED: RETUNED_RATIOS,
        "closed-form TMD": CLOSED_FORM_RATIOS,
    }
    compared = {}
    for set_name, motions in (("design", DESIGN_MOTIONS), ("held_out", HELD_OUT)):
        compared[set_name] = {}
        for name, system in bare.items():
            profile = next((r for start, r in ratios.items() if name.startswith(start)), PAPER_RATIOS)
            evaluation = _evaluation(config.cells, motions, profile, current=system.get("current_a", 0.0))
            compared[set_name][name] = _row(f"{name}-{set_name}", set_name, system, evaluation)
    seeds = {}
    for result in results:
        own = pareto(config, [result])
        if own:
            entry = own[choose(config, own)]
            seeds[result.seed] = {"entry": entry, "held_out": search.held[entry["row"]["key"]]}
    paper = paper_candidate("passive")
    currents = [{**paper, "current_a": c} for c in PAPER_CURRENTS_A]
    springs = [{**paper_candidate("amplitude_aware"), "k_t": paper["k_t"] * f} for f in PAPER_SPRING_FACTORS]
    choice_rows = [
        _row(f"choice{k}", "held_out", c, _evaluation(config.cells, HELD_OUT, PAPER_RATIOS, angle=12.0))
        for k, c in enumerate(currents + springs)
    ]
    judged = {
        "front_held_out": [search.held[e["row"]["key"]] for e in front],
        "seeds": seeds,
        "baseline_held_out": [search.held[e["row"]["key"]] for e in baseline["front"]] if baseline else [],
        "systems": systems,
        "bare_systems": bare,
        "compared": compared,
        "paper_currents": list(zip(currents, choice_rows[: len(currents)], strict=True)),
        "paper_springs": list(zip(springs, choice_rows[len(currents) :], strict=True)),
        "spring_controller": "amplitude_aware",
        "chosen": chosen,
        "verification_failures": [],
        "motion_counts": {"design": len(DESIGN_MOTIONS), "held_out": len(HELD_OUT)},
        "record_names": [RECORD] if records else [],
        "mass_curve": _mass_curve(config, length),
    }
    names = [*bare, "no TMD"]
    evaluations = types.SimpleNamespace(
        ran=ran, reused=40, run_seconds=12.5, store=types.SimpleNamespace(rows=dict.fromkeys(range(60)))
    )
    maps = _maps(["paper device", "chosen design"] if chosen else ["paper device"])
    outputs.write_all(
        config,
        folder,
        results,
        front,
        chosen_index,
        judged,
        _verification(names),
        _detuning(config, names),
        maps,
        evaluations,
        70.8,
        baseline,
    )
    return folder


class _Tables(HTMLParser):
    """Every table's header cells, in order."""

    def __init__(self):
        super().__init__()
        self.headers: list[list[str]] = []
        self._in = False

    def handle_starttag(self, tag, attrs):
        if tag == "thead":
            self.headers.append([])
        self._in = tag == "th"

    def handle_endtag(self, tag):
        self._in = False if tag == "th" else self._in

    def handle_data(self, data):
        if self._in:
            self.headers[-1].append(data)


def _headers(html: str) -> list[list[str]]:
    parser = _Tables()
    parser.feed(html)
    return parser.headers


def _section(html: str, anchor: str) -> str:
    """A section's text: from its heading to the next heading of its level or above."""
    start = html.index(f'id="{anchor}"')
    level = html[start - 3 : start - 1]
    ends = [html.find(f"<h{n}", start + 5) for n in range(2, int(level[-1]) + 1)]
    ends = [e for e in ends if e > 0]
    return html[start : min(ends) if ends else len(html)]


def _figure_files(out: Path, html: str) -> list[Path]:
    names = sorted(set(re.findall(r"figures/[\w-]+\.png", html)))
    return [out / "report" / name for name in names]


def _words(text: str) -> str:
    """The page's text as written into the HTML (apostrophes escaped)."""
    return text.replace("'", "&#x27;")


def _place(cell) -> str:
    return f"the {cell['level']} level in the {cell['scenario']} building"


def test_the_summary_states_the_verdict_cell_by_cell_from_the_facts(small, config):
    out, html = small
    facts = json.loads((out / "design_facts.json").read_text())
    # the made-up answers give the verdict they were made for: better at design/nominal, worse at maximum/nominal
    findings = {
        (o["spec"], c["level"], c["scenario"]): c["finding"] for o in facts["verdict"]["objectives"] for c in o["cells"]
    }
    for spec in config.objectives:
        assert findings[(spec, "design", "nominal")] == "better"
        assert findings[(spec, "maximum", "nominal")] == "worse"
        # the same made-up ratio for both: a difference of nothing, shown to be within the margin
        assert findings[(spec, "design", "softer")] == findings[(spec, "maximum", "softer")] == "equivalent"
    html = design_report.build_design_report(out).read_text()
    summary = _section(html, "summary")
    assert html.index("Contents") < html.index('id="summary"') < html.index("<figure>")
    files = read_design(out)
    headline = _words(design_verdict.verdict_sentence(files, "verdict_passive"))
    # the verdict against the stronger passive TMD of each cell is the summary's first sentence
    assert summary.index("<p>") + 3 == summary.index(headline)
    assert (
        f"Verdict against the {outputs.STRONGER_PASSIVE}, on the 4 held-out motions, in 8 objective-cells" in headline
    )
    # in each cell, the passive TMD judged against is the one that reduces more (the searched one's 0.50 beats the
    # closed form's 0.55 in every cell of the made-up answers)
    merged = facts["verdict_passive"]["objectives"]
    for searched, closed, both in zip(
        facts["verdict"]["objectives"], facts["verdict_closed_form"]["objectives"], merged, strict=True
    ):
        for a, b, cell in zip(searched["cells"], closed["cells"], both["cells"], strict=True):
            stronger = a if a["difference_pp"] <= b["difference_pp"] else b
            assert cell["difference_pp"] == stronger["difference_pp"] and cell["finding"] == stronger["finding"]
            assert cell["against"] == facts["verdict"]["against"]
            # the summary's table: each cell's interval and finding
            low, high = cell["interval_pp"]
            assert f"{low:+.1f} to {high:+.1f}" in summary
    sentence = _words(design_verdict.verdict_sentence(files))
    assert sentence in summary
    against = facts["verdict"]["against"]
    assert f"Verdict against the {against}, on the 4 held-out motions, in 8 objective-cells" in sentence
    # each better or worse cell with its difference (the made-up 0.40 and 0.60 against 0.50: 10 points, beyond the
    # 2-point margin, so not said to be inside it)
    differences = {
        (o["spec"], c["level"], c["scenario"]): c["difference_pp"]
        for o in facts["verdict"]["objectives"]
        for c in o["cells"]
    }
    better = ", and in ".join(
        f"the {w} at the design level in the nominal building ({differences[(spec, 'design', 'nominal')]:+.1f} points)"
        for w, spec in (
            ("median 5th-floor RMS displacement", "p50:rms_disp_top"),
            ("90th-percentile largest peak inter-storey drift", "p90:peak_drift"),
        )
    )
    assert f"better beyond the scatter in {better}" in sentence
    assert (
        "worse beyond the scatter in the median 5th-floor RMS displacement at the maximum level in the nominal "
        f"building ({differences[('p50:rms_disp_top', 'maximum', 'nominal')]:+.1f} points)" in sentence
    )
    assert "inside the margin" not in sentence
    assert (
        "; equivalent (within +-2 points, the seed scatter too) in the median 5th-floor RMS displacement at "
        in sentence
    )
    # every cell of the 8 is better, worse or equivalent: none is left undecided
    assert sentence.endswith("at the design level in the softer building and the maximum level in the softer building.")
    assert "no difference beyond the scatter in the other" not in sentence
    for objective in facts["verdict"]["objectives"]:
        for cell in objective["cells"]:
            # the difference is the two reductions' (the facts are consistent with themselves)
            assert cell["difference_pp"] == pytest.approx(cell["ours_reduction_pct"] - cell["theirs_reduction_pct"])
    # the closed form's verdict too: the chosen design (0.40-0.60) against its 0.55 everywhere
    assert "Verdict against the closed-form TMD" in summary
    # the chosen design: its mass ratio and what it asks of the hardware, from the facts and comparators.csv
    compared = pd.read_csv(out / "comparators.csv").set_index(["system", "set"])
    held, design = compared.loc[("chosen design", "held_out")], compared.loc[("chosen design", "design")]
    assert f"mu = {facts['chosen_mass_ratio']:.3g}" in summary
    stroke = (
        f"the largest on a motion over every level and building: a stroke of {held['max:pendulum_stroke_mm']:.3g} "
        f"mm, {held['max:pendulum_angle_deg']:.3g} deg on the held-out motions ({design['max:pendulum_stroke_mm']:.3g}"
        f" mm, {design['max:pendulum_angle_deg']:.3g} deg on the design motions), against a limit of 30 deg; "
    )
    assert stroke in summary
    assert f"a damper torque of {held['max:damper_torque_nm']:.3g} N m on the held-out motions" in summary
    # the made-up coils: the chosen design's 2.2 A in 4 ohm on every motion, 19.4 W
    assert "a mean coil power I^2 R over a motion of 19.4 W on the held-out motions (19.4 W on the design" in summary
    # each demand is its largest cell's (cells.csv), the stroke the made-up pendulum's at its largest angle
    cells = pd.read_csv(out / "cells.csv").query("system == 'chosen design' and set == 'held_out'")
    for spec in ("max:pendulum_stroke_mm", "max:pendulum_angle_deg", "max:damper_torque_nm", "max:coil_mean_power_w"):
        assert held[spec] == pytest.approx(cells.loc[cells["spec"] == spec, "value"].max())
    assert held["max:pendulum_stroke_mm"] == pytest.approx(
        LENGTH_MM * np.sin(np.radians(held["max:pendulum_angle_deg"]))
    )
    # the chosen design on the motions that chose it beside the held-out ones, from pareto.csv
    row = pd.read_csv(out / "pareto.csv").query("chosen").iloc[0]
    spec = "p50:rms_disp_top"
    assert (
        f"the median 5th-floor RMS displacement {100 * (1 - row[f'design {spec}']):.1f} % on the design motions, "
        f"{100 * (1 - row[f'held_out {spec}']):.1f} % held out" in summary
    )
    # the levels, buildings and how they are aggregated
    assert "2 intensity levels (design (motions x 1, weight 1) and maximum (motions x 2, weight 1))" in summary
    assert "softer (first mode 3.796 Hz)" in summary and facts["aggregation"] in summary


def test_the_optimism_sentence_gives_reductions_of_ratio_objectives_only(small):
    files = read_design(small[0])
    spec = "max:peak_current_a"  # an objective that is no ratio to no TMD: it has no reduction
    files.facts["objectives"] = {**files.facts["objectives"], spec: "the largest peak current"}
    chosen = truthy(files.pareto["chosen"])
    files.pareto[f"design {spec}"] = np.where(chosen, 1.8, np.nan)
    files.pareto[f"held_out {spec}"] = np.where(chosen, 1.8, np.nan)
    sentence = design_summary.optimism_sentence(files)
    assert "on the design motions" in sentence and "median 5th-floor RMS displacement" in sentence
    assert "peak current" not in sentence and "-80.0 %" not in sentence


def test_a_verdict_against_one_passive_tmd_only_is_said_once_in_the_summary(small):
    """Without the searched baseline, the stronger passive TMD's verdict is the closed form's: said once."""
    files = read_design(small[0])
    files.facts["verdict"] = {"against": None, "objectives": [], "summary": "no baseline to compare with"}
    files.facts["verdict_passive"] = files.facts["verdict_closed_form"]
    doc = Document("test")
    design_summary.summary_section(doc, files)
    paragraphs = [b[1] for b in doc.blocks if b[0] == "paragraph"]
    sentence = design_verdict.verdict_sentence(files, "verdict_closed_form")
    assert paragraphs[0] == sentence and paragraphs.count(sentence) == 1


def test_the_closed_form_retuned_to_another_building_is_tuned_to_its_first_mode(small, config):
    facts = json.loads((small[0] / "design_facts.json").read_text())
    nominal = facts["closed_form_tmd_tuning"]
    (name, retuned), *others = facts["retuned_tmd_tunings"].items()
    assert not others and name.startswith(f"{outputs.RETUNED} softer building, ")
    # the softer building's first mode is the nominal one's x 0.9 (examples/design.toml): so is the one it is tuned to
    assert config.scenarios[1].name == "softer"
    assert retuned["f_1_hz"] == pytest.approx(0.9 * nominal["f_1_hz"], rel=1e-6)
    assert retuned["f_tmd_hz"] < nominal["f_tmd_hz"] and retuned["mu"] == pytest.approx(nominal["mu"], rel=1e-6)
    assert facts["closed_form_tmd"] != name and facts["closed_form_tmd"].startswith("closed-form TMD, ")
    paragraph = design_cells.first_modes_paragraph(read_design(small[0]))
    assert (
        f"the same closed form retuned to the softer building (its first mode {retuned['f_1_hz']:.4g} Hz, the TMD at "
        f"{retuned['f_tmd_hz']:.4g} Hz)" in paragraph
    )


def test_every_level_and_building_has_its_table_of_reductions_from_cells_csv(small):
    out, html = small
    files = read_design(out)
    cells = pd.read_csv(out / "cells.csv").query("set == 'held_out'")
    for (level, scenario), group in cells.groupby(["level", "scenario"]):
        table = design_tables.cell_table(files, level, scenario).set_index("quantity")
        for _, row in group.iterrows():
            label = design_labels.spec_label(row["spec"])
            ratio = row["spec"].partition(":")[2] in RATIO_QUANTITIES
            expected = 100 * (1 - row["value"]) if ratio else row["value"]  # a ratio as its reduction [%]
            shown = table.loc[label, design_labels.system_label(row["system"])]
            assert float(shown) == pytest.approx(expected, abs=0.05 if ratio else 5e-3 * abs(expected))
    for title in ("Design level, nominal building", "Maximum level, softer building"):
        assert f">{title}</h3>" in html
    # 'first mode' is said of which building
    assert "the design&#x27;s building with the paper&#x27;s device (1.75 kg) held rigid" in html
    assert "the nominal building without the pendulum instead (its first mode 4.438 Hz" in html


def test_no_header_is_a_raw_key_and_no_table_is_wider_than_a_screen(small):
    out, html = small
    raw = set()
    for name in ("pareto.csv", "baseline.csv", "search.csv", "seeds.csv", "comparators.csv", "convergence.csv"):
        # a key is what is not a word: an underscore or a colon (m_p, held_out p50:rms_disp_top [design/nominal])
        raw |= {c for c in pd.read_csv(out / name).columns if re.search(r"[_:]", c)}
    headers = _headers(html)
    assert len(headers) > 20
    for header in headers:
        assert not raw & set(header), raw & set(header)
        assert not [h for h in header if re.search(r"\b(p50|p90|max|mean):|held_out|_nms_|_hz\b", h)], header
        assert len(header) <= design_table_section.TABLE_WIDTH + 3, header
    # the closed-form tuning in words, its units in the labels
    assert "viscous damper c_GB [N m s/rad]" in html and "c_gb_nms_per_rad" not in html


def test_the_search_is_described_by_what_is_stored_and_each_seed_converged_or_not(small):
    out, html = small  # written as a rerun that found every evaluation stored (none run), seed 1 converged
    assert json.loads((out / "design_facts.json").read_text())["evaluations_run"] == 0
    summary = _section(html, "summary")
    search = pd.read_csv(out / "search.csv")
    n_design, n_base = (int((search["search"] == s).sum()) for s in ("design", "baseline"))
    assert f"Together they asked {len(search)} candidates ({n_design} MR, {n_base} baseline), " in summary
    assert f"{search['key'].nunique()} distinct, each evaluated on the design motions in every cell" in summary
    assert "seed 1 ran 2; seed 2 ran 2" in summary and "0 evaluations" not in summary
    # the convergence, plainly: one seed converged, one did not; the baseline's did not
    assert (
        "The MR search: seed 1 converged at generation 2; seed 2 not converged (stopped at its cap, 2 generations)."
        in summary
    )
    assert "The baseline search: seed 1 not converged (stopped at its cap, 1 generation)" in summary
    assert "Not every search converged" in summary
    assert "seed 2 not converged" in _section(html, "convergence")
    files = read_design(out)
    assert convergence_lines(files) == {
        "design": [(1, 2, True), (2, 2, False)],
        "baseline": [(1, 1, False), (2, 1, False)],
    }
    assert seed_outcome(2, False) == "not converged (stopped at its cap, 2 generations)"


def test_a_search_none_of_whose_seeds_converged_says_not_converged(tmp_path, config):
    out = write_output(tmp_path / "out", config, converged=(False, False))
    summary = _section(design_report.build_design_report(out).read_text(), "summary")
    assert "seed 1 not converged" in summary and "seed 2 not converged" in summary
    assert "No search converged: a longer run (more generations) may still find better designs." in summary


def test_every_figure_is_drawn_embedded_and_named(tmp_path, config):
    out = write_output(tmp_path / "out", config)
    page = design_report.build_design_report(out)
    html = page.read_text()
    problems, checked = page_problems(page)
    assert not problems, problems
    assert checked["images"] == len(FIGURES)
    files = _figure_files(out, html)
    assert [f.stem for f in files] == sorted(FIGURES)
    assert all(f.is_file() and f.stat().st_size > 10_000 for f in files)
    # in the order the report is read: the front, the convergence, the detuning, then the rest
    assert [html.index(f"figures/{name}.png") for name in FIGURES] == sorted(
        html.index(f"figures/{name}.png") for name in FIGURES
    )
    markdown = (out / "report" / "report.md").read_text()
    assert all((out / "report" / link).is_file() for link in re.findall(r"\]\((figures/[\w-]+\.png)\)", markdown))
    # an earlier report's figure does not stay
    (out / "report" / "figures" / "old.png").write_bytes(b"x")
    design_report.build_design_report(out)
    assert not (out / "report" / "figures" / "old.png").exists()


def test_the_seeds_and_the_fronts_are_tabulated_from_their_files(small):
    out, html = small
    files = read_design(out)
    seeds = pd.read_csv(out / "seeds.csv")
    tables = design_tables.seeds_tables(files)
    outcome = tables["outcome"].set_index("item")
    for _, row in seeds.iterrows():
        column = outcome[f"seed {row['seed']}"]
        assert column["generations run"] == row["generations"]
        assert column["converged (stopping rule)"] == ("yes" if row["converged"] else "no")
        label = "median 5th-floor RMS displacement, reduction [%], held-out motions"
        assert column[label] == pytest.approx(100 * (1 - row["held_out p50:rms_disp_top"]))
    assert "the chosen design (seeds pooled)" in outcome.columns
    assert ">The baseline front (passive TMDs)</h3>" in html and "The baseline front is empty" not in html


def test_a_search_without_a_feasible_design_says_so_and_draws_what_there_is(tmp_path, config):
    out = write_output(tmp_path / "out", config, feasible=False)
    assert not (out / "chosen.toml").exists() and not (out / "baseline.csv").exists()
    html = design_report.build_design_report(out).read_text()
    summary = _section(html, "summary")
    assert summary.count("No verdict: the search found no feasible design") == 1
    assert "No feasible design" in summary and "no chosen.toml" in summary
    assert "0 of the MR candidates asked were feasible, 8 infeasible and 2 failed" in summary
    assert "The MR front is empty: no candidate was feasible." in html
    problems, checked = page_problems(out / "report" / "index.html")
    assert not problems and checked["images"] == len(FIGURES)


def test_the_fragility_share_counts_motions_whose_largest_drift_over_the_floors_exceeds_the_threshold():
    rows = []
    largest = {"a": 0.003, "b": 0.005, "c": 0.0041, "d": 0.002}  # two of four above 0.004
    for motion, pga in zip(largest, (0.1, 0.2, 0.3, 0.5), strict=True):
        for floor in (1, 2, 3):
            value = largest[motion] * (1.0 if floor == 2 else 0.5)  # the largest on floor 2
            rows.append(("x", 1.0, motion, pga, "peak_drift_ratio", float(floor), value))
        rows.append(("x", 1.0, motion, pga, "peak_drift_ratio", 0.0, 1.0))  # floor 0: not a storey, not counted
        rows.append(("x", 1.0, motion, pga, "peak_drift", 0.0, 9.0))  # another quantity
    frame = pd.DataFrame(rows, columns=list(VERIFICATION_COLUMNS))
    curves = fragility(frame, 0.004)
    assert len(curves) == 1
    row = curves.iloc[0]
    assert row["motions"] == 4 and row["exceeding"] == 2 and row["share_exceeding"] == 0.5
    assert row["pga_g"] == pytest.approx(0.25)  # the median of the four scaled PGAs
    assert fragility(frame, 0.006)["share_exceeding"].iloc[0] == 0.0


def test_the_floor_profiles_are_medians_at_factor_one_over_the_floors_above_the_ground():
    names = ["chosen design", "paper device, STFT (Eq. 24)", "no TMD"]
    verification = _verification(names)
    profiles = floor_profiles(verification)
    assert set(profiles["floor"]) == {1.0, 2.0, 3.0, 4.0, 5.0}
    assert set(profiles["system"]) == set(names)
    cell = profiles.query("system == 'no TMD' and quantity == 'peak_disp_mm' and floor == 3.0").iloc[0]
    expected = np.median([(1 + 0.2 * 2) * 1.0 * (1 + 0.05 * m) * 3 for m in range(len(HELD_OUT))])
    assert cell["median"] == pytest.approx(expected) and cell["motions"] == len(HELD_OUT)
    curves = fragility(verification, THRESHOLD)
    # the no-TMD building's largest drift 0.0035 x 1.4 at factor 1 exceeds 0.004; the chosen's 0.0035 does not
    assert curves.query("system == 'no TMD' and factor == 1.0")["share_exceeding"].iloc[0] == 1.0
    assert curves.query("system == 'chosen design' and factor == 0.5")["share_exceeding"].iloc[0] == 0.0
    assert list(dict.fromkeys(curves["system"])) == names  # the chosen first, no TMD last


def test_a_missing_or_unreadable_file_is_an_input_error_naming_it(tmp_path, capsys, config):
    with pytest.raises(MissingInputError, match="no such folder.*run `mrptmd design"):
        design_report.build_design_report(tmp_path / "nowhere")
    out = write_output(tmp_path / "out", config)
    (out / "cells.csv").unlink()
    with pytest.raises(MissingInputError) as caught:
        design_report.build_design_report(out)
    assert str(out / "cells.csv") in str(caught.value) and "run `mrptmd design" in str(caught.value)
    assert not (out / "report" / "index.html").exists()
    # through the command line: bad input, exit 2, one line naming the file
    code = main(["design", "--config", str(ROOT / "examples" / "design.toml"), "--report", "--out", str(out)])
    assert code == 2 and "cells.csv is missing" in capsys.readouterr().err
    write_output(out, config)
    (out / "design_facts.json").write_text("{ not json")
    with pytest.raises(InputError, match="design_facts.json: cannot be read"):
        design_report.build_design_report(out)
    write_output(out, config)
    pd.read_csv(out / "convergence.csv").drop(columns="search").to_csv(out / "convergence.csv", index=False)
    with pytest.raises(InputError, match="convergence.csv: no column search"):
        design_report.build_design_report(out)


def test_a_semi_active_design_that_never_moves_its_current_is_called_passive(small):
    files = read_design(small[0])
    files.facts["chosen"] = {"controller": "stft", "current_a": 2.216}
    for spread, expected in ((0.0, "in effect a passive damper"), (1.25, "moves over up to 1.25 A")):
        files.comparators["max:current_range_a"] = spread
        assert expected in design_summary.still_current(files)


class _Drawn:
    """The figures a report module draws, kept instead of saved (each figure's axes, to read back)."""

    def __init__(self, monkeypatch, module):
        self.figures = []
        monkeypatch.setattr(module, "save_figure", self._keep)

    def _keep(self, fig, path):
        self.figures.append(fig)
        return path


def _lines(ax) -> dict:
    return {line.get_label(): line for line in ax.get_lines()}


def test_the_frequency_responses_are_drawn_per_system_and_their_peaks_named_from_frequency_peaks_csv(
    small, monkeypatch
):
    out, html = small
    files = read_design(out)
    curves, peaks = pd.read_csv(out / "frequency_responses.csv"), pd.read_csv(out / "frequency_peaks.csv")
    section = _section(html, "frequency-responses")
    displacement = peaks[peaks["output"] == "top_displacement"].set_index(["design", "system"])

    def peak(design, model):
        row = displacement.loc[(design, model)]
        return f"{row['peak_magnitude']:.3g} s^2 at {row['peak_hz']:.3g} Hz"

    designs = list(dict.fromkeys(peaks["design"]))
    tmds = [d for d in designs if d.startswith(("best passive TMD", "closed-form TMD"))]
    assert len(designs) == 6 and len(tmds) == 3  # every compared system's pendulum moved (the retuned TMD too)
    assert f"without a TMD {peak(designs[0], 'no_tmd')};" in section
    for design in designs:
        name = _words(design_labels.system_label(design))
        if design in tmds:  # its damper locked: its locked model alone
            assert (
                f"the {name} {peak(design, 'locked')};" in section or f"the {name} {peak(design, 'locked')}." in section
            )
        else:
            row = displacement.loc[(design, "mr_equivalent")]
            words = "equivalent-linear" if row["state"] == "slip" else "(its damper holds over the swing: as locked)"
            assert f"the {name} {peak(design, 'mr_equivalent')} {words}" in section
            # how it was linearised: the stroke and the current it was taken at, the swing against the yield
            assert f"the {name} at {row['stroke_mm']:.3g} mm and {row['current_a']:.3g} A, a swing of" in section
            assert f"{np.degrees(row['theta_amplitude_rad']):.3g} deg against its yield angle" in section
    assert (
        "The best passive TMD, the closed-form TMD and the closed-form TMD retuned to the softer building are passive "
        "TMDs, their dampers locked" in section
    )
    # the figure: a panel per system, the chosen first; in each the file's curves, a TMD without an MR model
    drawn = _Drawn(monkeypatch, design_response_figures)
    design_response_figures.frequency_figure(files, out / "frequency.png")
    panels = [ax for ax in drawn.figures[0].axes if ax.get_visible()]
    assert len(panels) == len(designs) and panels[0].get_title().startswith("chosen design, mu = ")
    assert all(ax.get_yscale() == "log" and ax.get_xscale() == "log" for ax in panels)
    order = ["chosen design", *(d for d in designs if d != "chosen design")]
    for ax, design in zip(panels, order, strict=True):
        lines = _lines(ax)
        models = {"no TMD": "no_tmd", "the damper locked": "locked", "the MR device equivalent-linear": "mr_equivalent"}
        if design in tmds:
            models = {"no TMD": "no_tmd", "the damper locked (a passive TMD)": "locked"}
        assert set(models) <= set(lines)
        assert ("the MR device equivalent-linear" in lines) == (design not in tmds)
        for label, model in models.items():
            mask = (curves["design"] == design) & (curves["system"] == model) & (curves["output"] == "top_displacement")
            curve = curves[mask].sort_values("frequency_hz")
            assert np.allclose(lines[label].get_ydata(), curve["magnitude"])
    # the peaks' table: the no-TMD building once, then each system's models
    table = design_practice.peaks_table(files)
    assert (
        list(table["model of the building"]).count("no TMD") == 1 and len(table) == 1 + 2 * 3 + 3
    )  # three MR devices (two models each), three TMDs


def test_a_search_whose_frequency_files_are_absent_says_so_and_still_draws_every_figure(tmp_path, config):
    out = write_output(tmp_path / "out", config)
    for name in ("frequency_responses.csv", "frequency_peaks.csv"):
        (out / name).unlink()
    page = design_report.build_design_report(out)
    html = page.read_text()
    assert "No frequency responses: no compared system&#x27;s pendulum moved" in _section(html, "frequency-responses")
    problems, checked = page_problems(page)
    assert not problems and checked["images"] == len(FIGURES)


def test_the_objectives_against_the_mass_ratio_are_drawn_from_mass_ratio_csv(small, monkeypatch):
    out, _ = small
    files = read_design(out)
    table = pd.read_csv(out / "mass_ratio.csv")
    facts = json.loads((out / "design_facts.json").read_text())
    design = pd.read_csv(out / "comparators.csv").query("set == 'design'").set_index("system")
    closed = table[table["system"] == "closed-form TMD"].sort_values("mu")
    assert list(closed["m_p"]) == list(CURVE)  # the writer's rows of the made-up closed-form TMDs
    drawn = _Drawn(monkeypatch, design_response_figures)
    design_response_figures.mass_ratio_figure(files, out / "mass.png")
    panels = drawn.figures[0].axes
    assert len(panels) == len(config_objectives(facts))
    for ax, spec in zip(panels, config_objectives(facts), strict=True):
        lines = _lines(ax)
        line = lines["closed-form TMD (Warburton)"]
        assert np.allclose(line.get_xdata(), closed["mu"]) and np.allclose(line.get_ydata(), closed[spec])
        # each mass bin's best feasible MR candidate, by its controller (all passive here)
        bins = table[table["system"] == "best MR candidate in the bin"]
        points = lines["best feasible MR candidate of its mass bin, passive"]
        assert len(bins) >= 1 and np.allclose(points.get_xdata(), bins["mu"])
        # the chosen design and the best passive TMD of its mass, at its mu, their design-motion values
        for name in ("chosen design", facts["baseline"]):
            mark = lines[design_labels.system_label(name)]
            assert list(mark.get_xdata()) == [facts["chosen_mass_ratio"]]
            assert list(mark.get_ydata()) == pytest.approx([design.loc[name, spec]])


def config_objectives(facts) -> list[str]:
    return list(facts["objectives"])


def test_the_papers_records_are_tabulated_from_records_csv(small, tmp_path, config):
    out, html = small
    files = read_design(out)
    records = pd.read_csv(out / "records.csv")
    assert set(records["record"]) == {RECORD}
    facts = json.loads((out / "design_facts.json").read_text())
    table = design_practice.records_table(files)
    levels = [lv.name for lv in config.levels]
    assert list(table["record"]) == [RECORD] * len(levels) and list(table["intensity level"]) == levels
    nominal = records[records["scenario"] == config.scenarios[0].name].set_index(["system", "level", "quantity"])
    for _, row in table.iterrows():
        for system, short in (("chosen design", "chosen design"), (facts["baseline"], "best passive TMD")):
            for quantity, words in (
                ("rms_disp_top", "5th-floor RMS displacement"),
                ("peak_drift", "largest peak inter-storey drift"),
            ):
                ratio = nominal.loc[(system, row["intensity level"], quantity), "value"]
                assert float(row[f"{short}: {words}, reduction [%]"]) == pytest.approx(100 * (1 - ratio), abs=0.05)
        stroke = nominal.loc[("chosen design", row["intensity level"], "pendulum_stroke_mm"), "value"]
        column = "chosen design: pendulum stroke (the mass's excursion in its frame) [mm]"
        assert float(row[column]) == pytest.approx(stroke, rel=5e-3)
    section = _section(html, "the-paper-s-records")
    assert "The paper&#x27;s 1 real record, held out (the search never saw them), in the nominal building" in section
    assert "<table" in section
    # a search without records: an empty records.csv, said so, no table
    out = write_output(tmp_path / "out", config, records=False)
    assert pd.read_csv(out / "records.csv").empty
    section = _section(design_report.build_design_report(out).read_text(), "the-paper-s-records")
    assert "The search had no real records (records.csv is empty)" in section and "<table" not in section


def test_the_controllers_asked_per_generation_are_counted_from_convergence_csv_and_a_dead_one_named(small):
    out, html = small
    convergence = pd.read_csv(out / "convergence.csv").query("search == 'design'")
    search = pd.read_csv(out / "search.csv").query("search == 'design'")
    for seed, rows in convergence.groupby("seed"):
        rows = rows.sort_values("generation")
        asked = search[search["seed"] == seed]
        for controller, words in (("passive", "passive"), ("amplitude_aware", "amplitude-aware")):
            counts = [
                int((asked["generation"].eq(g) & asked["controller"].eq(controller)).sum()) for g in rows["generation"]
            ]
            assert list(rows[f"asked {controller}"].astype(int)) == counts  # the writer's counts are the asked
            assert f"{words} {', '.join(map(str, counts))}" in html
        # the amplitude-aware candidate of generation 1 is the only one: it dies out
        assert f"the amplitude-aware controller died out in seed {seed} (asked none from generation 2 on)" in html
    assert "Controllers asked per generation by the MR search" in _section(html, "convergence")
    # the summary says whether each seed converged; the per-generation counts are the convergence section's
    assert "Controllers asked per generation" not in _section(html, "summary")
    assert (
        design_practice._died_out(3, [1, 2, 3], "stft", [0, 0, 0])
        == "seed 3 never asked the STFT (the paper's Eq. 24) controller"
    )
    assert design_practice._died_out(3, [1, 2, 3], "stft", [0, 0, 2]) == ""


def test_the_fronts_rank_correlation_is_said_in_one_sentence(small):
    out, html = small
    files = read_design(out)
    facts = files.facts
    o1, o2 = facts["objectives"]
    # the made-up front trades the two objectives alike on both motion sets: the same order
    assert facts["front_rank_correlation"] == pytest.approx({o1: 1.0, o2: 1.0})
    sentence = design_practice.rank_sentence(files)
    assert sentence.startswith("The held-out motions order the front as the design motions did (")
    assert "rho = 1.00 for the median 5th-floor RMS displacement" in sentence
    assert _words(sentence) in _section(html, "summary")
    files.facts["front_rank_correlation"] = {o1: 0.9, o2: 0.2}
    mixed = design_practice.rank_sentence(files)
    assert "did in the median 5th-floor RMS displacement (Spearman" in mixed and "one order: rho = 0.90)" in mixed
    assert "but not in the 90th-percentile largest peak inter-storey drift (rho = 0.20)" in mixed
    files.facts["front_rank_correlation"] = {o1: 0.1, o2: None}
    assert design_practice.rank_sentence(files).endswith("the front's order is within the motions' scatter.")
    files.facts["front_rank_correlation"] = {o1: None, o2: None}
    assert "too few to say" in design_practice.rank_sentence(files)


def test_the_practitioners_keys_are_words_and_the_run_says_the_store_and_the_baseline_size(small, config):
    out, html = small
    for spec in ("max:pendulum_stroke_mm", "max:damper_torque_nm", "max:coil_mean_power_w"):
        assert spec not in html and _words(design_labels.spec_label(spec)) in html
    assert design_labels.spec_label("max:damper_torque_nm") == "largest damper torque [N m]"
    run = design_tables.run_table(read_design(out)).set_index("item")["value"]
    assert run["evaluations in the store (every search, every motion set)"] == "60"
    baseline = f"population {config.baseline.population}, up to {config.baseline.generations} generations per seed"
    assert run["baseline search"] == baseline


def test_the_report_of_the_example_search_names_the_chosen_design_and_its_figures(design_run):
    code, log = design_run["job"].result(timeout=600)
    assert code == 0, log[-3000:]
    out = design_run["out"]
    page = out / "report" / "index.html"
    assert page.is_file() and f"report {page}" in log
    html = page.read_text()
    facts = json.loads((out / "design_facts.json").read_text())
    summary = _section(html, "summary")
    chosen = facts.get("chosen")
    if chosen is None:  # the example search found nothing feasible: the report must say so
        assert "No feasible design" in summary
    else:
        assert f"{chosen['controller']} controller, m_p = {chosen['m_p']:.4g} kg" in summary
        assert f"gear {int(chosen['N_S'])}/{int(chosen['N_R'])} teeth" in summary
        assert (out / "chosen.toml").is_file()
        assert _words(design_verdict.verdict_sentence(read_design(out))) in summary
    # the example's cap is below the stopping rule's least generations: every seed says so
    for search in facts["convergence"].values():
        for seed, outcome in search.items():
            assert f"seed {seed} {seed_outcome(outcome['generations'], outcome['converged'])}" in summary
    files = _figure_files(out, html)
    assert [f.stem for f in files] == sorted(FIGURES)
    assert all(f.is_file() for f in files)
    problems, checked = page_problems(page)
    assert not problems, problems
    assert checked["images"] == len(FIGURES) and checked["links"] >= 10


def test_a_cell_whose_system_failed_reads_not_available_in_the_verdict_tables():
    """design_facts.json holds null for a NaN difference and interval (a system that failed on the held-out set)."""
    cell = {"scenario": "nominal", "level": "design", "difference_pp": None, "interval_pp": [None, None]}
    cell |= {"ours_reduction_pct": None, "theirs_reduction_pct": 40.0, "seed_scatter_pp": 0.0, "finding": "worse"}
    facts = {"verdict": {"objectives": [{"spec": "p50:rms_disp_top", "seed_scatter_pp": 0.0, "cells": [cell]}]}}
    files = types.SimpleNamespace(facts=facts)
    grid = design_verdict.verdict_grid(files, "verdict")
    assert grid.iloc[0, 2] == "n/a (n/a): worse"
    assert design_verdict.verdict_table(files).iloc[0]["nan % interval [points]"] == "n/a"


def test_a_verdict_sentence_counts_the_cells_of_a_common_finding_and_says_a_small_difference_is_small():
    def cell(level, difference, finding):
        return {"scenario": "nominal", "level": level, "difference_pp": difference, "finding": finding}

    levels = ("a", "b", "c", "d", "e")
    cells = [cell(lv, 0.1, "equivalent") for lv in levels] + [cell("f", 0.9, "better")]
    objectives = [{"spec": "p50:rms_disp_top", "seed_scatter_pp": 0.5, "cells": cells}]
    facts = {"verdict": {"against": "best passive TMD", "equivalence_margin_pp": 2.0, "objectives": objectives}}
    files = types.SimpleNamespace(facts=facts, chosen={"m_p": 1.0})
    sentence = design_verdict.verdict_sentence(files)
    # five equivalent cells are counted, not listed; the one better cell is named with its difference
    median = "the median 5th-floor RMS displacement"
    assert f"equivalent (within +-2 points, the seed scatter too) in {median} in 5 of its 6 cells" in sentence
    assert (
        f"better beyond the scatter in {median} at the f level in the nominal building (+0.9 points, inside the "
        "margin)" in sentence
    )


def test_seeds_whose_fronts_end_far_apart_are_said_to_be_so():
    """The stopping rule is a seed's own: where the seeds' last hypervolumes lie more than SEED_GAP apart, the report
    says the rule does not mean they found one front (the soft example: 0.0184 against 0.0275)."""
    from types import SimpleNamespace

    def files(last):
        rows = [
            {"search": "design", "seed": seed, "generation": g, "hypervolume": value * g / 3}
            for seed, value in enumerate(last, start=1)
            for g in (1, 2, 3)
        ]
        return SimpleNamespace(convergence=pd.DataFrame(rows))

    apart = design_convergence.seed_spread_sentence(files([0.0184, 0.0275, 0.0249]))
    assert "the MR search 0.0184-0.0275 (the lowest 33 % below)" in apart and "stopped improving" in apart
    close = design_convergence.seed_spread_sentence(files([0.2157, 0.2150, 0.2150]))
    assert "the lowest 0 % below" in close and "stopped improving" not in close
    assert design_convergence.seed_spread_sentence(files([0.1])) == ""  # one seed: nothing to compare


def test_a_design_file_without_a_declared_column_is_refused_at_its_writer(tmp_path):
    """The writer checks each file against the declaration the report reads it by: a table that lost a column fails
    where it is written, and no file (not even half of one) is left."""
    from mrptmd.validation.result_files import DESIGN_FILES, UndeclaredColumns, write_design_file

    declared = DESIGN_FILES["pareto.csv"]
    whole = pd.DataFrame([dict.fromkeys(declared, 1)])
    assert write_design_file(tmp_path, "pareto.csv", whole).read_text().splitlines()[0] == ",".join(declared)
    (tmp_path / "sub").mkdir()
    with pytest.raises(UndeclaredColumns, match="pareto.csv: the table to write has no column key"):
        write_design_file(tmp_path / "sub", "pareto.csv", whole.drop(columns="key"))
    assert list((tmp_path / "sub").iterdir()) == []
