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

    [[families]]                     # synthetic motions (synthetic_motions.SITES), written into the study folder
    site = "soft"
    count = 7
    seed = 100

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
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from mrptmd.errors import InputError, MissingInputError, read_input
from mrptmd.validation.building.records import record_files
from mrptmd.validation.building.synthetic_motions import SITES
from mrptmd.validation.device.forms import FORMS, DeviceForm
from mrptmd.validation.parameters import ParameterError, parameter_values, unknown_key

STUDY_KEYS = ("records", "scales", "controllers", "chunk_size", "drift_threshold")
BUILDING_KEYS = ("f_1_hz", "zeta_1", "first_storey_ratio", "amplitude_factor")
FAMILY_KEYS = ("site", "count", "seed")
VARIANT_KEYS = ("name", "device", "form", "building")
NAMED_CONTROLLERS = ("no_tmd", "passive_off", "passive_on", "stft", "amplitude_aware")
MAX_SCALE = 20.0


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
            raise InputError(f"controller {text!r}: current {current:g} A outside the damper's 0-3 A")
        return "passive", current
    if text not in NAMED_CONTROLLERS:
        raise InputError(f"controller {text!r}: use one of {', '.join(NAMED_CONTROLLERS)} or 'passive:<A>'")
    return text, None


def _check_study(path, study, problems) -> dict:
    for key in study:
        if key not in STUDY_KEYS:
            problems.append(unknown_key(f"{path}: [study]", key, STUDY_KEYS))
    scales = study.get("scales", [1.0])
    if not (
        isinstance(scales, list)
        and scales
        and all(isinstance(s, int | float) and not isinstance(s, bool) for s in scales)
    ):
        problems.append(f"{path}: [study] scales = {scales!r}: a non-empty list of numbers")
        scales = [1.0]
    for s in scales:
        if not 0 < s <= MAX_SCALE:
            problems.append(f"{path}: [study] scales: {s!r} outside (0, {MAX_SCALE:g}]")
    controllers = study.get("controllers", ["passive_off", "passive_on", "stft"])
    if not (isinstance(controllers, list) and controllers):
        problems.append(f"{path}: [study] controllers = {controllers!r}: a non-empty list")
        controllers = []
    for c in controllers:
        try:
            parse_controller(c)
        except ValueError as err:
            problems.append(f"{path}: [study] {err}")
    chunk = study.get("chunk_size", 25)
    if not (isinstance(chunk, int) and not isinstance(chunk, bool) and 1 <= chunk <= 10000):
        problems.append(f"{path}: [study] chunk_size = {chunk!r}: an integer in 1-10000")
    threshold = study.get("drift_threshold", 0.01)
    if not (isinstance(threshold, int | float) and 0 < threshold < 0.5):
        problems.append(f"{path}: [study] drift_threshold = {threshold!r}: a drift ratio in (0, 0.5)")
    return {"scales": scales, "controllers": controllers, "chunk_size": chunk, "drift_threshold": threshold}


def _check_families(path, families, problems) -> list[dict]:
    out = []
    for k, family in enumerate(families):
        where = f"{path}: [[families]] #{k + 1}"
        for key in family:
            if key not in FAMILY_KEYS:
                problems.append(unknown_key(where, key, FAMILY_KEYS))
        site = family.get("site")
        if site not in SITES:
            problems.append(f"{where} site = {site!r}: one of {', '.join(SITES)}")
        count, seed = family.get("count", 1), family.get("seed", 0)
        if not (isinstance(count, int) and 1 <= count <= 10000):
            problems.append(f"{where} count = {count!r}: an integer in 1-10000")
        if not (isinstance(seed, int) and seed >= 0):
            problems.append(f"{where} seed = {seed!r}: an integer >= 0")
        out.append({"site": site, "count": count, "seed": seed})
    return out


def _check_variants(path, variants, problems) -> list[Variant]:
    out = []
    for k, variant in enumerate(variants):
        where = f"{path}: [[variants]] #{k + 1}"
        for key in variant:
            if key not in VARIANT_KEYS:
                problems.append(unknown_key(where, key, VARIANT_KEYS))
        name = variant.get("name", f"variant {k + 1}")
        device, form = dict(variant.get("device", {})), dict(variant.get("form", {}))
        try:
            parameter_values(device)
        except ParameterError as err:
            problems += [f"{where} device: {p}" for p in err.problems]
        if form:
            try:
                if form.get("name") not in FORMS:
                    raise InputError(f"name {form.get('name')!r}: one of {', '.join(FORMS)}")
                DeviceForm(**form)
            except (TypeError, ValueError) as err:
                problems.append(f"{where} form: {err}")
        building = _check_building(f"{where} building", dict(variant.get("building", {})), problems)
        out.append(Variant(str(name), device, form, building))
    names = [v.name for v in out]
    if len(set(names)) != len(names):
        problems.append(f"{path}: [[variants]] names must differ, got {names}")
    return out or [Variant("as derived")]


def _check_building(where, building, problems) -> dict:
    for key, value in building.items():
        if key not in BUILDING_KEYS:
            problems.append(unknown_key(where, key, BUILDING_KEYS))
        elif not (isinstance(value, int | float) and value > 0):
            problems.append(f"{where} {key} = {value!r}: a number > 0")
    zeta = building.get("zeta_1")
    if zeta is not None and not 0 < zeta < 1:
        problems.append(f"{where} zeta_1 = {zeta!r}: a damping ratio in (0, 1)")
    return dict(building)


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
    if not path.is_file():
        raise MissingInputError(f"study config {path} does not exist")
    try:
        data = tomllib.loads(read_input(path, "study config"))
    except tomllib.TOMLDecodeError as err:
        raise InputError(f"{path}: not valid TOML ({err})") from None
    problems = []
    for key in data:
        if key not in ("study", "building", "families", "variants"):
            problems.append(unknown_key(f"{path}:", key, ("study", "building", "families", "variants")))
    study = _check_study(path, data.get("study", {}), problems)
    families = _check_families(path, data.get("families", []), problems)
    variants = _check_variants(path, data.get("variants", []), problems)
    building = _check_building(f"{path}: [building]", data.get("building", {}), problems)
    _check_duplicates(path, study, families, variants, problems)
    records = data.get("study", {}).get("records")
    folder = None
    if records is not None:
        folder = (path.parent / records).resolve()
        if not folder.is_dir():
            problems.append(f"{path}: [study] records = {records!r}: no folder {folder}")
    if folder is None and not families:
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


def motion_files(config: StudyConfig, motions_folder: Path) -> list[Path]:
    """The record files of the folder, then every synthetic family written into ``motions_folder``."""
    from mrptmd.validation.building.synthetic_motions import write_family

    files = record_files(config.records) if config.records else []
    if config.records and not files and not config.families:
        raise InputError(
            f"{config.path}: [study] records folder {config.records} holds no record files "
            "(.dat, .txt, .AT2, .csv) and there are no [[families]]: the study has no motions"
        )
    for family in config.families:
        files += write_family(motions_folder, SITES[family["site"]], family["count"], family["seed"])
    return files


def tasks(config: StudyConfig, files: list[Path]) -> list[Task]:
    """Every motion x scale x controller x variant; a motion listed twice or two files of one motion (the same
    bytes under two names) are refused: their tasks would be one task twice."""
    files = [Path(f) for f in files]
    twice = sorted({f.name for f in files if files.count(f) > 1})
    if twice:
        raise InputError(f"{config.path}: motion files listed twice: {', '.join(twice)}")
    digests = {f: hashlib.sha256(read_input(f, "motion file", binary=True)).hexdigest() for f in files}
    by_digest: dict[str, list[str]] = {}
    for f, digest in digests.items():
        by_digest.setdefault(digest, []).append(f.name)
    same = [" and ".join(names) for names in by_digest.values() if len(names) > 1]
    if same:
        raise InputError(f"{config.path}: {'; '.join(same)} are the same motion (identical bytes); keep one of each")
    return [
        Task(f, scale, controller, variant, digests[f], config.building)
        for f in files
        for scale in config.scales
        for controller in config.controllers
        for variant in config.variants
    ]
