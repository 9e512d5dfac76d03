"""The published-value data file and the computed verdicts."""

import numpy as np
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
    assert list(row) == ["id", "quantity", "source", "published", "reproduced", "unit", "tolerance", "verdict"] + [
        "kind",
        "kind_basis",
    ]
    assert row["kind"] == "model_vs_paper" and row["kind_basis"]
    assert row["verdict"] == "fail" and row["tolerance"] == "±0.05 Hz"


def test_a_malformed_file_is_refused_with_its_line(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text(
        "id,quantity,source,published,unit,tolerance,comparison,tolerance_basis,how_read,kind,kind_basis\n"
        "a,q,Eq. 1,1.0,T,0.1,abs,basis,read,paper_internal,why\n"
        "b,q,Eq. 2,not-a-number,T,0.1,abs,basis,read,paper_internal,why\n"
    )
    with pytest.raises(ValueError, match=r"bad.csv, line 3: malformed row"):
        load_published(path=bad)


def test_eq24_is_the_printed_cubic_read_both_ways():
    from mrptmd.validation.published import eq24

    published = load_published()
    assert all(published[f"eq24_a{k}"].how_read == "Eq. 24 as printed" for k in (3, 2, 1, 0))
    assert eq24.COEFFICIENTS == {k: published[f"eq24_a{k}"].value for k in (3, 2, 1, 0)}
    f = np.linspace(1.0, 6.0, 51)
    assert np.all(np.diff(eq24.current(f)) > 0)  # increasing: one frequency per current
    np.testing.assert_allclose(eq24.current(f), np.polyval([eq24.COEFFICIENTS[k] for k in (3, 2, 1, 0)], f))
    for current in (0.0, 0.5, 1.8, 3.0):
        assert eq24.current(eq24.frequency(current)) == pytest.approx(current, abs=1e-9)
    assert 4.6 < eq24.frequency(3.0) < 4.8  # the published cubic reaches 3 A only above its 4.6 Hz saturation


def test_reduction_is_positive_when_the_value_is_smaller():
    from mrptmd.validation.published.layout import reduction_pct

    assert reduction_pct(4.0, 3.0) == pytest.approx(25.0)
    assert reduction_pct(4.0, 5.0) == pytest.approx(-25.0)
