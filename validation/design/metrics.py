"""What a design is judged by: per-motion quantities, and the statistics over a set of motions that make them
objectives and constraints ("p90:rms_disp_top" is the 90th percentile over the motions of the 5th floor's RMS
displacement over the no-TMD building's).

Every ratio is against the same motion through the building with the paper's device held rigid (the "no TMD" of
Tables 1-4): one reference for every candidate, so that a heavier pendulum is not judged against a heavier
building. Statistics are numpy's (linear interpolation between order statistics).

A statistic is taken over the motions of one cell (a building scenario at an intensity level); an objective is
then aggregated over the cells: over the levels by their hazard weights (an expected value) or the worst level,
then over the scenarios by the median or the worst. A constraint holds in every cell: its value is the largest
over all of them (the stroke at the largest level in the softest scenario, as a designer checks it).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mrptmd.base.errors import InputError

# name -> (description, unit); ratios are over the no-TMD building's response to the same motion.
QUANTITIES = {
    "rms_disp_top": ("5th-floor RMS displacement over no TMD", ""),
    "peak_disp_top": ("5th-floor peak displacement over no TMD", ""),
    "peak_drift": ("largest peak inter-storey drift ratio over no TMD", ""),
    "peak_acc": ("largest peak absolute floor acceleration over no TMD", ""),
    "rms_acc_top": ("5th-floor RMS absolute acceleration over no TMD", ""),
    "pendulum_angle_deg": ("largest pendulum angle", "deg"),
    "peak_current_a": ("largest damper current", "A"),
    # 0 for a controller that never moves its current: a semi-active design that is in fact a passive one.
    "current_range_a": ("range of the damper current over the motion", "A"),
    # What the motion asks of the device's hardware (``demands``): 0 for the no-TMD building, and the coil's two for
    # a passive 0 A design.
    "pendulum_stroke_mm": ("largest horizontal excursion of the pendulum mass in its frame, l_p |sin theta|", "mm"),
    "damper_torque_nm": ("largest torque the MR damper carries", "N*m"),
    "coil_energy_j": ("energy the damper's coils take over the motion, I^2 R", "J"),
    "coil_mean_power_w": ("mean power in the damper's coils over the motion", "W"),
}
# Of the design itself, not of a motion: the same for every statistic.
DESIGN_QUANTITIES = {"pendulum_mass_kg": ("pendulum mass", "kg"), "spring_nm_per_rad": ("torsional spring", "N*m/rad")}
STATISTICS = {"p50": 50.0, "p90": 90.0, "max": 100.0, "mean": None}


def parse(spec: str) -> tuple[str, str]:
    """('p90', 'rms_disp_top') of 'p90:rms_disp_top'; a design quantity stands alone ('pendulum_mass_kg')."""
    if not isinstance(spec, str):
        raise InputError(f"{spec!r}: a quantity as 'statistic:quantity', e.g. 'p90:rms_disp_top'")
    if spec in DESIGN_QUANTITIES:
        return "", spec
    statistic, _, quantity = spec.partition(":")
    if statistic not in STATISTICS or quantity not in QUANTITIES:
        raise InputError(
            f"{spec!r}: 'statistic:quantity' with a statistic of {', '.join(STATISTICS)} and a quantity of "
            f"{', '.join(QUANTITIES)}; or one of {', '.join(DESIGN_QUANTITIES)}"
        )
    return statistic, quantity


def describe(spec: str) -> str:
    statistic, quantity = parse(spec)
    if not statistic:
        return "{} [{}]".format(*DESIGN_QUANTITIES[quantity])
    description, unit = QUANTITIES[quantity]
    word = {"p50": "median", "p90": "90th percentile", "max": "largest", "mean": "mean"}[statistic]
    if description.startswith("largest "):  # the per-motion largest, over the motions: one word says both
        description = description.removeprefix("largest ")
        word = {"max": "largest", "p50": "median largest", "p90": "90th percentile largest"}.get(statistic, word)
    return f"{word} {description}" + (f" [{unit}]" if unit else "")


def statistic(values, name: str) -> float:
    values = np.asarray(values, dtype=float)
    if values.size == 0 or not np.all(np.isfinite(values)):
        return float("nan")
    percentile = STATISTICS[name]
    return float(values.mean() if percentile is None else np.percentile(values, percentile))


def value_of(spec: str, per_motion: dict[str, np.ndarray], candidate: dict) -> float:
    """One objective or constraint value of a candidate from its per-motion quantities."""
    name, quantity = parse(spec)
    if not name:
        return float(candidate["m_p"] if quantity == "pendulum_mass_kg" else candidate["k_t"])
    return statistic(per_motion[quantity], name)


LEVEL_RULES = ("weighted", "worst")
SCENARIO_RULES = ("median", "worst")


@dataclass(frozen=True)
class Aggregation:
    """How an objective's per-cell values become one: the levels' (name, weight), and the two rules."""

    levels: tuple[tuple[str, float], ...]
    scenarios: tuple[str, ...]
    level_rule: str = "weighted"
    scenario_rule: str = "median"

    def objective(self, by_cell: dict[str, float]) -> float:
        """One objective from its values by cell label ("level/scenario"); NaN if any cell is NaN."""
        per_scenario = []
        weights = np.array([w for _, w in self.levels], dtype=float)
        for scenario in self.scenarios:
            values = np.array([by_cell[f"{level}/{scenario}"] for level, _ in self.levels], dtype=float)
            if self.level_rule == "worst":
                per_scenario.append(values.max())
            else:
                per_scenario.append(float(weights @ values / weights.sum()))
        per_scenario = np.array(per_scenario)
        if not np.all(np.isfinite(per_scenario)):
            return float("nan")
        return float(per_scenario.max() if self.scenario_rule == "worst" else np.median(per_scenario))

    def describe(self) -> str:
        levels = (
            "the worst level"
            if self.level_rule == "worst"
            else "the levels weighted " + ", ".join(f"{n} {w:g}" for n, w in self.levels)
        )
        scenarios = "the worst scenario" if self.scenario_rule == "worst" else "the median scenario"
        return f"{levels}, then {scenarios} of {', '.join(self.scenarios)}"


def cell_values(spec: str, per_cell: dict[str, dict[str, np.ndarray]], candidate: dict) -> dict[str, float]:
    """A spec's value in each cell (cell label -> value)."""
    return {label: value_of(spec, quantities, candidate) for label, quantities in per_cell.items()}


def constraint_value(by_cell: dict[str, float]) -> float:
    """A constraint holds in every cell: its largest value over them."""
    values = np.array(list(by_cell.values()), dtype=float)
    return float(values.max()) if values.size and np.all(np.isfinite(values)) else float("nan")


# Demands (a stroke, a current) are judged where they are largest; performance ratios by the objectives' rule.
DEMANDS = (
    "pendulum_angle_deg",
    "peak_current_a",
    "current_range_a",
    "pendulum_stroke_mm",
    "damper_torque_nm",
    "coil_energy_j",
    "coil_mean_power_w",
)


def aggregate(spec: str, by_cell: dict[str, float], aggregation: Aggregation) -> float:
    """A reported spec's one value over the cells: a demand's largest, a ratio's by the objectives' rule."""
    _, quantity = parse(spec)
    return constraint_value(by_cell) if quantity in DEMANDS else aggregation.objective(by_cell)


def normalised_violation(value: float, limit: float) -> float:
    """A constraint value <= limit as value / limit - 1 <= 0 (a share of the limit), so that limits in degrees and
    in ratios weigh alike in the search's total violation; the plain difference for a limit of 0."""
    return value / abs(limit) - np.sign(limit) if limit != 0 else value


def reference(spec: str, space) -> float:
    """An objective's reference point for the hypervolume: the no-TMD building (1) for a ratio, the largest
    physical value for a demand or a design quantity."""
    _, quantity = parse(spec)
    if quantity in DESIGN_QUANTITIES:
        name = "m_p" if quantity == "pendulum_mass_kg" else "k_t"
        return float(space.bounds.get(name, (0.0, space.fixed.get(name, 1.0)))[1])
    if quantity == "pendulum_angle_deg":
        return 90.0
    if quantity in ("peak_current_a", "current_range_a"):
        return 3.0
    return 1.0
