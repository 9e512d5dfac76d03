"""The device study on coarse grids and the report built from its files (the session's `validate --quick` run)."""

import json

import pandas as pd
import pytest

from mrptmd.reports.build import build_report
from mrptmd.validation.published.registry import CHECK_COLUMNS


@pytest.fixture(scope="module")
def built(quick_validate):
    code, output = quick_validate["complete"].result(timeout=300)
    assert code == 0, output[-2000:]
    out = quick_validate["out"]
    return out, out / "report" / "index.html", out / "report" / "report.md"


def test_results_files_have_the_documented_columns(built):
    root, _, _ = built
    results = root / "results"
    checks = pd.read_csv(results / "checks.csv")
    assert tuple(checks.columns) == CHECK_COLUMNS
    resonance = pd.read_csv(results / "resonance.csv")
    assert list(resonance.columns) == ["current_A", "definition", "resonance_hz", "peak_transmissibility"]
    assert set(resonance["definition"]) == {"relative", "absolute"}
    for name in (
        "sweep.csv",
        "fits_synthetic.csv",
        "agreement.csv",
        "core_agreement.csv",
        "amplitude_map.csv",
        "amplitude_df_map.csv",
        "current_law.csv",
        "linear_modes.csv",
        "df_resonance.csv",
        "parameters.csv",
        "timing.json",
    ):
        assert (results / name).exists(), name
    core = pd.read_csv(results / "core_agreement.csv")
    assert set(core["coupling"]) == {"rigid", "finite"}
    assert (core["absolute_diff_pct"] < 0.1).all() and (core["relative_diff_pct"] < 0.1).all()
    equations = json.loads((results / "equations.json").read_text())
    assert any(e["equation"] == "Eq. 15" and not e["agrees"] for e in equations)


def _restated_verdict(published: float, reproduced: float, tolerance: str, unit: str) -> str:
    """The verdict read back from the tolerance column as printed: '±x unit', '±x %' or '< x'."""
    if tolerance.startswith("< "):
        ok = reproduced < float(tolerance[2:])
    else:
        assert tolerance.startswith("±"), tolerance
        number, tolerance_unit = tolerance[1:].split(" ", 1)
        if tolerance_unit == "%":
            ok = abs(reproduced - published) <= float(number) / 100 * abs(published)
        else:
            assert tolerance_unit == unit, (tolerance, unit)
            ok = abs(reproduced - published) <= float(number)
    return "pass" if ok else "fail"


def test_every_verdict_follows_from_its_published_reproduced_and_tolerance_columns(built):
    root, _, _ = built
    checks = pd.read_csv(root / "results" / "checks.csv").set_index("id")
    assert checks.index.is_unique and set(checks["verdict"]) == {"pass", "fail"}
    for check_id, row in checks.iterrows():
        restated = _restated_verdict(row.published, row.reproduced, row.tolerance, row.unit)
        assert row.verdict == restated, (check_id, row.published, row.reproduced, row.tolerance)
    # Rows whose verdict is known by hand: the 3 A inner-gap flux is 0.044 T (3.7 %) below the FEM value, far
    # outside +-0.0005 T; Eq. 24 at its own 4.6 Hz saturation gives 2.66 A, not 3 A; the peak at 0.5 A is below 1.
    assert checks.loc["flux_inner_3A", "tolerance"] == "±0.0005 T" and checks.loc["flux_inner_3A", "verdict"] == "fail"
    assert checks.loc["eq24_upper_limit", "tolerance"] == "±0.05 A"
    assert checks.loc["eq24_upper_limit", "verdict"] == "fail"
    drop = checks.loc["peak_drop_0p5A"]
    assert drop["tolerance"] == "< 1" and drop["reproduced"] < 1 and drop["verdict"] == "pass"


def test_point_values_disagree_by_the_stated_amounts(built):
    root, _, _ = built
    checks = pd.read_csv(root / "results" / "checks.csv").set_index("id")
    assert checks.loc["flux_inner_3A", "reproduced"] == pytest.approx(1.1403, abs=1e-4)
    assert checks.loc["flux_outer_3A", "reproduced"] == pytest.approx(0.6468, abs=1e-4)
    assert checks.loc["eq24_lower_limit", "reproduced"] == pytest.approx(0.2128, abs=1e-3)
    assert checks.loc["eq24_upper_limit", "reproduced"] == pytest.approx(2.6579, abs=1e-3)
    notes = pd.read_csv(root / "results" / "check_notes.csv").set_index("id")
    assert "-3.7 %" in notes.loc["flux_inner_3A", "note"]


def test_report_embeds_figures_and_lists_every_check(built):
    root, html, md = built
    text = html.read_text()
    assert text.count("data:image/png;base64,") >= 6
    assert "<script" not in text and 'class="eq"' in text  # self-contained: equations typeset offline
    checks = pd.read_csv(root / "results" / "checks.csv")
    for check_id in checks["id"]:
        assert check_id in text and check_id in md.read_text()
    passed = int((checks["verdict"] == "pass").sum())  # counted here from the checks, not taken from facts.json
    assert f"{passed} of {len(checks)} checks" in text
    for figure in (root / "report" / "figures").glob("*.png"):
        assert f"figures/{figure.name}" in md.read_text()


def test_report_without_records_says_how_to_supply_them(built):
    _, html, md = built
    for text in (html.read_text(), md.read_text()):
        assert "Needs the records:" in text and "MRPTMD_RECORDS" in text and "mrptmd records fetch" in text


def test_report_refuses_missing_results(tmp_path):
    (tmp_path / "facts.json").write_text("{}")
    with pytest.raises(FileNotFoundError, match="run `mrptmd validate`"):
        build_report(tmp_path, tmp_path / "report", log=lambda *_: None)


def test_the_same_inputs_give_byte_identical_csvs(built, prose_runs):
    """The quick device study in a fresh process of its own writes the CSVs `validate --quick` wrote, byte for
    byte (without records, `validate` writes the device study's files and the synthetic building study's)."""
    root, *_ = built
    code, output = prose_runs["nominal"].result(timeout=300)
    assert code == 0, output[-2000:]
    first = {p.name: p.read_bytes() for p in (root / "results").glob("*.csv")}
    again = {p.name: p.read_bytes() for p in prose_runs["nominal"].out.glob("*.csv")}
    assert sorted(set(first) - set(again)) == ["synthetic_tables.csv"] and len(again) > 10
    first = {name: content for name, content in first.items() if name in again}
    for name in first:
        assert first[name] == again[name], name


def test_without_records_the_building_study_runs_on_synthetic_motions_marked_as_such(built):
    root, _, md = built
    tables = pd.read_csv(root / "results" / "synthetic_tables.csv")
    assert set(tables["record"]) == {"synthetic_firm", "synthetic_soft"} and len(tables) == 2 * 4 * 5
    assert (tables[["passive_off", "passive_on", "semi_active"]] > 0).all().all()
    text = md.read_text()
    assert "ran on the project's seeded synthetic motions" in text and "Needs the records:" in text
    assert "Not run: the seismic study needs the earthquake records" not in text


def test_a_newcomer_s_run_says_what_its_counts_are_of_and_how_to_get_the_records(quick_validate):
    code, output = quick_validate["complete"].result(timeout=300)
    assert code == 0, output[-2000:]
    facts = json.loads((quick_validate["out"] / "results" / "facts.json").read_text())
    internal = facts["checks_paper_internal"]
    line = next(line for line in output.splitlines() if "device study:" in line)
    assert f"{internal['passed']}/{internal['made']} the paper against itself" in line, line
    skipped = next(line for line in output.splitlines() if "seismic study skipped" in line)
    assert "`mrptmd records fetch` downloads them" in skipped, skipped
