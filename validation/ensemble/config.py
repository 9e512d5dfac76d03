"""A study's configuration (TOML) and the tasks it makes: motions x scales x controllers x variants.

    [study]
    records = "../shared/records"    # a folder (relative to the file): every record file in it, any format
    scales = [0.5, 1.0, 2.0]         # multiply each motion (and the building's shaker gain)
    controllers = ["passive_off", "passive_on", "stft"]   # also "passive:0.3" (A), "amplitude_aware", "no_tmd"
    chunk_size = 25                  # tasks per Parquet file
    drift_threshold = 0.01           # for the fragility curves of the report

    [building]                       # optional: the nominal building unless given
    f_1_hz = 4.11
    zeta_1 = 0.01
    first_storey_ratio = 1.25
    amplitude_factor = 0.81

    [[families]]                     # synthetic motions (synthetic_motions.SITES), each written into the study
    site = "soft"
    count = 7
    seed = 100                       # folder when its first task runs (motions/soft_000.txt, ...)

    [[variants]]                     # parameter variants; one "as derived" variant unless given
    name = "torque scale"
    device = { k_t = 0.5 }           # device parameter table entries
    building = { zeta_1 = 0.02 }     # over the study's [building]
    form = { name = "torque_scale", kappa = 0.11, torque_offset_nm = 0.12 }   # a device form

Every problem of a file is reported at once, each naming the key and what is allowed.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from collections import Counter
from dataclasses import dataclass, field, fields
from pathlib import Path

from mrptmd.base.errors import InputError, number, read_input
from mrptmd.validation.building import simulation, synthetic_motions
from mrptmd.validation.building.identification import IDENTIFIED_FIELDS
from mrptmd.validation.building.records import record_files
from mrptmd.validation.building.similitude import SIMILITUDE_FIELDS
from mrptmd.validation.building.synthetic_motions import SITES, SyntheticMotion
from mrptmd.validation.device.forms import FORMS, DeviceForm
from mrptmd.validation.fields import (
    check_table,
    choice,
    choices,
    is_number,
    key_names,
    numbers,
    shown,
    table,
    text,
    unknown_keys,
)
from mrptmd.validation.fields import field as fields_field
from mrptmd.validation.parameters import ParameterError, parameter_values, read_toml

NAMED_CONTROLLERS = ("no_tmd", "passive_off", "passive_on", "stft", "amplitude_aware")
MAX_SCALE = 20.0
OURS = "ours"


class StudyConfigError(InputError):
    """A study file with problems; ``problems`` lists each, naming the key and what is allowed."""

    def __init__(self, problems: list[str]):
        self.problems = problems
        super().__init__("invalid study config:\n  " + "\n  ".join(problems))


@dataclass(frozen=True)
class Variant:
    name: str
    device: dict = field(default_factory=dict)
    form: dict = field(default_factory=dict)
    building: dict = field(default_factory=dict)  # over the study's [building]

    def device_form(self) -> DeviceForm:
        return DeviceForm(**self.form) if self.form else DeviceForm()


@dataclass(frozen=True)
class StudyConfig:
    path: Path
    records: Path | None
    scales: tuple[float, ...]
    controllers: tuple[str, ...]
    families: tuple[dict, ...]
    variants: tuple[Variant, ...]
    building: dict
    chunk_size: int = 25
    drift_threshold: float = 0.01


@dataclass(frozen=True)
class Task:
    motion: Path
    scale: float
    controller: str
    variant: Variant
    motion_sha256: str
    study_building: dict = field(default_factory=dict)  # the study's [building]; the variant's goes over it
    synthetic: SyntheticMotion | None = None  # a synthetic motion, made on the worker (``motion`` is its file)
    id: str = field(default="", compare=False)  # from content (``identity.task_id``), computed when not given

    def __post_init__(self):
        if not self.id:
            from mrptmd.validation.ensemble.identity import task_id

            object.__setattr__(self, "id", task_id(self))

    @property
    def building(self) -> dict:
        """The building as simulated: the study's [building] table with the variant's over it."""
        return {**self.study_building, **self.variant.building}


def parse_controller(text: str) -> tuple[str, float | None]:
    """('passive', current) for 'passive:0.3'; (name, None) for a named controller; ValueError otherwise."""
    if isinstance(text, str) and text.startswith("passive:"):
        try:
            current = float(text.split(":", 1)[1])
        except ValueError:
            raise InputError(f"controller {text!r}: 'passive:' takes a current in A, e.g. 'passive:0.3'") from None
        if not 0.0 <= current <= 3.0:
            raise InputError(f"controller {text!r}: current {number(current)} A outside the damper's [0, 3] A")
        return "passive", current
    if text not in NAMED_CONTROLLERS:
        raise InputError(f"controller {text!r}: use one of {', '.join(NAMED_CONTROLLERS)} or 'passive:<A>'")
    return text, None


def _controller_problem(text: str) -> str | None:
    try:
        parse_controller(text)
    except InputError as err:
        return f"is not a controller ({err})"
    return None


STUDY_FIELDS = (
    text("records", "a folder of record files, relative to the study file (every record a motion)", OURS),
    numbers(
        "scales", 0.0, MAX_SCALE, "", "factors on every motion's acceleration", OURS, default=[1.0], distinct=False
    ),
    choices(
        "controllers",
        None,
        f"the controllers run: {', '.join(NAMED_CONTROLLERS)} or 'passive:<A>' (a held current)",
        OURS,
        default=["passive_off", "passive_on", "stft"],
        check=_controller_problem,
        distinct=False,  # 'passive:0.3' and 'passive:0.30' are one controller too: the duplicates check says so
    ),
    fields_field("chunk_size", 1, 10000, "", "tasks per Dask task", OURS, default=25, lower_open=False, integer=True),
    fields_field(
        "drift_threshold",
        0.0,
        0.5,
        "",
        "peak inter-storey drift ratio the fragility curves count",
        "ours (0.01: Ohtori et al.'s benchmark building's)",
        default=0.01,
        upper_open=True,
    ),
)
# What a study's [building] (and a variant's) may hold: the identified building's fields and the shaker's gain,
# each declared once where it belongs.
BUILDING_FIELDS = (*IDENTIFIED_FIELDS, next(row for row in SIMILITUDE_FIELDS if row["name"] == "amplitude_factor"))
FAMILY_FIELDS = (
    choice("site", tuple(SITES), "the synthetic site (Kanai-Tajimi soil, envelope, PGA)", "synthetic_motions.SITES"),
    fields_field("count", 1, 10000, "", "motions of the family", OURS, default=1, lower_open=False, integer=True),
    fields_field("seed", 0, 2**63 - 1, "", "the first motion's seed", OURS, default=0, lower_open=False, integer=True),
)
VARIANT_FIELDS = (
    text("name", "the variant's name in the tables", OURS),
    table("device", "device parameters over the paper's ([device] keys)", "the parameter table"),
    table("form", "a device form: name (of the forms) and its constants", "device.forms"),
    table("building", "[building] keys over the study's", OURS),
)
STUDY_KEYS, BUILDING_KEYS = key_names(STUDY_FIELDS), key_names(BUILDING_FIELDS)
FAMILY_KEYS, VARIANT_KEYS = key_names(FAMILY_FIELDS), key_names(VARIANT_FIELDS)


def _table(where: str, key: str, value, problems) -> dict:
    """A value that must be a TOML table ([key] or key = { ... }); {} and a problem otherwise."""
    if isinstance(value, dict):
        return value
    problems.append(f"{where} {key} = {shown(value)}: must be a table ([{key}] or {key} = {{ ... }})")
    return {}


def _array_of_tables(path, key: str, value, problems) -> list[dict]:
    """A value that must be an array of tables ([[key]] sections); the tables that are, and a problem for the rest."""
    if isinstance(value, dict):
        problems.append(f"{path}: [{key}] is a table; write [[{key}]] (an array of tables), one per entry")
        return []
    if not isinstance(value, list):
        problems.append(f"{path}: {key} = {shown(value)}: must be an array of tables, written as [[{key}]] sections")
        return []
    for k, entry in enumerate(value):
        if not isinstance(entry, dict):
            problems.append(f"{path}: [[{key}]] #{k + 1} = {shown(entry)}: must be a table ([[{key}]] section)")
    return [entry for entry in value if isinstance(entry, dict)]


def _check_study(path, study, problems) -> dict:
    return {"records": None, **check_table(f"{path}: [study]", study, STUDY_FIELDS, problems, defaults=True)}


def _check_families(path, families, problems) -> list[dict]:
    out = []
    for k, family in enumerate(families):
        where = f"{path}: [[families]] #{k + 1}"
        checked = check_table(where, family, FAMILY_FIELDS, problems, defaults=True)
        if "site" not in family:
            problems.append(f"{where} site: missing; one of {', '.join(SITES)}")
        out.append({"site": checked.get("site"), "count": checked["count"], "seed": checked["seed"]})
    return out


def _check_form(where, form, problems) -> None:
    name = form.get("name")
    if not (isinstance(name, str) and name in FORMS):
        problems.append(f"{where} form: name = {shown(name)}: one of {', '.join(FORMS)}")
        return
    known = ("name", *(f.name for f in fields(DeviceForm) if f.name != "name"))
    unknown = unknown_keys(f"{where} form:", form, known)
    problems += unknown
    may_be_infinite = ("carrier_stiffness_nm_per_rad", "exponent")  # inf: no carrier spring, the Jenkin slider
    bad = [
        key
        for key in form
        if key in known
        and key != "name"
        and not (is_number(form[key]) and (math.isfinite(form[key]) or key in may_be_infinite))
    ]
    problems += [f"{where} form: {key} = {shown(form[key])}: not a finite number" for key in bad]
    if unknown or bad:
        return
    try:
        DeviceForm(**form)
    except ValueError as err:
        problems.append(f"{where} form: {err}")


def _check_variants(path, variants, problems) -> list[Variant]:
    out = []
    for k, variant in enumerate(variants):
        where = f"{path}: [[variants]] #{k + 1}"
        checked = check_table(where, variant, VARIANT_FIELDS, problems)
        name = checked.get("name", f"variant {k + 1}")
        device, form = dict(checked.get("device", {})), dict(checked.get("form", {}))
        try:
            parameter_values(device)
        except ParameterError as err:
            problems += [f"{where} device: {p}" for p in err.problems]
        unused = simulation.unused_device_changes(device)
        if unused:
            problems.append(f"{where} device: {', '.join(unused)}: {simulation.UNUSED_WHY}")
        if form:
            _check_form(where, form, problems)
        building = _check_building(f"{where} building", dict(checked.get("building", {})), problems)
        out.append(Variant(str(name), device, form, building))
    names = [v.name for v in out]
    if len(set(names)) != len(names):
        problems.append(f"{path}: [[variants]] names must differ, got {names}")
    return out or [Variant("as derived")]


def _check_building(where, building, problems) -> dict:
    return check_table(where, building, BUILDING_FIELDS, problems)


def _check_duplicates(path, study, families, variants, problems) -> None:
    """A controller, scale, family site or variant given twice would run the same tasks twice."""
    seen: dict = {}
    for c in study["controllers"]:
        try:
            kind, current = parse_controller(c)
        except (TypeError, ValueError):
            continue  # reported by _check_study
        seen.setdefault((kind, current), []).append(c)
    for given in seen.values():
        if len(given) > 1:
            problems.append(f"{path}: [study] controllers: {' and '.join(map(repr, given))} are one controller twice")
    scales = [float(s) for s in study["scales"] if isinstance(s, int | float) and not isinstance(s, bool)]
    twice = sorted({s for s in scales if scales.count(s) > 1})
    if twice:
        problems.append(f"{path}: [study] scales: {', '.join(f'{s:g}' for s in twice)} given twice")
    sites = [f["site"] if isinstance(f["site"], str) else None for f in families]
    for site in sorted({s for s in sites if sites.count(s) > 1 and s in SITES}):
        numbers = [str(k + 1) for k, s in enumerate(sites) if s == site]
        problems.append(
            f"{path}: [[families]] #{', #'.join(numbers)} are all site {site!r}: their motion files would share names "
            f"({site}_000.txt, ...); give one family of that site with a larger count"
        )
    contents: dict = {}
    for v in variants:
        key = json.dumps([v.device, v.form, v.building], sort_keys=True, default=str)
        contents.setdefault(key, []).append(v.name)
    for names in contents.values():
        if len(names) > 1:
            problems.append(
                f"{path}: [[variants]] {' and '.join(map(repr, names))} are the same variant (device, form, building)"
            )


def load_study(path: str | Path) -> StudyConfig:
    path = Path(path)
    data = read_toml(path, "study config")
    problems = []
    problems += unknown_keys(f"{path}:", data, ("study", "building", "families", "variants"))
    study = _check_study(path, _table(f"{path}:", "study", data.get("study", {}), problems), problems)
    families = _check_families(path, _array_of_tables(path, "families", data.get("families", []), problems), problems)
    variants = _check_variants(path, _array_of_tables(path, "variants", data.get("variants", []), problems), problems)
    building = _check_building(
        f"{path}: [building]", _table(f"{path}:", "building", data.get("building", {}), problems), problems
    )
    _check_duplicates(path, study, families, variants, problems)
    records = study["records"]
    folder = None
    if records is not None:
        folder = (path.parent / records).resolve()
        if folder.exists() and not folder.is_dir():
            problems.append(f"{path}: [study] records = {records!r}: {folder} is a file, a folder of records is needed")
        elif not folder.is_dir():
            problems.append(f"{path}: [study] records = {records!r}: no folder {folder}")
    if folder is None and not families and not any("families" in p for p in problems):
        problems.append(f"{path}: no motions: give [study] records (a folder) or [[families]] of synthetic motions")
    if problems:
        raise StudyConfigError(problems)
    return StudyConfig(
        path,
        folder,
        tuple(float(s) for s in study["scales"]),
        tuple(study["controllers"]),
        tuple(families),
        tuple(variants),
        building,
        study["chunk_size"],
        float(study["drift_threshold"]),
    )


class Ahead:
    """Progress of what a study does before its first task (reading record files, computing task ids), on
    ``stream``: quiet for the first second, then a line at each tenth of the work or every 3 s, whichever comes
    first, and one at the end. ``stream=None`` prints nothing."""

    def __init__(self, what: str, total: int, stream=None, quiet_s: float = 1.0, every_s: float = 3.0):
        self.what, self.total, self.stream, self.quiet_s, self.every_s = what, total, stream, quiet_s, every_s
        self.done, self.decile, self.started = 0, 0, time.perf_counter()
        self.last = self.started
        self.spoke = False

    def step(self, n: int = 1) -> None:
        self.done += n
        if self.stream is None:
            return
        now = time.perf_counter()
        decile = 10 * self.done // max(self.total, 1)
        finished = self.done >= self.total
        if now - self.started < self.quiet_s and not (finished and self.spoke):
            return
        if not (finished or decile > self.decile or now - self.last >= self.every_s or not self.spoke):
            return
        self.decile, self.last, self.spoke = decile, now, True
        share = 100 * self.done / max(self.total, 1)
        elapsed = now - self.started
        self.stream.write(f"[study] {self.what}: {self.done}/{self.total} ({share:.0f} %), {elapsed:.0f} s\n")
        self.stream.flush()


def motion_files(config: StudyConfig, motions_folder: Path) -> list[Path | SyntheticMotion]:
    """The record files of the folder, then every synthetic family's motions, by their generator inputs: nothing is
    written here; a motion's file is written into ``motions_folder`` when one of its tasks runs."""
    files: list = record_files(config.records) if config.records else []
    if config.records and not files and not config.families:
        raise InputError(
            f"{config.path}: [study] records folder {config.records} holds no record files "
            "(.dat, .txt, .AT2, .csv) and there are no [[families]]: the study has no motions"
        )
    for entry in config.families:
        files += synthetic_motions.family(motions_folder, SITES[entry["site"]], entry["count"], entry["seed"])
    return files


def tasks(config: StudyConfig, files: list, stream=None) -> list[Task]:
    """Every motion x scale x controller x variant; a motion listed twice or two files of one motion (the same
    bytes under two names) are refused: their tasks would be one task twice. A record file is known by its bytes,
    a synthetic motion by its generator inputs (``SyntheticMotion.sha256``); progress lines go to ``stream``."""
    motions = [m if isinstance(m, SyntheticMotion) else Path(m) for m in files]
    files = [m for m in motions if isinstance(m, Path)]
    listed = Counter(m if isinstance(m, Path) else m.path for m in motions)
    twice = sorted({f.name for f, n in listed.items() if n > 1})
    if twice:
        raise InputError(f"{config.path}: motion files listed twice: {', '.join(twice)}")
    reading = Ahead("reading record files", len(files), stream)
    digests = {}
    for f in files:
        digests[f] = hashlib.sha256(read_input(f, "motion file", binary=True)).hexdigest()
        reading.step()
    by_digest: dict[str, list[str]] = {}
    for f, digest in digests.items():
        by_digest.setdefault(digest, []).append(f.name)
    same = [" and ".join(names) for names in by_digest.values() if len(names) > 1]
    if same:
        raise InputError(f"{config.path}: {'; '.join(same)} are the same motion (identical bytes); keep one of each")
    per_motion = len(config.scales) * len(config.controllers) * len(config.variants)
    ids = Ahead("computing task ids", len(motions) * per_motion, stream)
    work = []
    for m in motions:
        path, digest, spec = (m.path, m.sha256, m) if isinstance(m, SyntheticMotion) else (m, digests[m], None)
        work += [
            Task(path, scale, controller, variant, digest, config.building, spec)
            for scale in config.scales
            for controller in config.controllers
            for variant in config.variants
        ]
        ids.step(per_motion)
    return work
