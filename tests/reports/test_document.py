"""The report's document model: contents, folded long tables, unique anchors; and the scorecard's arithmetic."""

import json

import pandas as pd

from mrptmd.reports.document import FOLD_ROWS, Document
from mrptmd.reports.scorecard import scorecard


def test_contents_link_every_heading_and_long_tables_fold(tmp_path):
    doc = Document("t")
    doc.heading("Results")
    doc.table(pd.DataFrame({"a": range(3)}))
    doc.heading("Results")  # the same title twice: two anchors
    doc.heading("Detail", 3)
    doc.table(pd.DataFrame({"a": range(FOLD_ROWS + 1), "b": 0.5}))
    anchors = [a for _, _, a in doc.contents()]
    assert anchors == ["results", "results-2", "detail"]
    html = doc.to_html()
    assert html.count("<details>") == 1 and '<a href="#results-2">' in html and 'id="results-2"' in html
    markdown = doc.to_markdown(tmp_path)
    assert markdown.count("<details>") == 1 and "- [Results](#results-2)" in markdown
    assert f"{FOLD_ROWS + 1} rows" in markdown


def test_scorecard_counts_what_the_result_files_say(tmp_path):
    (tmp_path / "equations.json").write_text(json.dumps([{"agrees": True}, {"agrees": False}, {"agrees": True}]))
    checks = {
        "id": list("abcde"),
        "verdict": ["pass", "fail", "fail", "pass", "pass"],
        "kind": ["model_vs_paper"] * 4 + ["paper_internal"],
    }
    pd.DataFrame(checks).to_csv(tmp_path / "checks.csv", index=False)
    claims = {"sign": ["yes", "yes", "no"], "size": ["yes", "no", "no"], "holds": ["yes", "no", "no"]}
    pd.DataFrame(claims).to_csv(tmp_path / "seismic_claims.csv", index=False)
    card = scorecard(tmp_path).set_index("area")
    assert card.loc["derivation", ["passed", "made"]].tolist() == [2, 3]
    assert card.loc["device: our model against the paper", ["passed", "made"]].tolist() == [2, 4]
    assert card.loc["device: the paper against itself", ["passed", "made"]].tolist() == [1, 1]
    assert card.loc["seismic", ["passed", "made"]].tolist() == [1, 3]
    assert card.loc["seismic", "what is missed"] == "1 wrong in sign; 1 right in sign, size outside the tolerance"
    assert "controllers" not in card.index  # no file, no row: nothing is invented
