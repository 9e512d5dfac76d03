"""The words and units the design report puts where its files have keys: one table per kind of key.

A file's column (``k_t``, ``held_out p50:rms_disp_top [design/nominal]``, ``c_gb_nms_per_rad``) is never a header
of the report: ``column_label`` gives its label, from these tables and a spec's statistic and quantity. The
quantities' names are the search's (validation.design.metrics); only their labels are here.
"""

from __future__ import annotations

import math
import re

from mrptmd.validation.published.layout import reduction_pct

# Ratio quantities: per motion, the response over the no-TMD building's to the same motion.
RATIOS = {
    "rms_disp_top": "5th-floor RMS displacement",
    "peak_drift": "largest peak inter-storey drift",
    "peak_acc": "largest peak floor acceleration",
    "peak_disp_top": "5th-floor peak displacement",
    "rms_acc_top": "5th-floor RMS acceleration",
}
# The other per-motion quantities (demands) and the design's own quantities an objective may be: label, unit.
DEMANDS = {
    "pendulum_angle_deg": ("pendulum angle (the stroke)", "deg"),
    "peak_current_a": ("damper current", "A"),
    "current_range_a": ("range of the damper current", "A"),
    "pendulum_mass_kg": ("pendulum mass", "kg"),
    "spring_nm_per_rad": ("torsional spring", "N m/rad"),
    "pendulum_stroke_mm": ("pendulum stroke (the mass's excursion in its frame)", "mm"),
    "damper_torque_nm": ("damper torque", "N m"),
    "coil_energy_j": ("coil energy I^2 R over a motion", "J"),
    "coil_mean_power_w": ("mean coil power I^2 R over a motion", "W"),
}
# The controllers a design may run, in words.
CONTROLLERS = {
    "passive": "passive",
    "stft": "STFT (the paper's Eq. 24)",
    "amplitude_aware": "amplitude-aware",
    "tmd": "passive TMD (the damper locked)",
    "eq24": "STFT (the paper's Eq. 24)",
}
# frequency_responses.csv's linear models of the building ("system") and its outputs ("output").
RESPONSE_MODELS = {
    "no_tmd": "no TMD",
    "locked": "the damper locked",
    "mr_equivalent": "the MR device equivalent-linear",
}
RESPONSE_OUTPUTS = {
    "top_displacement": "5th-floor displacement / ground acceleration",
    "top_acceleration": "5th-floor absolute acceleration / ground acceleration",
}
STATISTIC_WORDS = {"p50": "median", "p90": "90th-percentile", "max": "largest", "mean": "mean"}
SETS = {"design": "design motions", "held_out": "held-out motions"}
# Every other column the report shows, labelled with its unit.
COLUMNS = {
    "controller": "controller",
    "m_p": "pendulum mass [kg]",
    "l_p": "pendulum length [m]",
    "k_t": "torsional spring k_t [N m/rad]",
    "c_GB": "viscous damper on the pendulum c_GB [N m s/rad]",
    "r_i": "inner drum radius [m]",
    "w_i": "inner drum length [m]",
    "r_o": "outer drum radius [m]",
    "w_o": "outer drum length [m]",
    "gear": "gear teeth (sun/ring)",
    "N_S": "sun gear teeth",
    "N_R": "ring gear teeth",
    "current_a": "current (passive) or current ceiling [A]",
    "tuning_0a_hz": "10 mm resonance at 0 A [Hz]",
    "tuning_3a_hz": "10 mm resonance at 3 A [Hz]",
    "member": "member",
    "chosen": "the chosen one",
    "search": "search",
    "seed": "seed",
    "generation": "generation",
    "generations": "generations run",
    "converged": "converged (stopping rule)",
    "hypervolume": "hypervolume at the last generation [-]",
    "front_size": "front size at the last generation",
    "feasible": "feasible",
    "status": "status",
    "reason": "why it failed",
    "seconds": "evaluation time [s]",
    "system": "system",
    "set": "motions",
    "level": "intensity level",
    "scenario": "building",
    "factor": "scale factor on the motions",
    "pga_g": "scaled PGA, median over the motions [g]",
    "motions": "motions",
    "exceeding": "motions exceeding",
    "share_exceeding": "share exceeding",
    "floor": "floor",
    "f_ratio": "first mode / nominal first mode",
    "mu": "mass ratio mu [-]",
    "record": "record",
}
# design_facts.json's closed_form_tmd_tuning, item by item.
TUNING = {
    "excitation": "the white noise Warburton's optimum is for",
    "mu": "mass ratio mu: the pendulum over the first-mode modal mass of the building without it [-]",
    "f_1_hz": "first mode of the building without the pendulum (its device's frame counted) [Hz]",
    "f_target_hz": "Warburton's optimal TMD frequency [Hz]",
    "f_tmd_hz": "the TMD's frequency reached (the locked pendulum on its spring) [Hz]",
    "zeta_tmd": "the TMD's damping ratio [-]",
    "k_t_nm_per_rad": "torsional spring k_t [N m/rad]",
    "c_gb_nms_per_rad": "viscous damper c_GB [N m s/rad]",
    "warburton_frequency_reached": "Warburton's frequency reached (else gravity alone tunes it higher)",
}
PERCENT = "{:.1f} %"  # how the report writes a reduction
_SPEC_COLUMN = re.compile(r"^(?:(design|held_out|best) )?(\S+?)(?: \[([^/\]]+)/([^\]]+)\])?$")


def number(value, digits: int = 3) -> str:
    """A number as the report writes it in a sentence: ``digits`` significant digits, 'n/a' for none."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "n/a"
    return f"{value:.{digits}g}"


def plural(n: int, word: str) -> str:
    return f"{n} {word}{'' if n == 1 else 's'}"


def listed(items) -> str:
    """Items as a sentence lists them: 'a, b and c'."""
    items = list(items)
    if len(items) <= 1:
        return "".join(items)
    return ", ".join(items[:-1]) + " and " + items[-1]


def is_ratio(spec: str) -> bool:
    return spec.partition(":")[2] in RATIOS


def spec_words(spec: str) -> str:
    """A spec ('p90:peak_drift') in words, without its unit ('90th-percentile largest peak inter-storey drift')."""
    statistic, _, quantity = spec.partition(":")
    if not quantity:
        statistic, quantity = "", statistic
    word = STATISTIC_WORDS.get(statistic, statistic)
    if quantity in RATIOS:
        return f"{word} {RATIOS[quantity]}"
    if quantity in DEMANDS:
        return f"{word} {DEMANDS[quantity][0]}".strip()
    return spec.replace("_", " ")


def spec_unit(spec: str) -> str:
    quantity = spec.partition(":")[2] or spec
    return DEMANDS[quantity][1] if quantity in DEMANDS else ""


def spec_label(spec: str) -> str:
    """A spec in words with its unit, as a table shows it: a ratio as its reduction over no TMD [%]."""
    if is_ratio(spec):
        return f"{spec_words(spec)}, reduction [%]"
    unit = spec_unit(spec)
    return f"{spec_words(spec)} [{unit}]" if unit else spec_words(spec)


def ratio_label(spec: str) -> str:
    """A ratio spec in words as a ratio (a figure's axis): 1 is no change."""
    statistic, _, quantity = spec.partition(":")
    if quantity in RATIOS:
        return f"{STATISTIC_WORDS.get(statistic, statistic)} {RATIOS[quantity]} / no TMD [-]"
    return spec_label(spec)


def cell_words(level: str, scenario: str) -> str:
    return f"{level} level, {scenario} building"


def _spec_column(column: str):
    """(prefix, spec, level, scenario) of a spec-bearing column ('held_out p90:peak_drift [design/softer]')."""
    match = _SPEC_COLUMN.match(column)
    if match is None or (":" not in match.group(2) and match.group(2) not in DEMANDS):
        return None
    return match.groups()


def column_spec(column: str) -> str | None:
    """The spec a column holds, if it holds one."""
    parts = None if column in COLUMNS else _spec_column(column)
    return parts[1] if parts else None


def column_label(column: str) -> str:
    """A file's column as the report's header."""
    if column in COLUMNS:
        return COLUMNS[column]
    parts = _spec_column(column)
    if parts is None:
        return column.replace("_", " ")
    prefix, spec, level, scenario = parts
    label = spec_label(spec)
    if prefix == "best":
        label = f"best feasible {label}"
    elif prefix:
        label += f", {SETS[prefix]}"
    if level:
        label += f", {cell_words(level, scenario)}"
    return label


def shown_value(spec: str, value):
    """A spec's value as the report writes it: a ratio as its reduction 100 (1 - ratio) %, else the value."""
    if value is None or isinstance(value, float) and not math.isfinite(value):
        return math.nan
    if is_ratio(spec):
        return reduction_pct(1.0, float(value))
    return float(value)


def reduction_text(ratio) -> str:
    """A ratio to the no-TMD building as the report writes its reduction: 100 (1 - ratio) in %, one decimal."""
    if ratio is None or not math.isfinite(float(ratio)):
        return "n/a"
    return PERCENT.format(reduction_pct(1.0, float(ratio)))


def controller_words(name: str) -> str:
    return CONTROLLERS.get(name, str(name).replace("_", " "))


def system_label(name: str) -> str:
    return name.replace("paper device, ", "paper's device, ")


def short_system(name: str) -> str:
    """A system's name without its mass and source: "best passive TMD", "closed-form TMD"."""
    return system_label(name).split(",")[0]
