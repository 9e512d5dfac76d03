"""The device study on coarse grids and the report built from its files."""

import json

import pandas as pd
import pytest

from mrptmd.reports.build import build_report
from mrptmd.validation.published.registry import CHECK_COLUMNS, verdict
from mrptmd.validation.studies.device_study import DeviceStudyConfig, run_device_study


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    root = tmp_path_factory.mktemp("validate")
    facts = run_device_study(root / "results", DeviceStudyConfig.quick(), log=lambda *_: None)
    html, md = build_report(root / "results", root / "report", log=lambda *_: None)
    return root, facts, html, md


def test_results_files_have_the_documented_columns(built):
    root, _, _, _ = built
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


def test_every_verdict_follows_from_its_numbers(built):
    root, _, _, _ = built
    from mrptmd.validation.published.registry import load_published

    published = load_published()
    checks = pd.read_csv(root / "results" / "checks.csv")
    for row in checks.itertuples(index=False):
        base = published.get(row.id) or published.get(row.id.rsplit("_", 1)[0])
        if base is None:  # Eq. 24 read backwards: +-0.1 Hz
            expected = verdict(row.published, row.reproduced, 0.1, "abs")
        else:
            expected = verdict(row.published, row.reproduced, base.tolerance, base.comparison)
        assert row.verdict == expected, row.id


def test_point_values_disagree_by_the_stated_amounts(built):
    root, _, _, _ = built
    checks = pd.read_csv(root / "results" / "checks.csv").set_index("id")
    assert checks.loc["flux_inner_3A", "reproduced"] == pytest.approx(1.1403, abs=1e-4)
    assert checks.loc["flux_outer_3A", "reproduced"] == pytest.approx(0.6468, abs=1e-4)
    assert checks.loc["eq24_lower_limit", "reproduced"] == pytest.approx(0.2128, abs=1e-3)
    assert checks.loc["eq24_upper_limit", "reproduced"] == pytest.approx(2.6579, abs=1e-3)
    notes = pd.read_csv(root / "results" / "check_notes.csv").set_index("id")
    assert "-3.7 %" in notes.loc["flux_inner_3A", "note"]


def test_report_embeds_figures_and_lists_every_check(built):
    root, facts, html, md = built
    text = html.read_text()
    assert text.count("data:image/png;base64,") >= 6
    assert "<script" not in text and 'class="eq"' in text  # self-contained: equations typeset offline
    checks = pd.read_csv(root / "results" / "checks.csv")
    for check_id in checks["id"]:
        assert check_id in text and check_id in md.read_text()
    assert f"{facts['checks_passed']} of {facts['checks_total']} checks" in text
    for figure in (root / "report" / "figures").glob("*.png"):
        assert f"figures/{figure.name}" in md.read_text()


def test_report_without_records_says_how_to_supply_them(built):
    _, _, html, md = built
    for text in (html.read_text(), md.read_text()):
        assert "needs the earthquake records" in text and "MRPTMD_RECORDS" in text


def test_report_refuses_missing_results(tmp_path):
    (tmp_path / "facts.json").write_text("{}")
    with pytest.raises(FileNotFoundError, match="run `mrptmd validate`"):
        build_report(tmp_path, tmp_path / "report", log=lambda *_: None)


def test_the_same_inputs_give_byte_identical_csvs(built, tmp_path):
    root, *_ = built
    again = tmp_path / "again"
    run_device_study(again, DeviceStudyConfig.quick(), log=lambda *_: None)
    first = sorted(p.name for p in (root / "results").glob("*.csv"))
    assert first == sorted(p.name for p in again.glob("*.csv")) and len(first) > 10
    for name in first:
        assert (root / "results" / name).read_bytes() == (again / name).read_bytes(), name
