"""`mrptmd seismic` on any record file, its no-TMD reference (the paper's device held rigid unless told otherwise)
and its floor table file; each bad input one line naming it, exit 2."""

from __future__ import annotations

import csv
import re

import numpy as np
import pytest

from mrptmd.cli import main

ELCENTRO = "elcentro_1940_ns.dat"
TABLE_ROW = re.compile(r"^  ([1-5]) +(\S+) +(\S+) +(\S+) +(\S+)$")


def _run(capsys, *arguments) -> str:
    code = main(["seismic", *arguments])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    return captured.out


def _table(path) -> np.ndarray:
    with open(path, newline="") as stream:
        rows = list(csv.DictReader(stream))
    assert [int(row["floor"]) for row in rows] == [1, 2, 3, 4, 5]
    return np.array(
        [[float(row[k]) for k in ("peak_disp_mm", "rms_disp_mm", "peak_acc_g", "rms_acc_g")] for row in rows]
    )


def _printed(out: str) -> np.ndarray:
    return np.array([[float(v) for v in m.groups()[1:]] for m in map(TABLE_ROW.match, out.splitlines()) if m])


def _storeys() -> str:
    """The nominal identified storeys as a [building] table: both files of a comparison then hold one building."""
    from mrptmd.validation.building import identification

    identified = identification.identify()
    lines = ["[building]"]
    lines += [f"k_{k + 1} = {float(v)!r}" for k, v in enumerate(identified["stiffness"])]
    lines += [f"c_{k + 1} = {float(v)!r}" for k, v in enumerate(identified["damping"])]
    return "\n".join(lines) + "\n"


def test_a_record_file_runs_as_the_published_record_it_is(records_folder, tmp_path, capsys):
    by_name = _run(
        capsys,
        "--record",
        "elcentro",
        "--records",
        str(records_folder),
        "--mode",
        "passive_off",
        "--out",
        str(tmp_path / "a.csv"),
    )
    by_file = _run(
        capsys, "--record", str(records_folder / ELCENTRO), "--mode", "passive_off", "--out", str(tmp_path / "b.csv")
    )
    assert "records:" in by_name and "records:" not in by_file  # a file is read where it is, no folder looked for
    assert (tmp_path / "a.csv").read_text() == (tmp_path / "b.csv").read_text()
    # The file holds the printed table at full precision.
    assert np.array_equal(np.round(_table(tmp_path / "b.csv"), 4), _printed(by_file))
    assert f"floor table: {tmp_path / 'b.csv'}" in by_file


def test_a_users_two_column_file_gives_the_same_motion(records_folder, some_records, tmp_path, capsys):
    record = some_records["elcentro"]
    mine = tmp_path / "mine.txt"
    t = record.dt * np.arange(record.acceleration_g.size)
    mine.write_text("".join(f"{float(ti)!r} {float(ai)!r}\n" for ti, ai in zip(t, record.acceleration_g, strict=True)))
    out = _run(capsys, "--record", str(mine), "--mode", "passive_off", "--out", str(tmp_path / "mine.csv"))
    assert "mine.txt, mode passive_off" in out
    _run(
        capsys,
        "--record",
        "elcentro",
        "--records",
        str(records_folder),
        "--mode",
        "passive_off",
        "--out",
        str(tmp_path / "e.csv"),
    )
    # The same samples; the spacing read back from the times may differ from 0.02 s in its last bit.
    assert np.allclose(_table(tmp_path / "mine.csv"), _table(tmp_path / "e.csv"), rtol=1e-9, atol=0)


def test_no_tmd_holds_the_papers_device_rigid_unless_told_its_own(tmp_path, capsys, records_folder):
    heavy, paper = tmp_path / "heavy.toml", tmp_path / "paper.toml"
    heavy.write_text("[device]\nm_p = 3.0\n" + _storeys())
    paper.write_text(_storeys())
    base = ["--record", "elcentro", "--records", str(records_folder), "--mode", "no_tmd"]
    tables = {}
    for name, extra in {
        "heavy": ["--params", str(heavy)],
        "paper": ["--params", str(paper)],
        "heavy own": ["--params", str(heavy), "--no-tmd-device", "own"],
        "paper set own": ["--params", str(paper), "--set", "m_p=3", "--no-tmd-device", "own"],
    }.items():
        out = _run(capsys, *base, *extra, "--out", str(tmp_path / f"{name}.csv"))
        tables[name] = _table(tmp_path / f"{name}.csv")
        references = [line for line in out.splitlines() if line.startswith("reference: ")]
        assert len(references) == 1, out
        tables[f"{name} line"] = references[0]
    assert np.array_equal(tables["heavy"], tables["paper"])  # the design's and Tables 1-4's building
    assert np.array_equal(tables["heavy own"], tables["paper set own"])
    assert not np.allclose(tables["heavy own"], tables["paper"], rtol=1e-3)  # 3 kg on the roof is another building
    assert "the paper's device held rigid (m_p 1.75 kg)" in tables["heavy line"]
    assert f"the device of {heavy} is not used (--no-tmd-device own" in tables["heavy line"]
    assert "is not used" not in tables["paper line"]
    assert "this run's device held rigid (m_p 3 kg), not the design's" in tables["heavy own line"]


def test_the_reference_line_is_printed_for_no_tmd_only(records_folder, capsys):
    out = _run(capsys, "--record", "elcentro", "--records", str(records_folder), "--mode", "passive_off")
    assert "reference:" not in out


def _bad_file(tmp_path):
    path = tmp_path / "bad.txt"
    path.write_text("0.00 0.1\n0.02 x\n0.04 0.3\n")
    return path


def _folder_named_csv(tmp_path):
    (tmp_path / "t.csv").mkdir()
    return tmp_path / "t.csv"


# (arguments from the test's folder and the records folder, message); a published record with ``--records``.
BAD = [
    (lambda tmp, rec: ["--record", str(tmp / "none.txt")], "unknown record '{tmp}/none.txt' and no such file"),
    (lambda tmp, rec: ["--record", str(tmp)], "{tmp}: is a folder; a record file is expected"),
    (lambda tmp, rec: ["--record", str(_bad_file(tmp))], "{tmp}/bad.txt, line 2: not a number in '0.02 x'"),
    (
        lambda tmp, rec: ["--record", str(rec / ELCENTRO), "--records", str(rec)],
        "--records {rec}: only with a published record (elcentro, mexico, northridge); --record {rec}/" + ELCENTRO,
    ),
    (lambda tmp, rec: ["--out", str(tmp / "t.txt")], "--out {tmp}/t.txt: a .csv file name is expected"),
    (lambda tmp, rec: ["--out", str(_folder_named_csv(tmp))], "--out {tmp}/t.csv: is a folder"),
    (lambda tmp, rec: ["--out", str(tmp / "no" / "t.csv")], "--out {tmp}/no/t.csv: its folder {tmp}/no does not exist"),
    (
        lambda tmp, rec: ["--mode", "passive_off", "--no-tmd-device", "own"],
        "--no-tmd-device own: only with --mode no_tmd (--mode passive_off runs the device)",
    ),
    (lambda tmp, rec: ["--mode", "no_tmd", "--no-tmd-device", "mine"], "--no-tmd-device mine: allowed paper, own"),
    (
        lambda tmp, rec: ["--mode", "no_tmd", "--set", "m_p=3"],
        "--set m_p=3: --mode no_tmd holds the paper's device rigid (the design's and Tables 1-4's no-TMD building); "
        "add --no-tmd-device own",
    ),
]


@pytest.mark.parametrize(("arguments", "message"), BAD)
def test_bad_record_reference_and_out_are_refused_naming_them(records_folder, tmp_path, capsys, arguments, message):
    given = arguments(tmp_path, records_folder)
    if "--record" not in given:
        given = ["--record", "elcentro", "--records", str(records_folder), *given]
    assert main(["seismic", *given]) == 2
    err = capsys.readouterr().err
    assert message.format(tmp=tmp_path, rec=records_folder) in err, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
