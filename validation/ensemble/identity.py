"""What a study's results are the results of: task ids from content, and the study's identity in its folder.

A task's id hashes everything that changes its rows: the motion (its name and bytes), the scale, the controller
(as written) with its settings, the variant's name, device parameters (the whole vector), device form (every
constant) and building (the study's [building] with the variant's over it), the similitude, and the version of
the code that computes them (``code_files``: the generated package, the building, device, numerics and
published rooms, the parameter vector and the task itself, each file by its hash).

A synthetic motion's "bytes" are its generator inputs (``SyntheticMotion.sha256``: the site's parameters, the
family's seed, the motion's index), so that no motion is made to name a task; the code that makes it
(``building/synthetic_motions.py``) is among the code files.

A results folder records its study's identity in ``study_identity.json`` beside ``study.toml``: the tables that
change results (scales, controllers, building, families, variants), every record file by its hash, and the code
files. A run into a folder that holds results of another identity is refused, saying what changed (``changes``);
it never mixes two studies' rows. ``chunk_size`` and ``drift_threshold`` change no result and are not in it.
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib.metadata
import importlib.util
import json
from functools import lru_cache
from pathlib import Path

from mrptmd.base.errors import InputError, read_input
from mrptmd.validation.ensemble.dataset import parts

IDENTITY_NAME = "study_identity.json"
IDENTITY_VERSION = 1
# Every file of these packages (Python and data) is part of the code version; a study's results change with them.
CODE_PACKAGES = (
    "mrptmd.generated",
    "mrptmd.validation.building",
    "mrptmd.validation.device",
    "mrptmd.validation.numerics",
    "mrptmd.validation.published",
)
CODE_MODULES = (
    "mrptmd.validation.parameters",
    "mrptmd.validation.ensemble.tasks",
    "mrptmd.validation.ensemble.config",  # merges a variant's building into the study's, parses controllers
    "mrptmd.validation.ensemble.runner",  # maps the resonance the amplitude-aware law is fitted from
)
# The libraries whose numbers the rows are: another version is another code version.
LIBRARIES = ("casadi", "numpy", "scipy", "pandas")


def _digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _canonical(value) -> str:
    return json.dumps(value, sort_keys=True, separators=(",", ":"))


def _numbers(table: dict) -> dict:
    """A table with its numbers as floats (``3`` and ``3.0`` are one building), keys in order."""
    return {
        key: float(value) if isinstance(value, int | float) and not isinstance(value, bool) else value
        for key, value in sorted(table.items())
    }


def _label(spec) -> str:
    """'generated/building.py' for a file of ``mrptmd.generated``: the package's folder in the checkout."""
    return spec.name.removeprefix("mrptmd.").replace(".", "/")


@lru_cache(maxsize=1)
def code_files() -> dict[str, str]:
    """The code that computes a task's rows, file by file (name -> SHA-256): the files as imported (installed or
    checked out), found through the import system, not through any project folder."""
    files = {}
    for name in CODE_PACKAGES:
        spec = importlib.util.find_spec(name)
        for folder in spec.submodule_search_locations or ():
            for path in sorted(Path(folder).rglob("*")):
                if path.is_file() and path.suffix in (".py", ".csv") and "__pycache__" not in path.parts:
                    files[f"{_label(spec)}/{path.relative_to(folder).as_posix()}"] = _digest(path.read_bytes())
    for name in CODE_MODULES:
        spec = importlib.util.find_spec(name)
        files[_label(spec) + ".py"] = _digest(Path(spec.origin).read_bytes())
    for library in LIBRARIES:
        files[f"library {library}"] = importlib.metadata.version(library)
    return files


@lru_cache(maxsize=1)
def code_version() -> str:
    return _digest(_canonical(code_files()).encode())


@lru_cache(maxsize=64)
def controller_settings(controller: str) -> str:
    """The settings a controller runs with (JSON): its defaults, and for the amplitude-aware one the map its
    law is fitted from."""
    from mrptmd.validation.building.controllers import StftController
    from mrptmd.validation.ensemble.config import parse_controller

    kind, current = parse_controller(controller)
    settings: dict = {"kind": kind}
    if kind == "passive":
        settings["current_a"] = current
    if kind in ("stft", "amplitude_aware"):
        settings |= dataclasses.asdict(StftController())
    if kind == "amplitude_aware":
        from mrptmd.validation.studies.controller_study import FALLBACK_MAP

        settings["law_map"] = FALLBACK_MAP
    return _canonical(settings)


@lru_cache(maxsize=1)
def _similitude() -> str:
    from mrptmd.validation.building.simulation import Similitude

    return _canonical(dataclasses.asdict(Similitude()))


@lru_cache(maxsize=256)
def _variant(name: str, device: str, form: str) -> str:
    from mrptmd.validation.device.forms import DeviceForm
    from mrptmd.validation.parameters import parameter_vector

    form_table = json.loads(form)
    return _canonical(
        {
            "name": name,
            "device": parameter_vector(json.loads(device)).tolist(),
            "form": dataclasses.asdict(DeviceForm(**form_table) if form_table else DeviceForm()),
        }
    )


def task_id(task) -> str:
    """The id of a ``config.Task`` from its content (see the module's docstring)."""
    variant = task.variant
    key = {
        "motion": task.motion.name,
        "motion_sha256": task.motion_sha256,
        "scale": float(task.scale),
        "controller": task.controller,
        "controller_settings": controller_settings(task.controller),
        "variant": _variant(variant.name, _canonical(variant.device), _canonical(variant.form)),
        "building": _numbers(task.building),
        "similitude": _similitude(),
        "code": code_version(),
    }
    return _digest(_canonical(key).encode())[:20]


def study_identity(config, stream=None) -> dict:
    """The identity of a ``config.StudyConfig``: what its results depend on, table by table (progress lines of
    reading the record files to ``stream``)."""
    from mrptmd.validation.building.records import record_files
    from mrptmd.validation.ensemble.config import Ahead

    records = {}
    files = record_files(config.records) if config.records else []
    reading = Ahead("hashing record files", len(files), stream)
    for path in files:
        records[path.name] = _digest(read_input(path, "record file", binary=True))
        reading.step()
    same = {}
    for name, digest in records.items():
        same.setdefault(digest, []).append(name)
    twice = [names for names in same.values() if len(names) > 1]
    if twice:
        raise InputError(
            f"{config.path}: [study] records folder {config.records}: "
            + "; ".join(" and ".join(names) for names in twice)
            + " are the same record (identical bytes); keep one of each"
        )
    tables = {
        "study": {
            "scales": sorted(float(s) for s in config.scales),
            "controllers": sorted(config.controllers),
        },
        "building": _numbers(config.building),
        "families": sorted((dict(f) for f in config.families), key=_canonical),
        "variants": {
            v.name: {"device": _numbers(v.device), "form": _numbers(v.form), "building": _numbers(v.building)}
            for v in config.variants
        },
        "records": records,
        "code": code_files(),
    }
    return {"version": IDENTITY_VERSION, "sha256": _digest(_canonical(tables).encode()), **tables}


def _value(table: dict, key: str) -> str:
    return repr(table[key]) if key in table else "unset"


def _table_changes(where: str, old: dict, new: dict) -> list[str]:
    return [
        f"{where} {key}: {_value(old, key)} -> {_value(new, key)}"
        for key in sorted(set(old) | set(new))
        if old.get(key, ...) != new.get(key, ...)
    ]


def _named_changes(where: str, old: dict, new: dict, what: str) -> list[str]:
    out = []
    for name in sorted(set(old) | set(new)):
        if name not in old:
            out.append(f"{where} {name} added")
        elif name not in new:
            out.append(f"{where} {name} removed")
        elif old[name] != new[name]:
            out.append(f"{where} {name} {what}")
    return out


def _family_changes(old: list, new: list) -> list[str]:
    """Per site (one family a site): added, removed, or its count or seed changed."""
    if old == new:
        return []
    try:
        old_sites, new_sites = ({f["site"]: f for f in families} for families in (old, new))
    except (TypeError, KeyError):
        return [f"[[families]]: {old} -> {new}"]
    found = []
    for site in sorted(set(old_sites) | set(new_sites), key=str):
        if site not in old_sites or site not in new_sites:
            found.append(f"[[families]] site {site!r} {'added' if site not in old_sites else 'removed'}")
        else:
            found += _table_changes(f"[[families]] site {site!r}", old_sites[site], new_sites[site])
    return found or [f"[[families]]: {old} -> {new}"]


def changes(old: dict, new: dict) -> list[str]:
    """What differs between two identities, one entry per table key, record, variant or code file."""
    found = []
    found += _table_changes("[study]", old.get("study", {}), new.get("study", {}))
    found += _table_changes("[building]", old.get("building", {}), new.get("building", {}))
    found += _family_changes(old.get("families", []), new.get("families", []))
    old_variants, new_variants = old.get("variants", {}), new.get("variants", {})
    for name in sorted(set(old_variants) | set(new_variants)):
        if name not in old_variants or name not in new_variants:
            found.append(f"[[variants]] {name!r} {'added' if name not in old_variants else 'removed'}")
            continue
        for part in ("device", "form", "building"):
            found += _table_changes(f"[[variants]] {name!r} {part}", old_variants[name][part], new_variants[name][part])
    found += _named_changes("records:", old.get("records", {}), new.get("records", {}), "changed (its bytes differ)")
    code = _named_changes("code:", old.get("code", {}), new.get("code", {}), "changed")
    found += code[:4] + ([f"code: {len(code) - 4} more files"] if len(code) > 4 else [])
    if not found and old.get("version") != new.get("version"):
        found.append(f"identity version {old.get('version')} -> {new.get('version')}")
    return found


def _shape_problem(recorded: dict) -> str:
    """What keeps ``changes`` from comparing a recorded identity ('' for nothing): each table an object, the
    families a list of objects, each variant's parts objects."""
    for key in ("study", "building", "variants", "records", "code"):
        if not isinstance(recorded.get(key, {}), dict):
            return f"{key} is {type(recorded[key]).__name__}, not an object"
    families = recorded.get("families", [])
    if not (isinstance(families, list) and all(isinstance(f, dict) for f in families)):
        return "families is not a list of objects"
    for name, variant in recorded.get("variants", {}).items():
        parts_of = ("device", "form", "building")
        if not (isinstance(variant, dict) and all(isinstance(variant.get(k), dict) for k in parts_of)):
            return f"variant {name!r} is not an object of device, form and building"
    return ""


def check_resume(out: Path, identity: dict) -> None:
    """Refuse (``InputError``) to add to ``out`` results of a study whose identity is not ``identity``."""
    out = Path(out)
    if not parts(out / "results"):
        return  # nothing there to mix with
    offer = f"run into another folder (--out DIR) or start this one again (--fresh empties {out} first)"
    path = out / IDENTITY_NAME
    if not path.exists():
        raise InputError(f"{out} holds study results without a recorded identity ({IDENTITY_NAME}); {offer}")
    try:
        recorded = json.loads(path.read_text())
        if not isinstance(recorded, dict):
            raise ValueError("not a JSON object")
    except RecursionError:
        raise InputError(f"{path}: unreadable (nested too deeply: not an identity of ours); {offer}") from None
    except (OSError, ValueError) as err:
        raise InputError(f"{path}: unreadable ({err}); {offer}") from None
    problem = _shape_problem(recorded)
    if problem:
        raise InputError(f"{path}: not a study's identity as mrptmd writes it ({problem}); {offer}")
    if recorded.get("sha256") == identity["sha256"]:
        return
    found = changes(recorded, identity) or ["the recorded identity differs"]
    raise InputError(f"{out} holds results of a different study (resuming would mix them): {'; '.join(found)}; {offer}")


def write_identity(out: Path, identity: dict) -> None:
    path = Path(out) / IDENTITY_NAME
    staging = path.with_name(f".{IDENTITY_NAME}.tmp")
    staging.write_text(json.dumps(identity, indent=1, sort_keys=True) + "\n")
    staging.replace(path)
