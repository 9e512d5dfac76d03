"""Published values (``data/published_device.csv``) and the computed verdicts against them."""

from __future__ import annotations

import csv
from dataclasses import dataclass
from importlib import resources

from mrptmd.errors import InputError

CHECK_COLUMNS = ("id", "quantity", "source", "published", "reproduced", "unit", "tolerance", "verdict")
COMPARISONS = ("abs", "rel", "below")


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


def load_published(name: str = "published_device.csv", path=None) -> dict[str, Published]:
    """The published values keyed by id; refuses a malformed file with the row and the problem.

    ``name`` is a file in the package's ``data/`` folder; ``path`` reads another file instead.
    """
    if path is not None:
        from pathlib import Path

        text, name = Path(path).read_text(), str(path)
    else:
        text = resources.files("mrptmd.validation.published").joinpath("data", name).read_text()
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
            )
        except (KeyError, TypeError, ValueError) as err:
            raise ValueError(f"{name}, line {line}: malformed row ({err})") from err
        if not item.source or not item.unit:
            raise ValueError(f"{name}, line {line}: every published value needs a source and a unit")
        if item.comparison not in COMPARISONS:
            raise ValueError(f"{name}, line {line}: comparison {item.comparison!r} not one of {COMPARISONS}")
        out[item.id] = item
    return out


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


def check_row(item: Published, reproduced: float, check_id: str | None = None, quantity: str | None = None) -> dict:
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
    }
