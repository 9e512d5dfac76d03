"""The published-value data file and the computed verdicts."""

import pytest

from mrptmd.validation.published.registry import check_row, load_published, verdict


def test_every_published_value_has_source_unit_tolerance_and_how_read():
    published = load_published()
    assert {"flux_inner_3A", "flux_outer_3A", "resonance_0A", "resonance_3A", "eq24_a3"} <= set(published)
    for item in published.values():
        assert item.source and item.unit and item.tolerance_basis and item.how_read, item.id


def test_verdicts_are_computed_both_ways():
    assert verdict(2.3, 2.34, 0.05, "abs") == "pass"
    assert verdict(2.3, 2.36, 0.05, "abs") == "fail"
    assert verdict(10.0, 10.4, 0.05, "rel") == "pass"
    assert verdict(10.0, 10.6, 0.05, "rel") == "fail"
    assert verdict(1.0, 0.9, 0.0, "below") == "pass"
    assert verdict(1.0, 1.0, 0.0, "below") == "fail"
    with pytest.raises(ValueError, match="comparison must be"):
        verdict(1, 1, 0, "about")


def test_check_row_has_the_required_columns():
    row = check_row(load_published()["resonance_0A"], 2.19)
    assert list(row) == ["id", "quantity", "source", "published", "reproduced", "unit", "tolerance", "verdict"]
    assert row["verdict"] == "fail" and row["tolerance"] == "±0.05 Hz"


def test_a_malformed_file_is_refused_with_its_line(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text(
        "id,quantity,source,published,unit,tolerance,comparison,tolerance_basis,how_read\n"
        "a,q,Eq. 1,1.0,T,0.1,abs,basis,read\n"
        "b,q,Eq. 2,not-a-number,T,0.1,abs,basis,read\n"
    )
    with pytest.raises(ValueError, match=r"bad.csv, line 3: malformed row"):
        load_published(path=bad)
