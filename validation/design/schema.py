"""The keys of a design file, declared once as fields (``mrptmd.validation.fields``): what ``load_design`` checks
each table against, and what the manual's config reference lists. The relations between keys (a stopping rule
that can hold, the motions' sizes, the buildings a run meets) are ``load_design``'s own."""

from __future__ import annotations

from mrptmd.validation.building.identification import IDENTIFIED_FIELDS
from mrptmd.validation.building.synthetic_motions import SITES
from mrptmd.validation.design import metrics
from mrptmd.validation.design.space import CONTROLLERS
from mrptmd.validation.fields import choice, choices, field, flag, key_names, numbers, text

MAX_POPULATION, MAX_GENERATIONS, MAX_MOTIONS, MAX_SEEDS = 1000, 1000, 2000, 100
MAX_SEED = 2**32 - 1
OURS = "ours"


def _objective_problem(spec: str) -> str | None:
    from mrptmd.base.errors import InputError

    try:
        metrics.parse(spec)
    except InputError as err:
        return f"is not an objective ({err})"
    return None


DESIGN_FIELDS = (
    choices(
        "controllers",
        CONTROLLERS,
        "the controllers searched (more than one: the controller is searched as well)",
        OURS,
        default=["amplitude_aware"],
    ),
    choices(
        "objectives",
        None,
        "statistics minimised over the design motions, such as 'p50:rms_disp_top'",
        OURS,
        default=["p50:rms_disp_top", "p90:peak_drift"],
        check=_objective_problem,
    ),
    field("population", 2, MAX_POPULATION, "", "NSGA-II population", OURS, default=24, lower_open=False, integer=True),
    field(
        "generations",
        1,
        MAX_GENERATIONS,
        "",
        "most generations of the search (a resumed search may be given more)",
        OURS,
        default=12,
        lower_open=False,
        integer=True,
    ),
    field("seed", 0, MAX_SEED, "", "the search's random stream", OURS, default=1, lower_open=False, integer=True),
    numbers(
        "seeds",
        0,
        MAX_SEED,
        "",
        "one search per seed, compared (in place of seed)",
        OURS,
        default=None,
        lower_open=False,
        integer=True,
        most=MAX_SEEDS,
    ),
    text("choose", "the design taken from the front: 'knee' or one of the objectives", OURS, default="knee"),
    numbers(
        "fragility_scales",
        0.0,
        20.0,
        "",
        "factors on the held-out motions for the fragility curves",
        OURS,
        default=[0.5, 1.0, 1.5, 2.0, 3.0],
    ),
    field(
        "drift_threshold",
        0.0,
        0.5,
        "",
        "peak inter-storey drift ratio the fragility curves count",
        "ours (0.004: a serviceability drift)",
        default=0.004,
    ),
    choice(
        "level_aggregate",
        metrics.LEVEL_RULES,
        "the objectives over the levels: hazard-weighted mean or the worst",
        OURS,
        default="weighted",
    ),
    choice(
        "scenario_aggregate",
        metrics.SCENARIO_RULES,
        "then over the scenarios: their median or the worst",
        OURS,
        default="median",
    ),
    field(
        "tolerance",
        0.0,
        1.0,
        "",
        "converged when the hypervolume grew by less than this share over patience generations (1 would stop "
        "every search at its first chance: the growth is never more than all of it)",
        OURS,
        default=0.002,
        upper_open=True,
    ),
    field(
        "patience",
        1,
        MAX_GENERATIONS,
        "",
        "generations the stopping rule looks back",
        OURS,
        default=5,
        lower_open=False,
        integer=True,
    ),
    field(
        "min_generations",
        1,
        MAX_GENERATIONS,
        "",
        "generations run before the rule may stop",
        OURS,
        default=8,
        lower_open=False,
        integer=True,
    ),
    numbers(
        "detuning",
        0.2,
        5.0,
        "",
        "f_1 ratios (the building's first mode over the nominal one's) of the detuning curves",
        OURS,
        default=[0.8, 0.9, 1.0, 1.1, 1.2],
    ),
    field(
        "equivalence_margin",
        0.0,
        100.0,
        "",
        "percentage points of a reduction within which the verdict calls two dampers equivalent",
        OURS,
        default=2.0,
    ),
    text(
        "device",
        "a parameter file (as identify writes) whose [device] constants the search does not choose, and whose [form] "
        "law every candidate runs with; the path is the design file's folder's",
        "ours (none: the paper's device's)",
    ),
)
STOPPING_KEYS = ("tolerance", "patience", "min_generations")

BASELINE_FIELDS = (
    flag(
        "search",
        "search the best passive pendulum TMD of the chosen design's mass by the same search",
        "ours (Warburton's closed form without it)",
        default=True,
    ),
    field(
        "population",
        2,
        MAX_POPULATION,
        "",
        "its NSGA-II population",
        OURS,
        default=16,
        lower_open=False,
        integer=True,
    ),
    field(
        "generations",
        1,
        MAX_GENERATIONS,
        "",
        "its most generations",
        OURS,
        default=30,
        lower_open=False,
        integer=True,
    ),
)

# required = false: a folder that is not there (the paper's records on a machine without them) is left out.
RECORDS_FIELDS = (
    text("folder", "a folder of record files, relative to the design file", OURS),
    choice("set", ("design", "held_out"), "the set its records join", OURS, default="held_out"),
    flag("required", "refuse the file when the folder is not there", OURS, default=True),
)

# A family may shift its site's soil (Kanai-Tajimi) frequency and damping: held-out motions of other site parameters.
SITE_OVERRIDES = ("site_frequency_hz", "site_damping")
MOTION_FIELDS = (
    choice("site", tuple(SITES), "the synthetic site (Kanai-Tajimi soil, envelope, PGA)", "synthetic_motions.SITES"),
    field(
        "design",
        0,
        MAX_MOTIONS,
        "",
        "motions (seeds seed, seed+1, ...) judging candidates during the search",
        OURS,
        default=8,
        lower_open=False,
        integer=True,
    ),
    field(
        "held_out",
        0,
        MAX_MOTIONS,
        "",
        "the next seeds' motions, judging only the front after the search",
        OURS,
        default=16,
        lower_open=False,
        integer=True,
    ),
    field("seed", 0, 2**62, "", "the first seed", OURS, default=0, lower_open=False, integer=True),
    field("scale", 0.0, 20.0, "", "a factor on the site's PGA", OURS, default=1.0),
    field("site_frequency_hz", 0.05, 20.0, "Hz", "the site's soil frequency, in place of its own", "Kanai-Tajimi"),
    field("site_damping", 0.0, 2.0, "", "the site's soil damping ratio, in place of its own", "Kanai-Tajimi"),
)

LEVEL_FIELDS = (
    field("factor", 0.0, 20.0, "", "a factor on every motion's scale (its PGA)", OURS),
    field("weight", 0.0, 1e6, "", "its hazard weight in the weighted mean over levels", OURS, default=1.0),
)

SCENARIO_FIELDS = (
    text("name", "the building's name (a cell is known as level/scenario)", OURS, forbidden="/"),
    field(
        "f_1_factor",
        0.2,
        5.0,
        "",
        "the nominal first mode times this (storey stiffness x its square)",
        OURS,
    ),
    field("zeta_factor", 0.0, 100.0, "", "the nominal storey dampers times this", OURS),
    *IDENTIFIED_FIELDS,
    text("facts", "validate's seismic_facts.json, relative to the design file: its calibrated building", OURS),
)
SCALED_KEYS = ("f_1_factor", "zeta_factor")

BUILDING_KEYS = ("f_1_hz", "zeta_1", "first_storey_ratio", "k", "c", "m_f", "h_f", "amplitude_factor")
DESIGN_KEYS, BASELINE_KEYS, RECORDS_KEYS = (
    key_names(DESIGN_FIELDS),
    key_names(BASELINE_FIELDS),
    key_names(RECORDS_FIELDS),
)
MOTION_KEYS, SCENARIO_KEYS = key_names(MOTION_FIELDS), key_names(SCENARIO_FIELDS)
