"""The report pages as a reader's browser loads them: every image decodes and every contents link lands.

The checker is html.parser and PIL (see report_links.py for why not a headless browser); its own tests below show it
catches each kind of breakage, so a report that passes is not passing an inert check.
"""

import base64
import io

import pandas as pd
import pytest
from PIL import Image
from report_links import page_problems

from mrptmd.reports import study_report


def _png() -> str:
    buffer = io.BytesIO()
    Image.new("RGB", (3, 2), "white").save(buffer, format="PNG")
    return base64.b64encode(buffer.getvalue()).decode()


def test_the_checker_finds_each_kind_of_broken_page(tmp_path):
    good = _png()
    cut = good[: len(good) // 8 * 4]  # half the PNG, on a base64 boundary: its pixel data cut short
    (tmp_path / "plot.png").write_bytes(base64.b64decode(good))
    page = tmp_path / "index.html"
    page.write_text(
        f'<h2 id="a">A</h2><a href="#a">ok</a><img src="data:image/png;base64,{good}"><img src="plot.png">'
        '<a href="#missing">x</a><img src="gone.png"><img src="data:image/png;base64,AAAA">'
        f'<img src="data:image/png;base64,{cut}"><img><h3 id="a">twice</h3><a href="notes.md">n</a>'
    )
    problems, checked = page_problems(page)
    assert checked == {"images": 6, "links": 3, "ids": 1}
    text = "\n".join(problems)
    assert "#missing" in text and "gone.png" in text and "without src" in text and "'a' appears more" in text
    assert "notes.md" in text and sum("does not decode" in p for p in problems) == 2, text
    assert len(problems) == 7, text


@pytest.fixture(scope="module")
def quick_report(quick_validate):
    code, output = quick_validate["complete"].result(timeout=300)
    assert code == 0, output[-2000:]
    return quick_validate["out"] / "report" / "index.html"


def test_every_image_of_the_report_loads_and_every_contents_link_lands(quick_report):
    problems, checked = page_problems(quick_report)
    assert not problems, "\n".join(problems)
    # the quick report has its device figures and equations, and a contents list: a page that lost them all
    # would pass the loop above vacuously
    assert checked["images"] >= 6 and checked["links"] >= 5, checked
    assert 'href="#' in quick_report.read_text()


def test_the_study_summary_counts_multiply_out_and_say_what_is_missing():
    tasks = pd.DataFrame(
        [
            {"motion": m, "scale": s, "controller": c, "variant": "v"}
            for m in "abc"
            for s in (0.5, 1.0)
            for c in ("passive_off", "stft")
        ]
    ).iloc[:-2]  # two tasks not run yet
    line = study_report.count_line(tasks, planned=12)
    assert line.startswith("10 of the study's 12 tasks have results")
    assert "(3 motions x 2 scales x 2 controllers x 1 variant = 12)" in line and line.endswith("; 2 not run yet.")
    # without provenance.json the grid the finished tasks span stands for the study
    assert study_report.count_line(tasks, planned=None).endswith("= 12); 2 not run yet.")
    line = study_report.count_line(tasks, planned=10)
    assert line.endswith("x 1 variant = 12; the study plans 10).") and "not run" not in line


def test_the_study_provenance_is_a_table_of_every_item():
    table = study_report.provenance_table(
        {"git_commit": "abc", "parameters": [1.0, 2.0], "settings": {"tasks": 84, "families": []}, "records": {}}
    )
    rows = dict(zip(table["item"], table["value"], strict=True))
    assert rows == {
        "git_commit": "abc",
        "parameters": "2 values (see parameter_sha256)",
        "records": "{}",
        "settings.families": "[]",
        "settings.tasks": "84",
    }
