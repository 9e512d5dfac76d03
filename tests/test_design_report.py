"""The design search's report (``mrptmd design``, reports/design_report.py), built from small output folders.

The folders are written here in the exact formats `mrptmd design` writes (the columns of a real run's files), no
search is run; the last test reads the report of the real small example search (the ``design_run`` background
job). The numbers the report states are checked against the files they come from, computed here independently.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from report_links import page_problems

from mrptmd.cli import main
from mrptmd.errors import InputError, MissingInputError
from mrptmd.reports import design_report

VARIABLES = ("m_p", "l_p", "k_t", "r_i", "w_i", "r_o", "w_o", "N_S", "N_R", "current_a")
REPORTED = (
    "p50:rms_disp_top",
    "p90:rms_disp_top",
    "p50:peak_drift",
    "p90:peak_drift",
    "p50:peak_acc",
    "p90:peak_acc",
    "max:pendulum_angle_deg",
    "max:peak_current_a",
)
CONSTRAINTS = {"max:pendulum_angle_deg": 30.0}
DESCRIPTIONS = {
    "p50:rms_disp_top": "median 5th-floor RMS displacement over no TMD",
    "p90:peak_drift": "90th percentile largest peak inter-storey drift ratio over no TMD",
    "p90:rms_disp_top": "90th percentile 5th-floor RMS displacement over no TMD",
}
PAPER = {"m_p": 1.75, "l_p": 0.07, "k_t": 1.67, "r_i": 0.015, "w_i": 0.01, "r_o": 0.02, "w_o": 0.014}
PAPER.update({"N_S": 9.0, "N_R": 41.0})
CHOSEN = {**PAPER, "m_p": 2.4, "l_p": 0.09, "k_t": 2.2, "N_S": 19.0, "controller": "amplitude_aware", "current_a": 2.3}
TMD = "passive TMD, 2.4 kg"
SYSTEMS = ("chosen design", "paper device, STFT (Eq. 24)", "paper device, passive-on 1.8 A", TMD)
FIGURES = ("front", "resonance_maps", "floor_profiles", "fragility", "paper_choices", "convergence")
MOTIONS = ("firm_003.txt", "firm_004.txt", "firm_005.txt", "firm_006.txt")
FACTORS = (0.5, 1.0, 2.0)
THRESHOLD = 0.004
ROOT = Path(__file__).resolve().parents[1]


def _specs(objectives) -> list[str]:
    return list(dict.fromkeys([*objectives, *CONSTRAINTS, *REPORTED]))


def _ratios(base: float, k: int = 0) -> dict[str, float]:
    """Every spec's value of one system: ratios about ``base`` (90th percentiles above medians), the angle, the
    current."""
    values = {}
    for spec in REPORTED:
        statistic, _, quantity = spec.partition(":")
        if quantity in ("pendulum_angle_deg", "peak_current_a"):
            values[spec] = 10.0 + k if quantity == "pendulum_angle_deg" else 2.0
        else:
            values[spec] = base + 0.013 * k + (0.117 if statistic == "p90" else 0.0) + 0.031 * len(quantity) / 10
    return values


def _system_variables(name: str) -> dict:
    if name == "chosen design":
        return dict(CHOSEN)
    if name.startswith("passive TMD"):
        return {**{n: np.nan for n in ("r_i", "w_i", "r_o", "w_o")}, "m_p": 2.4, "l_p": 0.09, "k_t": 0.28}
    controller = "eq24" if "STFT" in name else "passive"
    return {**PAPER, "controller": controller, "current_a": 3.0 if controller == "eq24" else 1.8}


def _row_variables(variables: dict) -> dict:
    out = {"controller": variables.get("controller", "passive")}
    out.update({n: variables.get(n, np.nan) for n in VARIABLES})
    if "N_S" not in variables:
        out.update({"N_S": 9.0, "N_R": 41.0, "current_a": 0.0})
    return out


def write_output(
    folder: Path,
    objectives=("p50:rms_disp_top", "p90:peak_drift"),
    feasible: bool = True,
    failures: int = 1,
) -> Path:
    """A design search's output folder in `mrptmd design`'s formats: 3 generations of 4 candidates, a front of 3
    (none when not ``feasible``), the comparators, the paper's choices, the verification and the maps."""
    folder.mkdir(parents=True, exist_ok=True)
    objectives = list(objectives)
    specs = _specs(objectives)
    rng = np.random.default_rng(7)
    # search.csv: 12 candidates, ``failures`` of them failed (no values), some infeasible
    rows = []
    for k in range(12):
        failed = k < failures
        ok_feasible = feasible and k % 3 != 1
        values = {s: np.nan if failed else float(0.5 + 0.4 * rng.random()) for s in [*objectives, *CONSTRAINTS]}
        rows.append(
            {
                "generation": 1 + k // 4,
                **_row_variables({**CHOSEN, "m_p": 1.5 + 0.1 * k, "controller": ("passive", "amplitude_aware")[k % 2]}),
                **values,
                "geometry_violation_m": -0.001 if ok_feasible else 0.002,
                "feasible": bool(ok_feasible and not failed),
                "status": "failed" if failed else "ok",
                "reason": "DivergedError: the step diverged" if failed else np.nan,
                "seconds": 0.5,
                "key": f"key{k:02d}",
            }
        )
    search = pd.DataFrame(rows)
    search.to_csv(folder / "search.csv", index=False)
    # pareto.csv: three of the feasible candidates, the middle one chosen
    members = search[search["feasible"]].iloc[:3] if feasible else search.iloc[:0]
    pareto_rows = []
    for m, (_, candidate) in enumerate(members.iterrows()):
        design = {**_ratios(0.55, m), **{s: candidate[s] for s in objectives if s in candidate}}
        held = _ratios(0.5, m)
        pareto_rows.append(
            {
                "member": m,
                "chosen": m == 1,
                **{c: candidate[c] for c in ("controller", *VARIABLES)},
                "tuning_0a_hz": 1.5,
                "tuning_3a_hz": 3.0,
                **{f"design {s}": design.get(s, 5.0) for s in specs},
                **{f"held_out {s}": held.get(s, 5.0) for s in specs},
                "key": candidate["key"],
            }
        )
    pd.DataFrame(pareto_rows).to_csv(folder / "pareto.csv", index=False)
    # comparators.csv: the systems on both sets
    systems = SYSTEMS if feasible else SYSTEMS[1:]
    bases = {"chosen design": 0.47, "paper device, STFT (Eq. 24)": 0.96, "paper device, passive-on 1.8 A": 0.97}
    comparator_rows = []
    for set_name in ("design", "held_out"):
        for k, name in enumerate(systems):
            values = _ratios(bases.get(name, 0.41) + (0.04 if set_name == "design" else 0.0), k)
            comparator_rows.append(
                {
                    "system": name,
                    "set": set_name,
                    "status": "ok",
                    **_row_variables(_system_variables(name)),
                    **{s: values.get(s, 2.4) for s in specs},
                }
            )
    pd.DataFrame(comparator_rows).to_csv(folder / "comparators.csv", index=False)
    # paper_choices.csv: the passive current and the spring, varied
    choice_rows = []
    for sweep, grid, controller in (
        ("passive current", (0.0, 0.6, 1.2, 1.8, 2.4, 3.0), "passive"),
        ("spring (amplitude_aware)", tuple(1.67 * f for f in (0.5, 0.75, 1.0, 1.5, 2.0, 3.0)), "amplitude_aware"),
    ):
        for k, value in enumerate(grid):
            values = _ratios(0.6 + 0.05 * k)
            choice_rows.append(
                {
                    "sweep": sweep,
                    "value": value,
                    "controller": controller,
                    "status": "ok",
                    **{s: values.get(s, 1.75) for s in specs},
                }
            )
    pd.DataFrame(choice_rows).to_csv(folder / "paper_choices.csv", index=False)
    # verification.parquet: per system, factor and motion, the per-motion quantities (floor 0) and floor profiles
    names = [*systems, "no TMD"]
    rows = []
    for s, name in enumerate(names):
        for factor in FACTORS:
            for m, motion in enumerate(MOTIONS):
                pga = 0.32 * factor * (1 + 0.1 * m)
                if name != "no TMD":
                    rows += [(name, factor, motion, pga, q, 0.0, 0.5) for q in ("rms_disp_top", "peak_drift")]
                for floor in range(1, 6):
                    level = (1 + 0.2 * s) * factor * (1 + 0.05 * m)
                    rows.append((name, factor, motion, pga, "peak_disp_mm", float(floor), level * floor))
                    rows.append((name, factor, motion, pga, "peak_acc_g", float(floor), 0.1 * level + 0.01 * floor))
                    rows.append((name, factor, motion, pga, "peak_drift_ratio", float(floor), 0.0035 * level / floor))
    columns = ["system", "factor", "motion", "pga_g", "quantity", "floor", "value"]
    pd.DataFrame(rows, columns=columns).to_parquet(folder / "verification.parquet", index=False)
    # maps.csv: the paper's device and (when chosen) the chosen design
    rows = []
    for name in ("paper device", "chosen design") if feasible else ("paper device",):
        for current in (0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0):
            for amplitude in (1.0, 2.0, 5.0, 10.0, 20.0):
                for definition in ("absolute", "relative"):
                    hz = (3.0 + current) / amplitude**0.2 + (0.5 if definition == "relative" else 0.0)
                    rows.append((name, current, amplitude, definition, round(hz, 2), 1.4, 0.01))
    columns = ["system", "current_A", "amplitude_mm", "definition", "resonance_hz", "peak_transmissibility"]
    pd.DataFrame(rows, columns=[*columns, "pendulum_angle_rad"]).to_csv(folder / "maps.csv", index=False)
    # design_facts.json and chosen.toml
    history = [
        {
            "generation": g,
            "evaluated": 4,
            "run": 4,
            "stored": 0,
            "failed": int(g == 1) * failures,
            "feasible_so_far": 2 * g if feasible else 0,
            "front_size": g if feasible else 0,
            "seconds": 1.0,
            **{f"best {s}": (0.6 - 0.02 * g if feasible else None) for s in objectives},
        }
        for g in (1, 2, 3)
    ]
    facts = {
        "asked": 12,
        "building_first_mode_hz": 4.2179,
        "choose": "knee",
        "config": "examples/design.toml",
        "constraints": CONSTRAINTS,
        "controllers": ["passive", "amplitude_aware"],
        "drift_threshold": THRESHOLD,
        "evaluation_seconds": 50.0,
        "evaluations_run": 44,
        "evaluations_stored": 4,
        "failed": failures,
        "failure_reasons": {"DivergedError: the step diverged": failures} if failures else {},
        "fragility_scales": list(FACTORS),
        "front_activity": {"max:pendulum_angle_deg": 1 / 3, "m_p upper": 2 / 3} if feasible else {},
        "front_size": len(pareto_rows),
        "generation_history": history,
        "generations": 3,
        "motions": {"design": 3, "held_out": len(MOTIONS)},
        "objectives": {s: DESCRIPTIONS.get(s, s) for s in objectives},
        "passive_tmd_tuning": {"f_1_hz": 4.438, "f_tmd_hz": 4.0084, "mu": 0.1474, "zeta_tmd": 0.1822},
        "population": 4,
        "records": None,
        "records_set": "held_out",
        "seconds": 70.8,
        "seed": 1,
        "sites": ["firm"],
        "unique": 12,
    }
    if feasible:
        facts["chosen"] = dict(CHOSEN)
        facts["chosen_active"] = {
            "bounds": [{"bound": "upper", "limit": 2.5, "value": 2.4, "variable": "m_p"}],
            "constraints": [{"constraint": "max:pendulum_angle_deg", "limit": 30.0, "value": 29.8}],
        }
        facts["chosen_objectives_design"] = {s: 0.58 for s in objectives}
        facts["chosen_constraints"] = [
            {
                "constraint": "max:pendulum_angle_deg",
                "limit": 30.0,
                "design": 29.8,
                "held_out": 31.2,
                "held_out_met": False,
            }
        ]
        (folder / "chosen.toml").write_text("[device]\nm_p = 2.4\nl_p = 0.09\n")
    (folder / "design_facts.json").write_text(json.dumps(facts, indent=1, sort_keys=True) + "\n")
    return folder


def _reduction(ratio: float) -> str:
    """The report's wording of a reduction, written out here: 100 (1 - ratio) %, one decimal."""
    return f"{100 * (1 - ratio):.1f} %"


def _summary(html: str) -> str:
    """The summary section's text: from its heading to the next section's."""
    start = html.index('<h2 id="summary">')
    return html[start : html.index("<h2", start + 5)]


def _check_summary_numbers(out: Path, html: str) -> int:
    """Every system's median and 90th-percentile reductions on the held-out motions in the summary, each 1 - its
    ratio in comparators.csv; returns how many were found."""
    summary = _summary(html)
    held = pd.read_csv(out / "comparators.csv").query("set == 'held_out'")
    found = 0
    for quantity in ("rms_disp_top", "peak_drift", "peak_acc"):
        for _, row in held.iterrows():
            name = row["system"].replace("paper device, ", "paper&#x27;s device, ")
            expected = f"{name} {_reduction(row[f'p50:{quantity}'])} / {_reduction(row[f'p90:{quantity}'])}"
            assert expected in summary, (expected, summary)
            found += 1
    return found


def _figure_files(out: Path, html: str) -> list[Path]:
    names = sorted(set(re.findall(r"figures/[\w-]+\.png", html)))
    return [out / "report" / name for name in names]


def test_the_report_of_a_small_search_states_its_numbers_from_the_files(tmp_path):
    out = write_output(tmp_path / "out")
    page = design_report.build_design_report(out)
    assert page == out / "report" / "index.html"
    html = page.read_text()
    # the summary first: contents, then the summary, then the first figure
    assert html.index("Contents") < html.index('<h2 id="summary">') < html.index("<figure>")
    assert _check_summary_numbers(out, html) == 12
    summary = _summary(html)
    assert "3 feasible non-dominated designs" in summary
    assert "7 of the candidates asked were feasible, 4 infeasible and 1 failed" in summary
    assert "amplitude_aware controller, m_p = 2.4 kg, l_p = 0.09 m, k_t = 2.2 N m/rad" in summary
    assert "gear 19/41 teeth" in summary and "current ceiling 2.3 A" in summary
    # what holds the chosen design back, and the front, from the facts
    assert "max:pendulum_angle_deg &lt;= 30 (value 29.8)" in summary
    # a limit met on the design motions and missed on the held-out ones is said, not hidden
    assert "constraints (1 of 1 not met on the held-out motions)" in summary
    assert "29.8 on the design motions, 31.2 on the held-out ones (not met)" in summary
    assert "m_p at its upper bound 2.5 (value 2.4)" in summary
    assert "m_p upper 67 %; max:pendulum_angle_deg 33 %" in summary
    # the chosen design beats the paper's device everywhere and the passive TMD nowhere (the ratios above)
    assert "6 of 6 against the paper&#x27;s device, STFT (Eq. 24)" in summary
    assert f"0 of 6 against the {TMD}" in summary
    # every figure drawn, embedded and decodable, and its file named in its caption
    problems, checked = page_problems(page)
    assert not problems, problems
    assert checked["images"] == len(FIGURES)
    files = _figure_files(out, html)
    assert [f.stem for f in files] == sorted(FIGURES)
    assert all(f.is_file() and f.stat().st_size > 10_000 for f in files)
    # the long tables folded, the short ones not; the failures and the passive TMD's tuning
    assert "<summary>The Pareto set: 3 members" in html and "<summary>search.csv: 12 candidates asked" in html
    assert "DivergedError: the step diverged" in html and "1 evaluation failed" in html
    assert "0.1474" in html and "4.008" in html
    markdown = (out / "report" / "report.md").read_text()
    assert all((out / "report" / link).is_file() for link in re.findall(r"\]\((figures/[\w-]+\.png)\)", markdown))


def test_the_fragility_share_counts_motions_whose_largest_drift_over_the_floors_exceeds_the_threshold():
    rows = []
    largest = {"a": 0.003, "b": 0.005, "c": 0.0041, "d": 0.002}  # two of four above 0.004
    for motion, pga in zip(largest, (0.1, 0.2, 0.3, 0.5), strict=True):
        for floor in (1, 2, 3):
            value = largest[motion] * (1.0 if floor == 2 else 0.5)  # the largest on floor 2
            rows.append(("x", 1.0, motion, pga, "peak_drift_ratio", float(floor), value))
        rows.append(("x", 1.0, motion, pga, "peak_drift_ratio", 0.0, 1.0))  # floor 0: not a storey, not counted
        rows.append(("x", 1.0, motion, pga, "peak_drift", 0.0, 9.0))  # another quantity
    frame = pd.DataFrame(rows, columns=["system", "factor", "motion", "pga_g", "quantity", "floor", "value"])
    curves = design_report.fragility(frame, 0.004)
    assert len(curves) == 1
    row = curves.iloc[0]
    assert row["motions"] == 4 and row["exceeding"] == 2 and row["share_exceeding"] == 0.5
    assert row["pga_g"] == pytest.approx(0.25)  # the median of the four scaled PGAs
    assert design_report.fragility(frame, 0.006)["share_exceeding"].iloc[0] == 0.0


def test_the_floor_profiles_are_medians_at_factor_one_over_the_floors_above_the_ground(tmp_path):
    out = write_output(tmp_path / "out")
    verification = pd.read_parquet(out / "verification.parquet")
    profiles = design_report.floor_profiles(verification)
    assert set(profiles["floor"]) == {1.0, 2.0, 3.0, 4.0, 5.0}
    assert set(profiles["system"]) == {*SYSTEMS, "no TMD"}
    cell = profiles.query("system == 'no TMD' and quantity == 'peak_disp_mm' and floor == 3.0").iloc[0]
    s = len(SYSTEMS)  # the no-TMD building's level in write_output
    expected = np.median([(1 + 0.2 * s) * 1.0 * (1 + 0.05 * m) * 3 for m in range(len(MOTIONS))])
    assert cell["median"] == pytest.approx(expected) and cell["motions"] == len(MOTIONS)
    # the fragility of the same folder: the no-TMD building's largest drift 0.0035 x 1.8 at factor 1 > 0.004
    curves = design_report.fragility(verification, THRESHOLD)
    assert curves.query("system == 'no TMD' and factor == 1.0")["share_exceeding"].iloc[0] == 1.0
    assert curves.query("system == 'chosen design' and factor == 0.5")["share_exceeding"].iloc[0] == 0.0
    assert list(dict.fromkeys(curves["system"])) == [*SYSTEMS, "no TMD"]  # the chosen first, no TMD last


def test_a_search_without_a_feasible_design_says_so_and_draws_what_there_is(tmp_path):
    out = write_output(tmp_path / "out", feasible=False, failures=3)
    assert (out / "pareto.csv").read_text() == "\n"  # as pandas writes a table of no rows and no columns
    assert not (out / "chosen.toml").exists()
    html = design_report.build_design_report(out).read_text()
    summary = _summary(html)
    assert "No feasible design" in summary and "no chosen.toml" in summary
    assert "0 of the candidates asked were feasible, 9 infeasible and 3 failed" in summary
    assert "The Pareto set is empty" in html
    assert _check_summary_numbers(out, html) == 9  # the paper's device and the passive TMD are still compared
    assert "the chosen design&#x27;s reduction" not in summary
    problems, checked = page_problems(out / "report" / "index.html")
    assert not problems and checked["images"] == len(FIGURES)
    assert all(f.is_file() for f in _figure_files(out, html))


def test_a_search_of_one_objective_draws_it_against_the_generation(tmp_path):
    out = write_output(tmp_path / "out", objectives=("p90:rms_disp_top",), failures=0)
    html = design_report.build_design_report(out).read_text()
    assert "its objective p90:rms_disp_top against its generation" in html
    assert "No evaluation failed." in html
    assert _check_summary_numbers(out, html) == 12
    problems, checked = page_problems(out / "report" / "index.html")
    assert not problems and checked["images"] == len(FIGURES)


def test_a_missing_or_unreadable_file_is_an_input_error_naming_it(tmp_path, capsys):
    with pytest.raises(MissingInputError, match="no such folder.*run `mrptmd design"):
        design_report.build_design_report(tmp_path / "nowhere")
    out = write_output(tmp_path / "out")
    (out / "verification.parquet").unlink()
    with pytest.raises(MissingInputError) as caught:
        design_report.build_design_report(out)
    assert str(out / "verification.parquet") in str(caught.value) and "run `mrptmd design" in str(caught.value)
    assert not (out / "report" / "index.html").exists()
    # through the command line: bad input, exit 2, one line naming the file
    code = main(["design", "--config", str(ROOT / "examples" / "design.toml"), "--report", "--out", str(out)])
    assert code == 2 and "verification.parquet is missing" in capsys.readouterr().err
    write_output(out)
    (out / "design_facts.json").write_text("{ not json")
    with pytest.raises(InputError, match="design_facts.json: cannot be read"):
        design_report.build_design_report(out)
    write_output(out)
    pd.read_csv(out / "comparators.csv").drop(columns="set").to_csv(out / "comparators.csv", index=False)
    with pytest.raises(InputError, match="comparators.csv: no column set"):
        design_report.build_design_report(out)


def test_the_report_of_the_example_search_names_the_chosen_design_and_its_figures(design_run):
    code, log = design_run["job"].result(timeout=600)
    assert code == 0, log[-3000:]
    out = design_run["out"]
    page = out / "report" / "index.html"
    assert page.is_file() and f"report {page}" in log
    html = page.read_text()
    facts = json.loads((out / "design_facts.json").read_text())
    chosen = facts.get("chosen")
    if chosen is None:  # the example search found nothing feasible: the report must say so
        assert "No feasible design" in _summary(html)
    else:
        summary = _summary(html)
        assert f"{chosen['controller']} controller, m_p = {chosen['m_p']:.4g} kg" in summary
        assert f"gear {int(chosen['N_S'])}/{int(chosen['N_R'])} teeth" in summary
        assert (out / "chosen.toml").is_file()
    assert _check_summary_numbers(out, html) >= 9
    files = _figure_files(out, html)
    assert [f.stem for f in files] == sorted(FIGURES)
    assert all(f.is_file() for f in files)
    problems, checked = page_problems(page)
    assert not problems, problems
    assert checked["images"] == len(FIGURES) and checked["links"] >= 10


def test_a_semi_active_design_that_never_moves_its_current_is_called_passive():
    empty = pd.DataFrame()
    facts = {"chosen": {"controller": "stft", "current_a": 2.216}}
    for spread, expected in ((0.0, "in effect a passive damper"), (1.25, "moves over up to 1.25 A")):
        comparators = pd.DataFrame([{"system": "chosen design", "set": "held_out", "max:current_range_a": spread}])
        files = design_report.DesignFiles(Path("."), facts, empty, empty, comparators, empty, empty, empty, None)
        assert expected in design_report.still_current(files)
