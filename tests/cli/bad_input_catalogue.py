"""The catalogue of bad inputs (bad_input_cases.toml) as the tests and scripts/bad-input-timings read it: a case's
record, the setups a case names, and one run of a case through the command line in this process.

The manual's table is written from the same file (docs/bad_input_table.py reads it as data), so a row and the test
that runs it cannot drift apart; tests/cli/test_bad_input_catalogue.py checks that every case is run by a test."""

from __future__ import annotations

import contextlib
import io
import math
import os
import shutil
import time
import tomllib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import pytest

CATALOGUE = Path(__file__).with_name("bad_input_cases.toml")
ELCENTRO, MEXICO, NORTHRIDGE = "elcentro_1940_ns.dat", "mexico_sct_1985_ns_ew_v.txt", "northridge_1994_newhall_360.AT2"


@dataclass(frozen=True)
class Case:
    """One bad input: ``input`` and ``command`` as the table shows them, the ``exit`` code and the ``message``
    fragments the test asserts (``{file}``, ``{out}`` ... stand for the paths of the run). ``argv``, ``file`` and
    ``env`` make it a command-line run; ``setup`` names what it needs first (``SETUPS``, or a test's own)."""

    id: str
    input: str
    command: str
    exit: int
    message: tuple[str, ...]
    argv: tuple[str, ...] = ()
    file: str | None = None
    file_name: str = "input.toml"
    file_encoding: str = "utf-8"
    env: dict = field(default_factory=dict)
    setup: str | None = None
    chdir: bool = False
    extra: dict = field(default_factory=dict)

    def expected(self, values: dict) -> list[str]:
        return [piece.format(**values) for piece in self.message]

    def __repr__(self):  # pytest's ids and failure reports name the case, not its whole record
        return f"Case({self.id})"


def _case(entry: dict) -> Case:
    known = set(Case.__dataclass_fields__) - {"extra", "message", "argv"}
    message = entry["message"]
    return Case(
        message=(message,) if isinstance(message, str) else tuple(message),
        argv=tuple(entry.get("argv", ())),
        extra={k: v for k, v in entry.items() if k not in known | {"message", "argv"}},
        **{k: v for k, v in entry.items() if k in known},
    )


def load() -> dict[str, Case]:
    entries = tomllib.loads(CATALOGUE.read_text())["case"]
    cases = {}
    for entry in entries:
        if entry["id"] in cases:
            raise ValueError(f"{CATALOGUE}: case {entry['id']} given twice")
        cases[entry["id"]] = _case(entry)
    return cases


CASES = load()


def cases(*ids: str) -> list:
    """The cases named (an id, or a prefix ending in ``*``), as pytest parameters named by their ids."""
    chosen = []
    for name in ids:
        matched = [c for i, c in CASES.items() if (i.startswith(name[:-1]) if name.endswith("*") else i == name)]
        if not matched:
            raise KeyError(f"no case {name} in {CATALOGUE.name}")
        chosen += matched
    return [pytest.param(c, id=c.id) for c in chosen]


def parametrize(*ids: str):
    """``@parametrize("study-*")``: the test runs each case named, as its ``case`` argument."""
    return pytest.mark.parametrize("case", cases(*ids))


@dataclass
class Outcome:
    code: int
    out: str
    err: str
    seconds: float
    values: dict
    touched: list  # the paths of the case's folder the run added, removed or changed


# --- setups: what a case needs before its run, as placeholders of its argv and message ---------------------------


def columns(path: Path, acceleration, dt=0.01) -> Path:
    path.write_text("".join(f"{k * dt:.4f} {a:.6f}\n" for k, a in enumerate(acceleration)))
    return path


def wave(n, dt=0.01):
    return [0.1 * math.sin(2 * math.pi * 2.0 * k * dt) for k in range(n)]


def decaying_record(path: Path, seconds: float, dt: float = 0.01, jump_at: int | None = None) -> Path:
    """A decaying 1 Hz wave in two columns (time [s], acceleration [g]); ``jump_at``: from that row on, time 5 s on."""
    rows = []
    for k in range(int(round(seconds / dt)) + 1):
        t = k * dt + (5.0 if jump_at is not None and k >= jump_at else 0.0)
        rows.append(f"{t:.4f} {0.3 * math.exp(-k * dt / 10) * math.sin(2 * math.pi * (k * dt + 0.25)):.6f}\n")
    path.write_text("".join(rows))
    return path


def _field(text, line, new, width=None, column=0):
    """``text`` with one field of line ``line`` (1-based) replaced by ``new``: fixed-width ``width`` fields, else
    whitespace-separated. Edits a record by position, so the real records and the synthetic ones alike."""
    lines = text.split("\n")
    if width:
        start = column * width
        lines[line - 1] = lines[line - 1][:start] + new.rjust(width) + lines[line - 1][start + width :]
    else:
        fields = lines[line - 1].split()
        fields[column] = new
        lines[line - 1] = " ".join(fields)
    return "\n".join(lines)


def _edit(text: str, edit: dict) -> str:
    if "replace" in edit:
        return text.replace(*edit["replace"], 1)
    if "field" in edit:
        return _field(text, **edit["field"])
    lines = text.splitlines()
    if "keep_lines" in edit:
        kept = lines[: edit["keep_lines"]]
        if edit.get("zero_column") is not None:
            column = edit["zero_column"]
            kept = [" ".join([*line.split()[:column], "0.0", *line.split()[column + 1 :]]) for line in kept]
        return "\n".join(kept) + "\n"
    if "cut_last_field_of_line" in edit:  # the lines before it, then that line without its last field
        n = edit["cut_last_field_of_line"]
        return "\n".join(lines[: n - 1] + [lines[n - 1].rsplit(maxsplit=1)[0]])
    raise ValueError(f"unknown record edit {edit}")


def edited_records(case: Case, folder: Path, records: Path) -> dict:
    """A records folder holding the three records, one of them changed as the case's ``edit`` says."""
    edited = folder / "records"
    edited.mkdir()
    for name in (ELCENTRO, MEXICO, NORTHRIDGE):
        shutil.copyfile(records / name, edited / name)
    edit = case.extra["edit"]
    target = edited / edit["file"]
    if edit.get("folder"):
        target.unlink()
        target.mkdir()
    elif "raw_replace" in edit:  # bytes: the strings' characters below 256 are the bytes
        old, new = (s.encode("latin-1") for s in edit["raw_replace"])
        target.write_bytes(target.read_bytes().replace(old, new, 1))
    else:
        target.write_text(_edit(target.read_text(), edit))
    return {"records": edited}


def columns_record(case: Case, folder: Path, records: Path) -> dict:
    spec = case.extra["record"]
    n, dt = spec["samples"], spec.get("dt", 0.01)
    values = [spec["constant"]] * n if "constant" in spec else wave(n, dt)
    return {"record": columns(folder / "motion.txt", values, dt)}


def motion(case: Case, folder: Path, records: Path) -> dict:
    spec = case.extra.get("motion", {})
    path = folder / ("jump.txt" if "jump_at" in spec else "motion.txt")
    return {"record": decaying_record(path, spec.get("seconds", 20.0), jump_at=spec.get("jump_at"))}


def design_records(case: Case, folder: Path, records: Path) -> dict:
    (folder / "records").mkdir()
    decaying_record(folder / "records" / "short.txt", 2.5)
    return {}


def unknown_key_flood(case: Case, folder: Path, records: Path) -> dict:
    keys = case.extra["keys"]
    (folder / case.file_name).write_text("[device]\nm_p = 1.0\n" + "".join(f"stray_{k} = 1\n" for k in range(keys)))
    return {}


def study_folder(case: Case, folder: Path, records: Path) -> dict:
    """What a study leaves in ``{out}`` (its identity, a Parquet part, its report): enough to be told as one."""
    out = folder / "out"
    (out / "results").mkdir(parents=True)
    (out / "results" / "part-00000.parquet").write_bytes(b"PAR1 stand-in")
    (out / "report").mkdir()
    (out / "report" / "index.html").write_text("<p>the study's report</p>")
    (out / "study_identity.json").write_text("{}")
    return {}


def validate_folder(case: Case, folder: Path, records: Path) -> dict:
    (folder / "out" / "results").mkdir(parents=True)
    (folder / "out" / "results" / "checks.csv").write_text("check\n")
    return {}


SETUPS: dict[str, Callable[[Case, Path, Path], dict]] = {
    "edited-records": edited_records,
    "columns-record": columns_record,
    "motion": motion,
    "design-records": design_records,
    "unknown-key-flood": unknown_key_flood,
    "study-folder": study_folder,
    "validate-folder": validate_folder,
}
EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
# Names no file system takes: too long, or not UTF-8 ("\udcff": the byte 0xff as Python holds it).
NAMES = {"long_table": "t" * 296 + ".csv", "long_table_250": "t" * 246 + ".csv", "bad_table": "table\udcff.csv",
         "long_out": "o" * 300, "bad_out": "out\udcff"}  # fmt: skip


def prepare(case: Case, folder: Path, records: Path | None, **values) -> dict:
    """The case's files written into ``folder`` and its placeholders: ``{tmp}``, ``{out}``, ``{file}``,
    ``{records}``, ``{examples}``, the ``NAMES``, what its setup adds, then ``values``."""
    placeholders = {"tmp": folder, "out": folder / "out", "file": folder / case.file_name, "records": records,
                    "examples": EXAMPLES, **NAMES}  # fmt: skip
    if case.setup in SETUPS:
        placeholders.update(SETUPS[case.setup](case, folder, records))
    placeholders.update(values)
    if case.file is not None:
        (folder / case.file_name).write_bytes(case.file.encode(case.file_encoding))
    return placeholders


def _snapshot(folder: Path) -> dict:
    return {p: (p.read_bytes() if p.is_file() else None) for p in folder.rglob("*")}


def run(case: Case, folder: Path, records: Path | None = None, **values) -> Outcome:
    """The case run once through ``mrptmd.cli.main`` in this process, its output captured: its exit code (an
    argparse refusal's too), its output and the seconds it took from the call."""
    from mrptmd.cli import main

    placeholders = prepare(case, folder, records, **values)
    before = _snapshot(folder)
    argv = [str(a).format(**placeholders) for a in case.argv]
    env = {k: str(v).format(**placeholders) for k, v in case.env.items()}
    saved = {k: os.environ.get(k) for k in env}
    cwd = os.getcwd()
    out, err = io.StringIO(), io.StringIO()
    try:
        os.environ.update(env)
        if case.chdir:
            os.chdir(folder)
        start = time.monotonic()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main(argv)
            except SystemExit as exit_:  # argparse's refusals
                code = exit_.code
        seconds = time.monotonic() - start
    finally:
        os.chdir(cwd)
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    after = _snapshot(folder)
    touched = sorted(p for p in before.keys() | after.keys() if before.get(p) != after.get(p))
    return Outcome(code, out.getvalue(), err.getvalue(), seconds, placeholders, touched)


def check(case: Case, outcome: Outcome) -> None:
    """The exit code and every message fragment the catalogue gives, with the output when one is not so. A refusal's
    words are on stderr; a case that runs (exit 0) may say its notice on either stream."""
    assert outcome.code == case.exit, (outcome.code, outcome.err[-3000:])
    said = outcome.err if case.exit else outcome.err + outcome.out
    for piece in case.expected(outcome.values):
        assert piece in said, (piece, said[-3000:])
