"""A design's configuration (TOML): the building, its site's motions, what may change, what is judged.

    [design]
    controllers = ["amplitude_aware"]      # of passive, stft, amplitude_aware; more than one: searched as well
    objectives = ["p50:rms_disp_top", "p90:peak_drift", "max:peak_current_a"]   # metrics.QUANTITIES, minimised
    population = 24                        # NSGA-II population
    generations = 12                       # a resumed search may be given more
    seeds = [1, 2, 3]                      # the search's random streams: one search each (at most 100), compared
    level_aggregate = "weighted"           # objectives over the levels: "weighted" (hazard weights) or "worst"
    scenario_aggregate = "median"          # then over the scenarios: "median" or "worst"
    tolerance = 0.002                      # converged: the hypervolume grew by less than this share, in (0, 1), over
    patience = 5                           # the last `patience` generations (and at least min_generations ran)
    min_generations = 8
    detuning = [0.8, 0.9, 1.0, 1.1, 1.2]   # f_1 / f_1 nominal for the detuning curves (held-out motions)
    choose = "knee"                        # the design taken from the front: "knee" or one objective (smallest)
    fragility_scales = [0.5, 1.0, 1.5, 2.0, 3.0]    # held-out motions scaled, for the fragility curves
    drift_threshold = 0.004                # peak inter-storey drift ratio the fragility curves count
    equivalence_margin = 2.0               # percentage points: the verdict's "equivalent" when the difference's
                                           # interval and the seed scatter lie within it

    [constraints]                          # upper limits, each a statistic over the design motions, in every cell
    "max:pendulum_angle_deg" = 30.0

    [levels]                               # intensity levels: a factor on every motion's scale (its PGA)
    service = 0.5                          # or { factor = 0.5, weight = 0.5 }: weights for the hazard-weighted mean
    design = 1.0
    maximum = 2.0

    [[scenarios]]                          # buildings beside the nominal one ([building], always the first)
    name = "softer"
    f_1_factor = 0.9                       # the first mode times this (storey stiffness x 0.81, damping ratio kept)
    zeta_factor = 1.0                      # the storey dampers times this
    [[scenarios]]
    name = "calibrated"                    # identified like [building] (f_1_hz, zeta_1, first_storey_ratio), or
    facts = "../build/results/seismic_facts.json"   # validate's calibrated building, read from its facts file

    [baseline]                             # the best passive pendulum TMD of the chosen design's mass, found by the
    population = 16                        # same search (spring, viscous damper and length searched)
    generations = 30

    [building]                             # identified: first mode, damping, first storey (paper's device rigid)
    f_1_hz = 4.22                          # or given storey by storey: k = [5 values] N/m, c = [5 values] N*s/m
    zeta_1 = 0.02
    amplitude_factor = 1.0                 # the shaker's gain on every motion

    [[motions]]                            # synthetic families (synthetic_motions.SITES): split by seed
    site = "firm"
    design = 8                             # seeds seed .. seed+7 judge candidates during the search
    held_out = 16                          # the next 16 seeds judge only the front, after it
    seed = 100

    [records]                              # optional: a folder of record files, every one held out (or "design")
    folder = "../shared/records"
    set = "held_out"

    [variables]                            # [low, high] searched; a number fixes it; omitted: space.VARIABLES
    k_t = [0.4, 6.0]
    r_i = 0.015

    [gears]                                # the allowed set (gears.allowed_gears), or pairs = [[9, 41], ...]
    sun = [9, 21]                          # (pairs, or sun and ring: not both; every pair must be buildable
    ring = [30, 63]                        # with the planets)
    planets = 2
    module = 0.8                           # mm, of gears.MODULES_MM; omitted: the largest whose ring fits
    profile_shift_max = 0.5                # the largest shift a sun or planet is cut with against undercut

Every problem of a file is reported at once, each naming the key and what is allowed. Across its tables: a stopping
rule the file sets (tolerance, patience, min_generations) must be able to hold within the generations, the
baseline's too; every building a run meets (each scenario, the nominal one at each detuning ratio) keeps its first
mode in [building]'s range and below the Nyquist frequency of the motions it meets; every motion at every level and
fragility scale stays a record's size (records.MIN_MOTION_G to MAX_ABS_ACCELERATION_G); the record files are read
with the file, so a damaged one is refused before any motion is made.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from pathlib import Path

from mrptmd.base.errors import InputError, read_input
from mrptmd.generated import parameters as table
from mrptmd.validation.building import identification
from mrptmd.validation.building.controllers import StftController
from mrptmd.validation.building.identification import IDENTIFIED_FIELDS
from mrptmd.validation.building.records import (
    MAX_ABS_ACCELERATION_G,
    MIN_MOTION_G,
    RECORD_SUFFIXES,
    load_file,
    record_files,
)
from mrptmd.validation.building.similitude import SIMILITUDE_FIELDS
from mrptmd.validation.building.synthetic_motions import SITES, family
from mrptmd.validation.design import metrics
from mrptmd.validation.design.evaluate import (
    Cell,
    RecordChangedError,
    RecordMotion,
    Setting,
    check_unchanged,
    record_digest,
)
from mrptmd.validation.design.gears import MODULES_MM, PROFILE_SHIFT_MAX, refusal
from mrptmd.validation.design.schema import (
    BASELINE_FIELDS,
    BUILDING_KEYS,
    DESIGN_FIELDS,
    LEVEL_FIELDS,
    MAX_GENERATIONS,
    MOTION_FIELDS,
    RECORDS_FIELDS,
    SCALED_KEYS,
    SCENARIO_FIELDS,
    SCENARIO_KEYS,
    SITE_OVERRIDES,
    STOPPING_KEYS,
)
from mrptmd.validation.design.space import (
    DEFAULT_PLANETS,
    DESIGNED,
    GEAR_LIMITS,
    SEMI_ACTIVE,
    VARIABLES,
    Space,
    allowed_gears,
)
from mrptmd.validation.device.form_names import form_constants
from mrptmd.validation.fields import allowed, check_table, field_problem, is_number, shown, unknown_keys
from mrptmd.validation.parameters import COIL_GAP_M, read_toml

TABLES = (
    "design",
    "constraints",
    "building",
    "motions",
    "records",
    "variables",
    "gears",
    "levels",
    "scenarios",
    "baseline",
)
NOMINAL = "nominal"
DEFAULT_LEVELS = {"design": 1.0}
# A building identified from its first mode, as [building] and a scenario give it (declared with the building); its
# first mode's range holds for every building a design meets (a scenario's, a detuned one's).
IDENTIFIED = {row["name"]: row for row in IDENTIFIED_FIELDS}
FACTS_FIELD = next(row for row in SCENARIO_FIELDS if row["name"] == "facts")


class DesignConfigError(InputError):
    """A design file with problems; ``problems`` lists each, naming the key and what is allowed."""

    def __init__(self, problems: list[str]):
        self.problems = problems
        super().__init__("invalid design config:\n  " + "\n  ".join(problems))


@dataclass(frozen=True)
class MotionFamily:
    site: str
    design: int
    held_out: int
    seed: int
    scale: float = 1.0
    overrides: tuple[tuple[str, float], ...] = ()  # of the site's soil: (name, value) pairs

    @property
    def site_model(self):
        """The synthetic_motions.Site of this family: the named site with its overrides, under its own name (its
        files must not share names with the plain site's)."""
        base = SITES[self.site]
        if not self.overrides:
            return base
        tag = "_".join(f"{name.split('_')[1][0]}{value:g}".replace(".", "p") for name, value in self.overrides)
        return dataclasses.replace(base, name=f"{self.site}_{tag}", **dict(self.overrides))


@dataclass(frozen=True)
class Level:
    name: str
    factor: float  # on every motion's scale
    weight: float  # in the hazard-weighted mean over levels


@dataclass(frozen=True)
class Scenario:
    name: str
    setting: Setting
    description: str


@dataclass(frozen=True)
class Baseline:
    search: bool
    population: int
    generations: int


@dataclass(frozen=True)
class DesignConfig:
    path: Path
    controllers: tuple[str, ...]
    objectives: tuple[str, ...]
    constraints: tuple[tuple[str, float], ...]
    population: int
    generations: int
    seeds: tuple[int, ...]
    choose: str
    fragility_scales: tuple[float, ...]
    drift_threshold: float
    building: dict
    setting: Setting
    families: tuple[MotionFamily, ...]
    records: Path | None
    records_set: str
    space: Space
    levels: tuple[Level, ...] = (Level("design", 1.0, 1.0),)
    scenarios: tuple[Scenario, ...] = ()
    level_aggregate: str = "weighted"
    scenario_aggregate: str = "median"
    tolerance: float = 0.002
    patience: int = 5
    min_generations: int = 8
    detuning: tuple[float, ...] = (0.8, 0.9, 1.0, 1.1, 1.2)
    baseline: Baseline = Baseline(True, 16, 30)
    equivalence_margin: float = 2.0  # percentage points of a reduction
    # Each [records] file's name and the SHA-256 of its bytes when they were checked: what the search and the
    # held-out judgement must read (``motion_sets``, ``evaluate.check_unchanged``).
    record_digests: tuple[tuple[str, str], ...] = ()

    @property
    def name(self) -> str:
        return self.path.stem

    @property
    def seed(self) -> int:
        return self.seeds[0]

    @property
    def cells(self) -> tuple[Cell, ...]:
        """Every scenario at every level: where each candidate is judged."""
        return tuple(Cell(s.name, lv.name, s.setting, lv.factor) for s in self.scenarios for lv in self.levels)

    @property
    def aggregation(self) -> metrics.Aggregation:
        return metrics.Aggregation(
            tuple((lv.name, lv.weight) for lv in self.levels),
            tuple(s.name for s in self.scenarios),
            self.level_aggregate,
            self.scenario_aggregate,
        )

    @property
    def largest_level(self) -> Level:
        return max(self.levels, key=lambda lv: lv.factor)

    @property
    def reference_level(self) -> Level:
        """The level nearest the motions' own size (factor 1): the detuning curves' and the verdict's headline."""
        return min(self.levels, key=lambda lv: (abs(lv.factor - 1.0), lv.factor))


def _integer(value, low, high) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and low <= value <= high


def _number_in(value, low, high, closed_low=False) -> bool:
    return is_number(value) and math.isfinite(value) and (low <= value if closed_low else low < value) and value <= high


def _design_table(path, data, problems) -> dict:
    where = f"{path}: [design]"
    out = check_table(where, data, DESIGN_FIELDS, problems, defaults=True)
    if "seed" in data and "seeds" in data:
        problems.append(f"{where} seed and seeds: give one (seeds = [1, 2, 3] runs one search per seed)")
    out["seeds"] = out.get("seeds", [out["seed"]])
    choose, objectives = out["choose"], out["objectives"]
    if choose != "knee" and choose not in objectives:
        problems.append(f"{where} choose = {shown(choose)}: 'knee' or one of the objectives {shown(objectives)}")
    return out


def _constraints(path, data, problems) -> tuple[tuple[str, float], ...]:
    out = []
    for spec, limit in data.items():
        try:
            metrics.parse(spec)
        except InputError as err:
            problems.append(f"{path}: [constraints] {err}")
            continue
        if not (is_number(limit) and math.isfinite(limit)):
            problems.append(f"{path}: [constraints] {spec!r} = {shown(limit)}: an upper limit, a finite number")
            continue
        out.append((spec, float(limit)))
    return tuple(out)


def _storeys(path, key, value, problems, allow_zero) -> tuple[float, ...] | None:
    floors = identification.FLOORS
    ok = (
        isinstance(value, list)
        and len(value) == floors
        and all(is_number(v) and math.isfinite(v) and (v >= 0 if allow_zero else v > 0) for v in value)
    )
    if not ok:
        sign = ">= 0" if allow_zero else "> 0"
        problems.append(f"{path}: [building] {key} = {shown(value)}: {floors} finite numbers {sign}, storey 1 first")
        return None
    return tuple(float(v) for v in value)


def _building(path, data, problems) -> tuple[dict, Setting | None]:
    problems += unknown_keys(f"{path}: [building]", data, BUILDING_KEYS)
    # The floors as the parameter table declares them, capped where a design's search would leave the scale model.
    rows = {r["name"]: r for r in table.BUILDING_PARAMETER_TABLE}
    caps = {"m_f": 1e4, "h_f": 100.0}
    fields = (
        *IDENTIFIED_FIELDS,
        next(row for row in SIMILITUDE_FIELDS if row["name"] == "amplitude_factor"),
        *({**rows[name], "upper": cap} for name, cap in caps.items()),
    )
    declared = {row["name"] for row in fields}  # the storeys' k and c are checked as lists below
    values = check_table(f"{path}: [building]", {k: v for k, v in data.items() if k in declared}, fields, problems)
    given = [k for k in ("k", "c") if k in data]
    identified_keys = [k for k in ("f_1_hz", "zeta_1", "first_storey_ratio") if k in data]
    if given and identified_keys:
        problems.append(
            f"{path}: [building] {', '.join(given)} with {', '.join(identified_keys)}: give the storeys (k and c) or "
            "the modes to identify them from, not both"
        )
        return values, None
    if len(given) == 1:
        problems.append(f"{path}: [building] {given[0]} without {'c' if given[0] == 'k' else 'k'}: give both")
        return values, None
    floors = [k for k in ("m_f", "h_f") if k in data]
    if floors and not given:
        # The identification sizes the storeys for the paper's 5 kg floors: another floor mass would move the first
        # mode away from f_1_hz without a word.
        problems.append(
            f"{path}: [building] {', '.join(floors)} without k and c: the identified building has the paper's floors; "
            "give the storeys (k and c) with them"
        )
        return values, None
    m_f = values.get("m_f", rows["m_f"]["value"])
    h_f = values.get("h_f", rows["h_f"]["value"])
    if given:
        k = _storeys(path, "k", data["k"], problems, allow_zero=False)
        c = _storeys(path, "c", data["c"], problems, allow_zero=True)
        if k is None or c is None:
            return values, None
        values.update(k=list(k), c=list(c))
        low, high = IDENTIFIED["f_1_hz"]["lower"], IDENTIFIED["f_1_hz"]["upper"]
        first = float(identification.modal_frequencies_hz(identification.building_vector(k, c, m_f=m_f, h_f=h_f))[0])
        if not low < first <= high:
            problems.append(
                f"{path}: [building] k = {shown(data['k'])}: a first mode of {first:.4g} Hz with the paper's device "
                f"rigid; allowed ({low:g}, {high:g}] Hz (as f_1_hz)"
            )
            return values, None
    else:
        try:
            design = identification.design(
                values.get("f_1_hz", identification.identify()["f_1_hz"]),
                values.get("zeta_1", identification.ASSUMED_ZETA_1),
                values.get("first_storey_ratio", 1.0),
            )
        except InputError as err:
            problems.append(f"{path}: [building] {err}")
            return values, None
        k, c = tuple(float(v) for v in design["stiffness"]), tuple(float(v) for v in design["damping"])
    controller = tuple(sorted(vars(StftController()).items()))
    setting = Setting(k, c, float(m_f), float(h_f), values.get("amplitude_factor", 1.0), controller=controller)
    return values, setting


def _levels(path, data, rule, problems) -> tuple[Level, ...]:
    if not data:
        return tuple(Level(n, f, 1.0) for n, f in DEFAULT_LEVELS.items())
    out = []
    for name, value in data.items():
        if not name or "/" in name:  # a cell is known as level/scenario
            problems.append(f"{path}: [levels] {name!r} = {shown(value)}: a name without '/', such as service")
            continue
        where = f"{path}: [levels] {name}"
        entry = value if isinstance(value, dict) else {"factor": value}
        before = len(problems)
        checked = check_table(where, entry, LEVEL_FIELDS, problems, defaults=True)
        if "factor" not in entry:
            problems.append(f"{where} factor: missing; a level is a factor, or {{ factor = F, weight = W }}")
        if len(problems) > before:
            continue
        out.append(Level(str(name), checked["factor"], checked["weight"]))
    factors = [lv.factor for lv in out]
    if len(set(factors)) != len(factors):
        problems.append(f"{path}: [levels] {shown(data)}: two levels of the same factor")
    weighted = [
        f"{name} weight = {shown(value['weight'])}"
        for name, value in data.items()
        if isinstance(value, dict) and "weight" in value
    ]
    if rule == "worst" and weighted:
        problems.append(
            f"{path}: [levels] {', '.join(weighted)} with [design] level_aggregate = 'worst': the worst level takes "
            "no weights; give the factors alone, or level_aggregate = 'weighted'"
        )
    return tuple(out)


def _calibrated_facts(path, where, facts, problems) -> dict | None:
    """The calibrated building of a validate run's seismic facts (f_1_hz, zeta_1, first_storey_ratio)."""
    if problem := field_problem(where, "facts", facts, FACTS_FIELD):
        problems.append(problem)
        return None
    file = (path.parent / facts).resolve()
    where = f"{where} facts = {facts!r}"
    wanted = "a validate run's seismic_facts.json"
    if file.is_dir():
        problems.append(f"{where}: {file} is a folder; {wanted}")
        return None
    try:
        data = json.loads(read_input(file, "seismic facts file"))
    except InputError as err:
        problems.append(f"{where}: {err}; run `mrptmd validate` first, or give f_1_hz and zeta_1")
        return None
    except ValueError as err:  # json's own error says where the text stops being JSON
        problems.append(f"{where}: {file} is not JSON ({err}); {wanted}")
        return None
    except RecursionError:
        problems.append(f"{where}: {file} is nested too deeply to read (not JSON validate writes); {wanted}")
        return None
    building = data.get("calibrated_building") if isinstance(data, dict) else None
    if not isinstance(building, dict):
        problems.append(f"{where}: {file} holds no calibrated_building table; {wanted}")
        return None
    values = {}
    for key, row in IDENTIFIED.items():
        # Python's json reads NaN and Infinity, and true as a number would pass float(): each checked as a TOML one.
        problem = field_problem(f"{where}: calibrated_building", key, building.get(key), row)
        if problem:
            problems.append(f"{problem} (in {file})")
        else:
            values[key] = float(building[key])
    return values if len(values) == len(IDENTIFIED) else None


def _same_building(a: Setting, b: Setting) -> bool:
    """Every storey's stiffness and damping alike (to rounding): the same building whatever its name."""
    pairs = zip((*a.stiffness, *a.damping), (*b.stiffness, *b.damping), strict=True)
    return all(math.isclose(x, y, rel_tol=1e-9, abs_tol=0.0) for x, y in pairs)


def _scenarios(path, data, nominal: Setting | None, building: dict, problems) -> tuple[Scenario, ...]:
    if nominal is None:
        return ()
    f_1 = nominal.first_mode_hz
    # The nominal first mode's damping ratio (none where given storeys overdamp it: nothing to scale past 0.99).
    zeta_1 = next(iter(identification.damped_ratios(nominal.p_building(None), 1)), 0.0)
    nominal = dataclasses.replace(nominal, tuning_hz=f_1)
    out = [Scenario(NOMINAL, nominal, f"the design's building ([building]), first mode {f_1:.4g} Hz")]
    if isinstance(data, dict):
        problems.append(f"{path}: [scenarios] is a table; write [[scenarios]] (an array of tables), one per building")
        return tuple(out)
    if not isinstance(data, list):
        problems.append(f"{path}: scenarios = {shown(data)}: [[scenarios]] sections, one per building")
        return tuple(out)
    for n, entry in enumerate(data):
        where = f"{path}: [[scenarios]] #{n + 1}"
        if not isinstance(entry, dict):
            problems.append(f"{where} = {shown(entry)}: must be a table")
            continue
        problems += unknown_keys(where, entry, SCENARIO_KEYS)
        name = entry.get("name")
        if name is None:
            problems.append(f"{where} name: missing; {allowed(SCENARIO_FIELDS[0])}")
            continue
        if problem := field_problem(where, "name", name, SCENARIO_FIELDS[0]):
            problems.append(problem)
            continue
        if name in {s.name for s in out}:
            problems.append(f"{where} name = {name!r}: given twice ({NOMINAL!r} is the [building] itself)")
            continue
        scaled = [k for k in ("f_1_factor", "zeta_factor") if k in entry]
        identified = [k for k in ("f_1_hz", "zeta_1", "first_storey_ratio", "facts") if k in entry]
        if scaled and identified:
            problems.append(
                f"{where}: {', '.join(scaled)} with {', '.join(identified)}: a scenario scales the nominal building "
                "or is identified on its own, not both"
            )
            continue
        if not scaled and not identified:
            problems.append(f"{where}: give f_1_factor and/or zeta_factor, or f_1_hz (and zeta_1), or facts")
            continue
        if scaled:
            before = len(problems)
            factors = check_table(where, {k: entry[k] for k in SCALED_KEYS if k in entry}, SCENARIO_FIELDS, problems)
            if len(problems) > before:
                continue
            ratio, zeta = factors.get("f_1_factor", 1.0), factors.get("zeta_factor", 1.0)
            high = IDENTIFIED["zeta_1"]["upper"]
            if zeta_1 * zeta > high:  # the damping ratios scale with the dampers: [building] would refuse this one
                problems.append(
                    f"{where} zeta_factor = {shown(zeta)}: the first mode's damping ratio {zeta_1:.3g} x {zeta:g} = "
                    f"{zeta_1 * zeta:.3g}, past {high:g} (as [building] zeta_1); allowed zeta_factor up to "
                    f"{high / zeta_1:.3g} here"
                )
                continue
            setting = nominal.scaled(float(ratio), float(zeta))
            what = f"the nominal building with its first mode x {ratio:g} and its damping x {zeta:g}"
        else:
            if "facts" in entry:
                values = _calibrated_facts(path, where, entry["facts"], problems)
                if values is None:
                    continue
                if len(identified) > 1:
                    problems.append(f"{where}: facts with {', '.join(k for k in identified if k != 'facts')}: one")
                    continue
                what = f"validate's calibrated building ({entry['facts']})"
            else:
                values = {}
                present = {key: entry[key] for key in IDENTIFIED if key in entry}
                values = check_table(where, present, IDENTIFIED_FIELDS, problems)
                if len(values) < len(identified):
                    continue
                values.setdefault("f_1_hz", f_1)
                values.setdefault("zeta_1", building.get("zeta_1", identification.ASSUMED_ZETA_1))
                what = "identified: " + ", ".join(f"{k} {v:g}" for k, v in values.items())
            try:
                design = identification.design(
                    values["f_1_hz"], values["zeta_1"], values.get("first_storey_ratio", 1.0)
                )
            except InputError as err:
                problems.append(f"{where}: {err}")
                continue
            setting = dataclasses.replace(
                nominal,
                stiffness=tuple(float(v) for v in design["stiffness"]),
                damping=tuple(float(v) for v in design["damping"]),
            )
        same = next((s.name for s in out if _same_building(s.setting, setting)), None)
        if same is not None:  # the median over the buildings would count this one twice
            problems.append(
                f"{where} name = {name!r}: the same building as {same!r} (every storey's stiffness and damping); "
                "a scenario is a building of its own"
            )
            continue
        out.append(Scenario(name, setting, f"{what}: first mode {setting.first_mode_hz:.4g} Hz"))
    return tuple(out)


def _baseline(path, data, problems) -> Baseline:
    out = check_table(f"{path}: [baseline]", data, BASELINE_FIELDS, problems, defaults=True)
    unused = [key for key in ("population", "generations") if key in data]
    if out["search"] is False and unused:
        problems.append(
            f"{path}: [baseline] {' and '.join(unused)} with search = false: no baseline search runs to take them; "
            "give search = true, or leave them out"
        )
    return Baseline(out["search"], out["population"], out["generations"])


def _families(path, data, problems) -> tuple[MotionFamily, ...]:
    if isinstance(data, dict):
        problems.append(f"{path}: [motions] is a table; write [[motions]] (an array of tables), one per site")
        return ()
    if not isinstance(data, list):
        problems.append(f"{path}: motions = {shown(data)}: [[motions]] sections, one per site")
        return ()
    out, sites, numbers = [], [], []
    for n, entry in enumerate(data):
        where = f"{path}: [[motions]] #{n + 1}"
        if not isinstance(entry, dict):
            problems.append(f"{where} = {shown(entry)}: must be a table")
            continue
        before = len(problems)
        checked = check_table(where, entry, MOTION_FIELDS, problems, defaults=True)
        site = checked.get("site")
        if "site" not in entry:
            problems.append(f"{where} site: missing; one of {', '.join(SITES)}")
        overrides = []
        for key in SITE_OVERRIDES:
            if key not in checked:
                continue
            if site is not None and checked[key] == getattr(SITES[site], key):
                # The site's own motions under another name: its design seeds could be another family's held-out.
                problems.append(
                    f"{where} {key} = {shown(entry[key])}: the {site} site's own; leave it out, or give another value"
                )
            else:
                overrides.append((key, checked[key]))
        family_of = MotionFamily(
            str(site), checked["design"], checked["held_out"], checked["seed"], checked["scale"], tuple(overrides)
        )
        if len(problems) > before:  # a family with a problem is left out of what is checked across the file
            continue
        try:
            name = family_of.site_model.name  # the site's own checks too (a frequency past Nyquist)
        except InputError as err:
            problems.append(f"{where}: {err}")
            continue
        out.append(family_of)
        sites.append(name)
        numbers.append(n + 1)
    for site in sorted({s for s in sites if sites.count(s) > 1}):
        problems.append(f"{path}: [[motions]] site {site!r} twice: one family per site (their files would share names)")
    # A seed draws the same white noise whatever the site's soil filters it with (a firm site and one at 3 Hz from one
    # seed correlate at about 0.94): a held-out motion of that seed would be a design motion again.
    for a, first in zip(out, numbers, strict=True):
        for b, second in zip(out, numbers, strict=True):
            design, held = range(a.seed, a.seed + a.design), range(b.seed + b.design, b.seed + b.design + b.held_out)
            low, high = max(design.start, held.start), min(design.stop, held.stop)
            if a is not b and low < high:
                problems.append(
                    f"{path}: [[motions]] #{second} seed = {b.seed}: its held-out seeds {held.start}-{held.stop - 1} "
                    f"meet #{first}'s design seeds {design.start}-{design.stop - 1} (the same seed is the same noise "
                    "whatever the site); give the families seeds apart"
                )
    return tuple(out)


def _records(path, data, problems) -> tuple[Path | None, str]:
    """The records folder (None without one) and the set its files join."""
    checked = check_table(f"{path}: [records]", data, RECORDS_FIELDS, problems, defaults=True)
    required, role, folder = checked["required"], checked["set"], checked.get("folder")
    if "folder" in data and folder is None:  # refused above
        return None, role
    resolved = None
    if folder is None:
        if "set" in data:
            problems.append(f"{path}: [records] set = {shown(role)} without folder: give the folder of record files")
    else:
        resolved = (path.parent / folder).resolve()
        if not required and not resolved.exists():
            resolved = None  # the run says so (``motion_sets``' caller logs the records it has)
        elif resolved.exists() and not resolved.is_dir():
            problems.append(f"{path}: [records] folder = {folder!r}: {resolved} is a file; a folder of record files")
            resolved = None
        elif not resolved.is_dir():
            problems.append(f"{path}: [records] folder = {folder!r}: no folder {resolved}")
            resolved = None
        elif not record_files(resolved):
            problems.append(
                f"{path}: [records] folder = {folder!r}: no record files in {resolved} "
                f"(files ending {', '.join(RECORD_SUFFIXES)})"
            )
            resolved = None
    return resolved, role


def _loaded_records(path, folder: Path | None, problems, digests: dict | None = None) -> list:
    """Every record file of the folder, read now: a damaged one is refused with the file's other problems, before
    any motion is made or run. The SHA-256 of each file's bytes as checked goes into ``digests`` by its name."""
    records = []
    for file in record_files(folder) if folder is not None else []:
        try:
            digest = record_digest(file)  # before it is read: a change after this is refused when it is read again
            records.append(load_file(file))
        except InputError as err:
            problems.append(f"{path}: [records] folder {folder}: {err}")
            continue
        if digests is not None:
            digests[file.name] = digest
    return records


# The controllers that listen through the STFT window (their records must hold a whole window, a band of bins).
WINDOWED_CONTROLLERS = ("stft", "amplitude_aware")


def _records_served(path, folder, records, controllers, setting: Setting, problems) -> None:
    """Every record of the folder against the windowed controllers the search runs, now: a record they cannot
    serve (shorter than the window in model time, a band past its Nyquist frequency) would otherwise be refused
    only when it is played, for a held-out record after the whole search."""
    windowed = [c for c in controllers if c in WINDOWED_CONTROLLERS] if isinstance(controllers, list) else []
    if not windowed or not records:
        return
    try:
        controller = StftController(**dict(setting.controller))
    except InputError:  # refused with the file's other problems
        return
    for record in records:
        try:
            controller.check_record(
                record.dt * setting.time_scale, record.acceleration_g.size, f"record {record.path.name}"
            )
        except InputError as err:
            problems += [
                f"{path}: [records] folder {folder}: {record.path.name}: the {' and '.join(windowed)} "
                f"controller{'s' if len(windowed) > 1 else ''} cannot serve it (model time = record time x "
                f"{setting.time_scale:g}): {line}; remove the file or give a longer, finer record"
                for line in str(err).splitlines()
            ]


def _space(path, variables, gears, controllers, problems) -> Space | None:
    bounds, fixed = {}, {}
    problems += unknown_keys(f"{path}: [variables]", variables, VARIABLES)
    for key, value in variables.items():
        if key not in VARIABLES:
            continue
        v = VARIABLES[key]
        allowed = (
            f"a number, or [low, high] with low < high, in [{v.low:g}, {v.high:g}] {v.unit} ({v.description}: "
            f"{v.source})"
        )
        if is_number(value) and math.isfinite(value) and v.low <= value <= v.high:
            fixed[key] = float(value)
        elif (
            isinstance(value, list)
            and len(value) == 2
            and all(is_number(x) for x in value)
            and v.low <= value[0] < value[1] <= v.high
        ):
            bounds[key] = (float(value[0]), float(value[1]))
        else:
            problems.append(f"{path}: [variables] {key} = {shown(value)}: {allowed}")
    for key, v in VARIABLES.items():
        if key not in bounds and key not in fixed:
            bounds[key] = (v.low, v.high)
    semi_active = [c for c in controllers if c in SEMI_ACTIVE]
    if semi_active and "current_a" in fixed and fixed["current_a"] <= 0:
        problems.append(
            f"{path}: [variables] current_a = {shown(variables['current_a'])}: the largest current of "
            f"{', '.join(semi_active)}; allowed (0, {VARIABLES['current_a'].high:g}] A (0 A only with passive alone)"
        )
    r_i_low = fixed["r_i"] if "r_i" in fixed else bounds["r_i"][0]
    r_o_high = fixed["r_o"] if "r_o" in fixed else bounds["r_o"][1]
    no_room = r_o_high - r_i_low < COIL_GAP_M
    if no_room:
        given = ", ".join(f"{n} = {shown(variables[n])}" for n in ("r_i", "r_o") if n in variables)
        problems.append(
            f"{path}: [variables] {given}: no drums leave the coil's room between them, r_o - r_i >= "
            f"{COIL_GAP_M:g} m (the largest r_o {r_o_high:g} m less the smallest r_i {r_i_low:g} m is "
            f"{r_o_high - r_i_low:.4g} m)"
        )
    gear_keys = ("sun", "ring", "planets", "pairs", "module", "profile_shift_max")
    problems += unknown_keys(f"{path}: [gears]", gears, gear_keys)
    planets = gears.get("planets", DEFAULT_PLANETS)
    if not _integer(planets, 1, 12):
        problems.append(f"{path}: [gears] planets = {shown(planets)}: an integer in 1-12")
        return None
    module = gears.get("module")
    if module is not None and not (is_number(module) and float(module) in MODULES_MM):
        problems.append(
            f"{path}: [gears] module = {shown(module)}: one of {', '.join(f'{m:g}' for m in MODULES_MM)} mm (the "
            "preferred series; omitted: the largest whose ring fits the damper's body)"
        )
        return None
    shift_max = gears.get("profile_shift_max", PROFILE_SHIFT_MAX)
    if not (is_number(shift_max) and math.isfinite(shift_max) and 0 <= shift_max <= 1):
        problems.append(
            f"{path}: [gears] profile_shift_max = {shown(shift_max)}: a number in [0, 1] (the largest profile shift "
            f"coefficient a sun or planet may be cut with against undercut; default {PROFILE_SHIFT_MAX:g})"
        )
        return None
    cut = {"module": module, "profile_shift_max": float(shift_max)}
    if "pairs" in gears:
        pairs = gears["pairs"]
        limits = [key for key in ("sun", "ring") if key in gears]
        if limits:
            problems.append(
                f"{path}: [gears] pairs with {' and '.join(limits)}: give the pairs or the tooth limits, not both"
            )
            return None
        good = (
            isinstance(pairs, list)
            and pairs
            and all(
                isinstance(p, list)
                and len(p) == 2
                and all(_integer(t, 1, 1000) for t in p)
                and p[1] > p[0]
                and (p[1] - p[0]) % 2 == 0
                for p in pairs
            )
        )
        if not good:
            problems.append(
                f"{path}: [gears] pairs = {shown(pairs)}: a non-empty list of [N_S, N_R] tooth counts, integers in "
                "1-1000, with N_R > N_S and N_R - N_S even (the planet has (N_R - N_S)/2 teeth)"
            )
            return None
        if len({tuple(p) for p in pairs}) != len(pairs):
            problems.append(f"{path}: [gears] pairs = {shown(pairs)}: a pair given twice")
            return None
        refused = {tuple(p): refusal(p, planets, **cut) for p in pairs}
        unbuildable = [list(p) for p, reason in refused.items() if reason]
        if unbuildable:
            reasons = "; ".join(f"{p[0]}/{p[1]}: {refused[tuple(p)]}" for p in unbuildable)
            problems.append(
                f"{path}: [gears] pairs = {shown(pairs)}: {shown(unbuildable)} cannot be built with {planets} "
                f"planets ({reasons})"
            )
            return None
        found = sorted({tuple(p) for p in pairs}, key=lambda pair: (pair[1] / pair[0], pair))
    else:
        limits = {}
        for key in ("sun", "ring"):
            value = gears.get(key, list(GEAR_LIMITS[key]))
            if not (
                isinstance(value, list)
                and len(value) == 2
                and all(_integer(t, 1, 1000) for t in value)
                and value[0] <= value[1]
            ):
                problems.append(f"{path}: [gears] {key} = {shown(value)}: [fewest, most] teeth, integers in 1-1000")
                return None
            limits[key] = value
        found = allowed_gears(limits["sun"], limits["ring"], planets, **cut)
        if not found:
            problems.append(
                f"{path}: [gears] sun {limits['sun']}, ring {limits['ring']}, {planets} planets: no gearbox can be "
                "built (the planet needs whole teeth, equal spacing and room between neighbours; every gear cut "
                "without undercut, a tip land and a contact ratio a gear maker accepts; a ring that fits the "
                "damper's body)"
            )
            return None
    space = Space(bounds, fixed, tuple(found), tuple(controllers))
    if not space.names:
        problems.append(
            f"{path}: [variables] every variable fixed, one gear pair and one controller: nothing is left to search"
        )
        return None
    for name in ("r_i", "r_o") if not no_room else ():
        if name not in space.names:  # r_o searched beside r_i is its share of the room, never a point
            continue
        low, high = space.variable_range(name)
        if high - low <= 1e-9 * high:  # searched in name, held in fact
            given = ", ".join(f"{n} = {shown(variables[n])}" for n in ("r_i", "r_o") if n in variables)
            problems.append(
                f"{path}: [variables] {given}: the coil's room between the drums (r_o - r_i >= {COIL_GAP_M:g} m) "
                f"leaves {name} only {low:g} m to search; fix {name} = {low:g}, or widen the other drum's bounds"
            )
            return None
    return space


def rule_generations(patience: int, min_generations: int) -> int:
    """The fewest generations after which the stopping rule can hold: it compares the hypervolume ``patience``
    generations back, once ``min_generations`` have run."""
    return max(min_generations, patience + 1)


def _stopping_rule(path, data, design, generations, command_line, baseline, problems) -> None:
    """A stopping rule the file sets must be able to hold within the most generations the file or the command line
    gives (a shorter run is a look before a resumed one; a file that sets no rule runs to its cap, and says it did
    not converge)."""
    given = [key for key in STOPPING_KEYS if key in data]
    patience, least = design["patience"], design["min_generations"]
    if not given or any(design[key] != data[key] for key in given):
        return  # a key refused on its own says so (its default stands in for it)
    need = rule_generations(patience, least)
    caps = []
    if _integer(generations, 1, MAX_GENERATIONS):
        larger = command_line is not None and command_line > generations
        cap = command_line if larger else generations
        caps.append((f"--generations {cap}" if larger else f"generations = {cap}", cap))
    if baseline.search:  # the baseline's search stops by the same rule
        caps.append((f"[baseline] generations = {baseline.generations}", baseline.generations))
    for name, cap in caps:
        if not (_integer(cap, 1, MAX_GENERATIONS) and need > cap):
            continue
        allowed = (
            f"allowed min_generations up to {cap} and patience up to {cap - 1}, or more generations"
            if cap > 1
            else "one generation has no stopping rule: leave tolerance, patience and min_generations out"
        )
        problems.append(
            f"{path}: [design] {', '.join(f'{key} = {shown(design[key])}' for key in given)} with {name}: "
            f"the stopping rule needs {need} generations (min_generations {least}, and patience {patience} + 1) and "
            f"could never hold; {allowed}"
        )


def _motion_intervals(families, records, records_set, time_scale) -> dict[str, list[tuple[str, float]]]:
    """(name, model-time sample interval [s]) of the motions of each set."""
    sets = {"design": [], "held_out": []}
    for f in families:
        site = f.site_model
        for name, count in (("design", f.design), ("held_out", f.held_out)):
            if count:
                sets[name].append((f"the {site.name} motions", site.dt_s * time_scale))
    sets[records_set] += [(r.path.name, r.dt * time_scale) for r in records]
    return sets


def _buildings_met(path, detuning, scenarios, motions, problems) -> None:
    """Every building a run meets (each scenario's, and the nominal one detuned by each ratio) has its first mode in
    [building]'s range and below the Nyquist frequency of every motion it meets: past it, a motion of that sampling
    holds nothing near the mode, so the run says nothing of a damper tuned to it."""
    if not scenarios:
        return
    low, high = IDENTIFIED["f_1_hz"]["lower"], IDENTIFIED["f_1_hz"]["upper"]
    f_1 = scenarios[0].setting.first_mode_hz
    # (who, first mode [Hz], the sets it meets, detuned?); the nominal building's own range is [building]'s
    buildings = [(f"[[scenarios]] {s.name}", s.setting.first_mode_hz, ("design", "held_out"), False) for s in scenarios]
    buildings = buildings[1:] + [
        (f"[design] detuning {r:g}", f_1 * r, ("held_out",), True) for r in detuning if is_number(r)
    ]
    for who, mode, sets, detuned in buildings:
        per_ratio = f" (ratios up to {high / f_1:.3g} here)" if detuned else ""
        if not low < mode <= high:
            problems.append(
                f"{path}: {who}: a first mode of {mode:.4g} Hz; allowed ({low:g}, {high:g}] Hz, as [building] "
                f"f_1_hz{per_ratio}"
            )
            continue
        met = [m for name in sets for m in motions[name]]
        if not met:
            continue
        motion, dt = max(met, key=lambda m: m[1])
        nyquist = 0.5 / dt
        if mode >= nyquist:
            per_ratio = f" (ratios below {nyquist / f_1:.3g} here)" if detuned else ""
            problems.append(
                f"{path}: {who}: a first mode of {mode:.4g} Hz, at or above the Nyquist frequency {nyquist:g} Hz of "
                f"{motion} (sampled every {dt:g} s of model time): nothing there to excite it; allowed below "
                f"{nyquist:g} Hz{per_ratio}"
            )


def _motion_sizes(path, levels, fragility_scales, families, records, records_set, setting, problems) -> None:
    """Every motion as a run plays it (``Setting.played_pga_g``), times a level's factor (both sets) or a fragility
    scale (the held-out set), is still a record's size: past the no-motion limit, within the limit in g."""
    gain = f" x amplitude_factor {setting.amplitude_factor:g}" if setting.amplitude_factor != 1 else ""
    sources = []  # (what, the played PGA [g] at factor 1, the sets it joins)
    for f in families:
        site = f.site_model
        scale = f" x scale {f.scale:g}" if f.scale != 1 else ""
        sets = {name for name, count in (("design", f.design), ("held_out", f.held_out)) if count}
        what = f"the {site.name} motions ({site.pga_g:g} g{scale}{gain})"
        sources.append((what, setting.played_pga_g(site.pga_g, f.scale), sets))
    for r in records:
        sources.append((f"{r.path.name} ({r.pga_g:.3g} g{gain})", setting.played_pga_g(r.pga_g, 1.0), {records_set}))
    factors = [(f"[levels] {lv.name} = {lv.factor:g}", lv.factor, {"design", "held_out"}) for lv in levels]
    scales = [float(s) for s in fragility_scales if is_number(s)]
    factors += [(f"[design] fragility_scales {s:g}", s, {"held_out"}) for s in scales]
    for who, factor, sets in factors:
        met = [(what, peak) for what, peak, joins in sources if joins & sets]
        if not met:
            continue
        what, peak = max(met, key=lambda m: m[1])
        if peak * factor > MAX_ABS_ACCELERATION_G:
            problems.append(
                f"{path}: {who}: {what} x {factor:g} = {peak * factor:.4g} g, past the {MAX_ABS_ACCELERATION_G:g} g "
                f"a record may hold; allowed up to {MAX_ABS_ACCELERATION_G / peak:.3g} here"
            )
        what, peak = min(met, key=lambda m: m[1])
        if peak * factor <= MIN_MOTION_G:
            problems.append(
                f"{path}: {who}: {what} x {factor:g} = {peak * factor:.3g} g, within the {MIN_MOTION_G:g} g a record "
                f"must vary by (no motion); allowed above {MIN_MOTION_G / peak:.3g} here"
            )


def _with_device_file(path: Path, given: str, space: Space, problems) -> Space:
    """The space with a parameter file's device: its constants that are no design variable held, its [form] run. A
    design variable the file gives is the search's to choose (the file's value is not used: fix it in [variables]
    to keep it); the file's other tables are the design's own ([building], [controller]) and are refused."""
    from mrptmd.validation.parameters import ParameterError
    from mrptmd.validation.studies.parameter_files import SETTING_TABLES, load_settings

    where = f"{path}: [design] device = {shown(given)}"
    file = (path.parent / given).resolve()
    if not file.is_file():
        problems.append(f"{where}: no such file ({file})")
        return space
    try:
        settings = load_settings(file)
    except ParameterError as err:
        problems += [f"{where}: {problem}" for problem in err.problems]
        return space
    except InputError as err:
        problems.append(f"{where}: {err}")
        return space
    others = [name for name in SETTING_TABLES if settings[name]]
    if others:
        problems.append(
            f"{where}: [{'], ['.join(others)}]: a design has its own building, controller and similitude; give the "
            "device alone ([device], [form])"
        )
    hardware = {name: value for name, value in settings["device"].items() if name not in DESIGNED}
    form = settings["form"]
    # A form's default "none" (an infinite stiffness or dashpot) is no value a design's facts or chosen.toml hold.
    constants = {} if form is None else form_constants(form)
    form_table = {"name": form.name, **constants} if form else {}
    given = tuple(name for name in settings["device"] if name in DESIGNED and name not in space.fixed)
    return dataclasses.replace(
        space, hardware=hardware, form=form_table, hardware_source=str(file), file_variables=given
    )


def load_design(path: str | Path, generations: int | None = None) -> DesignConfig:
    """The design file at ``path``, every problem reported at once; ``generations``: the command line's cap in place
    of the file's (checked by the caller)."""
    path = Path(path)
    data = read_toml(path, "design config")
    problems = []
    problems += unknown_keys(f"{path}:", data, TABLES)
    tables = {}
    for key in TABLES:
        value = data.get(key, [] if key in ("motions", "scenarios") else {})
        if key not in ("motions", "scenarios") and not isinstance(value, dict):
            problems.append(f"{path}: {key} = {shown(value)}: must be a table ([{key}])")
            value = {}
        tables[key] = value
    design = _design_table(path, tables["design"], problems)
    file_generations = design["generations"]
    if generations is not None:
        design["generations"] = generations
    constraints = _constraints(path, tables["constraints"], problems)
    building, setting = _building(path, tables["building"], problems)
    families = _families(path, tables["motions"], problems)
    records, records_set = _records(path, tables["records"], problems)
    digests: dict[str, str] = {}
    loaded = _loaded_records(path, records, problems, digests)
    space = _space(path, tables["variables"], tables["gears"], design["controllers"], problems)
    if space is not None and design.get("device"):
        space = _with_device_file(path, design["device"], space, problems)
    levels = _levels(path, tables["levels"], design["level_aggregate"], problems)
    scenarios = _scenarios(path, tables["scenarios"], setting, building, problems)
    baseline = _baseline(path, tables["baseline"], problems)
    _stopping_rule(path, tables["design"], design, file_generations, generations, baseline, problems)
    if setting is not None:
        motions = _motion_intervals(families, loaded, records_set, setting.time_scale)
        _buildings_met(path, design["detuning"], scenarios, motions, problems)
        _motion_sizes(path, levels, design["fragility_scales"], families, loaded, records_set, setting, problems)
        _records_served(path, records, loaded, design["controllers"], setting, problems)
    for spec in design["objectives"] if isinstance(design["objectives"], list) else []:
        if isinstance(spec, str) and spec in metrics.DESIGN_QUANTITIES and baseline.search:
            problems.append(
                f"{path}: [design] objectives: {spec!r} with [baseline] search = true: the baseline holds the "
                "chosen design's mass, so it cannot be judged by it; set [baseline] search = false"
            )
    design_motions = sum(f.design for f in families) + (1 if records and records_set == "design" else 0)
    held_out = sum(f.held_out for f in families) + (1 if records and records_set == "held_out" else 0)
    if not any("motions" in p or "records" in p for p in problems):
        if design_motions == 0:
            problems.append(
                f"{path}: no design motions: give [[motions]] with design > 0 (or [records] set = 'design')"
            )
        if held_out == 0:
            problems.append(f"{path}: no held-out motions: give [[motions]] with held_out > 0 (or [records])")
    if problems:
        raise DesignConfigError(problems)
    return DesignConfig(
        path,
        tuple(design["controllers"]),
        tuple(design["objectives"]),
        constraints,
        design["population"],
        design["generations"],
        tuple(design["seeds"]),
        design["choose"],
        tuple(float(s) for s in design["fragility_scales"]),
        float(design["drift_threshold"]),
        building,
        scenarios[0].setting,
        families,
        records,
        records_set,
        space,
        levels,
        scenarios,
        design["level_aggregate"],
        design["scenario_aggregate"],
        float(design["tolerance"]),
        design["patience"],
        design["min_generations"],
        tuple(float(r) for r in design["detuning"]),
        baseline,
        float(design["equivalence_margin"]),
        tuple(sorted(digests.items())),
    )


# The held-out motions of a family start this far from its design seeds: no design seed is ever a held-out one.
def motion_sets(config: DesignConfig, folder: Path) -> dict[str, tuple]:
    """{"design": motions, "held_out": motions}: each family's first ``design`` seeds, then its next ``held_out``;
    the records folder's files in the set it names. Synthetic motions are made when first needed (in ``folder``)."""
    sets: dict[str, list] = {"design": [], "held_out": []}
    for f in config.families:
        motions = family(Path(folder), f.site_model, f.design + f.held_out, f.seed)
        sets["design"] += [(m, f.scale) for m in motions[: f.design]]
        sets["held_out"] += [(m, f.scale) for m in motions[f.design :]]
    if config.records is not None:
        files = record_files(config.records)
        if not files:
            raise InputError(f"{config.path}: [records] folder {config.records} holds no record files")
        checked = dict(config.record_digests)
        names = {f.name for f in files}
        added = sorted(names - set(checked)) if checked else []
        gone = sorted(set(checked) - names)
        if added or gone:
            what = "; ".join(
                ([f"{', '.join(added)} added"] if added else []) + ([f"{', '.join(gone)} gone"] if gone else [])
            )
            raise RecordChangedError(
                f"{config.records}: the [records] folder is not as it was when the design file was checked "
                f"({what}); put it back as it was, or run again to check it as it is now"
            )
        for file in files:
            motion = RecordMotion(Path(file), checked.get(file.name) or record_digest(file))
            check_unchanged(motion, "since the design file was checked")
            sets[config.records_set].append((motion, 1.0))
    return {name: tuple(entries) for name, entries in sets.items()}
