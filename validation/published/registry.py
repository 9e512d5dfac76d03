"""The one loader of the published data (``data/``) and the computed verdicts against the published values.

``load_published``: the device values (``published_device.csv``); ``load_published_tables``: Tables 1-4 as
transcribed (``published_tables.csv``); ``load_claims``: the headline claims (``published_claims.csv``);
``load_coil``: the coil's winding, the paper's turns and the estimates it does not give (``coil.csv``).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from importlib import resources

from mrptmd.base.errors import InputError

CHECK_COLUMNS = (
    "id",
    "quantity",
    "source",
    "published",
    "reproduced",
    "unit",
    "tolerance",
    "verdict",
    "kind",
    "kind_basis",
)
COMPARISONS = ("abs", "rel", "below")
CLAIM_TESTS = ("beats_off", "beats_on", "alike_on", "on_beats_off", "on_worse_than_off")
SIZE_COMPARISONS = ("abs", "rel", "rel_excess")
# What a check compares: the paper with itself (no model of ours enters), our model with the paper, or a reading of
# the paper that the study rejected (shown, never counted).
KINDS = ("paper_internal", "model_vs_paper", "rejected_reading")


@dataclass(frozen=True)
class Published:
    id: str
    quantity: str
    source: str
    value: float
    unit: str
    tolerance: float
    comparison: str
    tolerance_basis: str
    how_read: str
    kind: str = "model_vs_paper"
    kind_basis: str = ""


def _read(name: str) -> str:
    return resources.files("mrptmd.validation.published").joinpath("data", name).read_text()


def load_published(name: str = "published_device.csv", path=None) -> dict[str, Published]:
    """The published values keyed by id; refuses a malformed file with the row and the problem.

    ``name`` is a file in the package's ``data/`` folder; ``path`` reads another file instead.
    """
    if path is not None:
        from pathlib import Path

        text, name = Path(path).read_text(), str(path)
    else:
        text = _read(name)
    out = {}
    for line, row in enumerate(csv.DictReader(text.splitlines()), start=2):
        try:
            item = Published(
                row["id"],
                row["quantity"],
                row["source"],
                float(row["published"]),
                row["unit"],
                float(row["tolerance"]),
                row["comparison"],
                row["tolerance_basis"],
                row["how_read"],
                row["kind"],
                row["kind_basis"],
            )
        except (KeyError, TypeError, ValueError) as err:
            raise ValueError(f"{name}, line {line}: malformed row ({err})") from err
        if not item.source or not item.unit:
            raise ValueError(f"{name}, line {line}: every published value needs a source and a unit")
        if item.comparison not in COMPARISONS:
            raise ValueError(f"{name}, line {line}: comparison {item.comparison!r} not one of {COMPARISONS}")
        if item.kind not in KINDS or not item.kind_basis:
            raise ValueError(f"{name}, line {line}: kind {item.kind!r} must be one of {KINDS}, with its kind_basis")
        out[item.id] = item
    return out


@dataclass(frozen=True)
class Stated:
    """A value with its unit, where it comes from (the paper, a standard, or an estimate) and why."""

    value: float
    unit: str
    source: str
    basis: str


def load_coil(path=None) -> dict[str, Stated]:
    """The coil's winding (``coil.csv``) keyed by name; refuses a row without a unit, a source or a finite positive
    value. ``path`` reads another file instead."""
    from pathlib import Path

    name = str(path) if path is not None else "coil.csv"
    text = Path(path).read_text() if path is not None else _read("coil.csv")
    out = {}
    for line, row in enumerate(csv.DictReader(text.splitlines()), start=2):
        try:
            item = Stated(float(row["value"]), row["unit"], row["source"], row["basis"])
        except (KeyError, TypeError, ValueError) as err:
            raise ValueError(f"{name}, line {line}: malformed row ({err})") from err
        if not item.unit or not item.source or not (math.isfinite(item.value) and item.value > 0):
            raise ValueError(f"{name}, line {line}: {row['name']} needs a unit, a source and a finite value > 0")
        out[row["name"]] = item
    return out


def load_published_tables():
    """Tables 1-4 as transcribed (a DataFrame): record, quantity, floor, the three columns, the paper's reductions."""
    from io import StringIO

    import pandas as pd

    return pd.read_csv(StringIO(_read("published_tables.csv")))


def load_claims() -> list[dict]:
    """The headline claims, each naming a cell of Tables 1-4 and a test (one of ``CLAIM_TESTS``)."""
    claims = list(csv.DictReader(_read("published_claims.csv").splitlines()))
    for line, claim in enumerate(claims, start=2):
        if claim["test"] not in CLAIM_TESTS:
            raise ValueError(f"published_claims.csv, line {line}: test {claim['test']!r} not one of {CLAIM_TESTS}")
        claim["floor"] = int(claim["floor"])
        if claim.get("size_comparison") not in SIZE_COMPARISONS or not claim.get("size_basis"):
            raise ValueError(
                f"published_claims.csv, line {line}: size_comparison must be one of {SIZE_COMPARISONS}, with its "
                "size_basis"
            )
        claim["size_tolerance"] = float(claim["size_tolerance"])
    return claims


def verdict(published: float, reproduced: float, tolerance: float, comparison: str) -> str:
    """'pass' or 'fail', computed; never typed."""
    if comparison == "abs":
        ok = abs(reproduced - published) <= tolerance
    elif comparison == "rel":
        ok = abs(reproduced - published) <= tolerance * abs(published)
    elif comparison == "below":
        ok = reproduced < published
    else:
        raise InputError(f"comparison must be one of {COMPARISONS}, got {comparison!r}")
    return "pass" if ok else "fail"


def check_row(
    item: Published,
    reproduced: float,
    check_id: str | None = None,
    quantity: str | None = None,
    kind: tuple[str, str] | None = None,
) -> dict:
    """One row of ``checks.csv``; ``kind`` (kind, its reason) overrides the published value's, e.g. for a rejected
    reading."""
    tolerance = (
        f"±{item.tolerance:g} {item.unit}"
        if item.comparison == "abs"
        else (f"±{100 * item.tolerance:g} %" if item.comparison == "rel" else f"< {item.value:g}")
    )
    return {
        "id": check_id or item.id,
        "quantity": quantity or item.quantity,
        "source": item.source,
        "published": item.value,
        "reproduced": float(reproduced),
        "unit": item.unit,
        "tolerance": tolerance,
        "verdict": verdict(item.value, float(reproduced), item.tolerance, item.comparison),
        "kind": (kind or (item.kind, item.kind_basis))[0],
        "kind_basis": (kind or (item.kind, item.kind_basis))[1],
    }
