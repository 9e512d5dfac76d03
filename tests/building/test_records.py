"""Record loaders on the shared records and on malformed copies."""

import re

import numpy as np
import pytest

from mrptmd.validation.building.records import (
    RecordFormatError,
    load_at2,
    load_columns,
    load_peknold,
    load_record,
    records_dir,
)


@pytest.mark.parametrize(
    ("name", "points", "pga"),
    [("elcentro", 1560, 0.31882), ("mexico", 8171, 0.17117), ("northridge", 2000, 0.5904105)],
)
@pytest.mark.real_records("the point counts and peak accelerations of the real El Centro, Mexico and Northridge files")
def test_shared_records_load_with_the_documented_figures(shared_records, name, points, pga):
    record = load_record(name, shared_records)
    assert record.acceleration_g.size == points
    assert record.dt == pytest.approx(0.02, abs=1e-9)
    assert record.pga_g == pytest.approx(pga, abs=1e-5)


@pytest.fixture
def copy(records_folder, tmp_path):
    """A changed copy of a shared record in ``tmp_path``."""

    def changed(name, transform):
        path = tmp_path / name
        path.write_text(transform((records_folder / name).read_text()))
        return path

    return changed


def test_peknold_refuses_wrong_count(copy):
    path = copy("elcentro_1940_ns.dat", lambda t: t.replace("1560 points", "1561 points"))
    with pytest.raises(RecordFormatError, match="header says 1561 points, file holds 1560"):
        load_peknold(path)


def test_peknold_refuses_missing_header_fields_and_units(copy):
    path = copy("elcentro_1940_ns.dat", lambda t: t.replace("equal spacing of 0.02 sec", "equal steps"))
    with pytest.raises(RecordFormatError, match="header lacks spacing"):
        load_peknold(path)
    path = copy("elcentro_1940_ns.dat", lambda t: t.replace("The units are (g)", "The units are (gal)"))
    with pytest.raises(RecordFormatError, match="unknown units"):
        load_peknold(path)


def test_peknold_refuses_nan_with_its_line(copy):
    def poison(text):
        lines = text.splitlines(keepends=True)
        lines[7] = "       nan" + lines[7][10:]
        return "".join(lines)

    path = copy("elcentro_1940_ns.dat", poison)
    with pytest.raises(RecordFormatError, match=r"line 8: value is not a finite number"):
        load_peknold(path)


def test_columns_refuses_non_uniform_time_and_ragged_rows(copy):
    def jitter(text):
        lines = text.splitlines(keepends=True)
        lines[10] = lines[10].replace("0.22000", "0.23000", 1)
        return "".join(lines)

    path = copy("mexico_sct_1985_ns_ew_v.txt", jitter)
    with pytest.raises(RecordFormatError, match="non-uniform time step"):
        load_columns(path, 2)
    path = copy("mexico_sct_1985_ns_ew_v.txt", lambda t: t.replace("\n", " 1.0\n", 1))
    with pytest.raises(RecordFormatError, match="line 2: 4 columns where the file has 5"):
        load_columns(path, 2)


def test_at2_refuses_unknown_units_and_bad_npts(copy):
    path = copy("northridge_1994_newhall_360.AT2", lambda t: t.replace("UNITS OF G", "UNITS OF CM/S2"))
    with pytest.raises(RecordFormatError, match="line 3: units line"):
        load_at2(path)
    # One point more than the file holds, whatever its count (the real file's 2000, the synthetic one's 1000).
    n = load_at2(copy("northridge_1994_newhall_360.AT2", lambda t: t))[1].size
    path = copy("northridge_1994_newhall_360.AT2", lambda t: re.sub(r"NPTS=\s*\d+", f"NPTS= {n + 1}", t))
    with pytest.raises(RecordFormatError, match=f"header says NPTS={n + 1}, file holds {n}"):
        load_at2(path)


def test_unknown_record_and_missing_folder_are_refused(records_folder, tmp_path):
    with pytest.raises(ValueError, match="unknown record 'kobe'"):
        load_record("kobe", records_folder)
    with pytest.raises(FileNotFoundError, match="records folder .* does not exist"):
        records_dir(tmp_path / "nowhere")
    assert np.isfinite(load_record("mexico", records_folder).duration)


def test_the_project_made_records_load_as_records_of_the_real_formats_and_are_seeded(tmp_path):
    """The synthetic stand-in that `records_folder` gives without the real records: the three real file names read
    by ``load_record`` with the real spacing and peaks and the stated lengths; the same seed, the same bytes."""
    from mrptmd.validation.building import fixture_records

    folder = fixture_records.write_records(tmp_path / "a")
    for name, (site, points) in fixture_records.MOTIONS.items():
        record = load_record(name, folder)
        assert record.acceleration_g.size == points and record.dt == pytest.approx(0.02, abs=1e-9)
        assert record.pga_g == pytest.approx(site.pga_g, abs=1e-5)
    again = fixture_records.write_records(tmp_path / "b")
    assert [p.read_bytes() for p in sorted(folder.iterdir())] == [p.read_bytes() for p in sorted(again.iterdir())]
    other = fixture_records.write_records(tmp_path / "c", seed=1)
    assert (other / "elcentro_1940_ns.dat").read_bytes() != (folder / "elcentro_1940_ns.dat").read_bytes()
