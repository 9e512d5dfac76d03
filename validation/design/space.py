"""What a design may change: the decision variables, their buildable bounds, the gear sets and the controllers.

A candidate is one point of a mixed-variable search (pymoo's ``Real``, ``Integer`` and ``Choice``): real variables
(pendulum, spring, viscous damper, damper drums, current) within their bounds, one integer that picks a gear pair
from the allowed set (ordered by ratio, so that neighbouring integers are neighbouring gearboxes: integer
crossover and mutation move between neighbours), and, when the search compares controllers, one categorical
choice of controller (no order among controllers, so crossover takes one parent's or the other's, never a blend).

The drums are buildable by construction: the outer radius is searched as its share of the room left above the
inner drum and the coil, r_o = r_lo + s (r_hi - r_lo) with r_lo = max(r_o's lower bound, r_i + coil gap), so no
candidate leaves the coil too little room and none has to be refused after it is drawn.

The gear pairs allowed are those a gear maker would cut for a planetary gearbox of ``planets`` equally spaced
planets inside the damper's body (``gears``: whole teeth and spacing, no undercut within a profile shift limit, tip
land, contact ratio, clearance between planets, the ring inside 47 mm at a standard module). The paper's 9/41
passes with two planets and no other count above one, so two planets is the default reading of its Figure 4.

The damper drums keep the paper's coil: Eq. 1-2 give the flux of its coil and gaps at 0-3 A, and are held for
every candidate. So the drums may change only within the coil's geometry (the body of 47 mm diameter and 38 mm
length, Section 2.2, and the coil's room between the drums, 5 mm in the paper); a larger damper would need the
field analysis again (Figure 3) and is outside what this search can answer.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from mrptmd.generated import parameters as table

# The buildable gear pairs live in gears; named here too, for the code that has always found them here.
from mrptmd.validation.design.gears import (  # noqa: F401
    DEFAULT_PLANETS,
    GEAR_LIMITS,
    MIN_TEETH,
    PAPER_GEAR,
    allowed_gears,
)
from mrptmd.validation.parameters import COIL_GAP_M, parameter_values

CONTROLLERS = ("passive", "stft", "amplitude_aware", "tmd")
# passive: a constant current (the variable ``current_a``); stft: the paper's controller (Eq. 20-23) with the
# candidate's own Eq. 24, its resonance at a held 10 mm (the paper's procedure for its device), up to current_a;
# amplitude_aware: the same window's amplitude too, through the candidate's own I(f, A), up to current_a;
# tmd: a classical passive pendulum TMD (the damper locked: the pendulum on the torsional spring through the
# gearbox, with the viscous damper c_GB), the baseline the MR designs must beat.
SEMI_ACTIVE = ("stft", "amplitude_aware")
# The variables a tmd uses: its drums and current do nothing with the damper locked.
TMD_VARIABLES = ("m_p", "l_p", "k_t", "c_GB")


@dataclass(frozen=True)
class Variable:
    name: str
    unit: str
    low: float
    high: float
    description: str
    source: str


# Bounds of what can be built around the paper's device (its values in brackets).
VARIABLES = {
    v.name: v
    for v in (
        Variable("m_p", "kg", 0.5, 3.5, "pendulum mass", "0.3-2x the paper's 1.75 kg: the 3.2 kg frame carries it"),
        Variable("l_p", "m", 0.04, 0.12, "pendulum length", "the frame's height (Figure 1) around the paper's 70 mm"),
        Variable("k_t", "N*m/rad", 0.4, 6.0, "torsional spring", "catalogue torsion springs around the paper's 1.67"),
        Variable(
            "c_GB",
            "N*m*s/rad",
            0.015,
            1.0,
            "viscous damping on the pendulum",
            "the gearbox's own 0.015 (Section 2.3) plus an optional rotary viscous damper",
        ),
        Variable("r_i", "m", 0.010, 0.0175, "inner drum radius", "inside the coil; the paper's 15 mm"),
        Variable("w_i", "m", 0.005, 0.016, "inner drum length", "within the 38 mm body; the paper's 10 mm"),
        Variable("r_o", "m", 0.015, 0.0215, "outer drum radius", "inside the 47 mm body, 2 mm wall; the paper's 20 mm"),
        Variable("w_o", "m", 0.007, 0.020, "outer drum length", "within the 38 mm body; the paper's 14 mm"),
        Variable("current_a", "A", 0.0, 3.0, "current: constant (passive) or largest (semi-active)", "Eq. 1-2's 0-3 A"),
    )
}
DEVICE_VARIABLES = ("m_p", "l_p", "k_t", "c_GB", "r_i", "w_i", "r_o", "w_o")
# Every device parameter a design chooses: the variables and the gear pair's teeth.
DESIGNED = (*DEVICE_VARIABLES, "N_S", "N_R")


# The search variable standing for r_o when both drums are searched: r_o's share of the room above r_i + the gap.
OUTER_SHARE = "r_o_share"


@dataclass(frozen=True)
class Space:
    """The searched variables (name -> (low, high)), the fixed ones (name -> value), the gears and controllers."""

    bounds: dict
    fixed: dict
    gears: tuple[tuple[int, int], ...]
    controllers: tuple[str, ...]
    # The built device's own constants the search does not choose (a parameter file's: an identified yield law, say)
    # and the damper-spring law every candidate runs with (``DeviceForm`` constants with its name; empty: published).
    hardware: dict = field(default_factory=dict)
    form: dict = field(default_factory=dict)
    hardware_source: str = ""  # the parameter file they came from
    file_variables: tuple[str, ...] = ()  # the design variables that file gives too (the search chooses them)
    names: tuple[str, ...] = field(init=False)

    def __post_init__(self):
        names = []
        for n in (*DEVICE_VARIABLES, "current_a"):
            if n not in self.bounds:
                continue
            names.append(OUTER_SHARE if n == "r_o" and "r_i" in self.bounds else n)
        if len(self.gears) > 1:
            names.append("gear")
        if len(self.controllers) > 1:
            names.append("controller")
        object.__setattr__(self, "names", tuple(names))

    def variable_range(self, name) -> tuple[float, float]:
        """A searched variable's bounds, the drums' narrowed so that every point leaves the coil its room."""
        if name == OUTER_SHARE:
            return 0.0, 1.0
        low, high = self.bounds[name]
        if name == "r_i":  # the largest inner drum still leaves the gap below the largest outer one
            r_o_high = self.fixed.get("r_o", self.bounds.get("r_o", (None, VARIABLES["r_o"].high))[1])
            high = min(high, r_o_high - COIL_GAP_M)
        if name == "r_o" and "r_i" in self.fixed:
            low = max(low, self.fixed["r_i"] + COIL_GAP_M)
        return low, high

    def variables(self) -> dict:
        """The pymoo variables of the search, by name."""
        from pymoo.core.variable import Choice, Integer, Real

        out = {}
        for name in self.names:
            if name == "gear":
                out[name] = Integer(bounds=(0, len(self.gears) - 1))
            elif name == "controller":
                out[name] = Choice(options=list(self.controllers))
            else:
                out[name] = Real(bounds=self.variable_range(name))
        return out

    def candidate(self, x: dict) -> dict:
        """The design a point of the search stands for: every variable by name, the gear's teeth, the controller."""
        values = {**self.hardware, **self.fixed}
        if self.form:
            values["form"] = dict(self.form)
        values.update({n: float(x[n]) for n in self.names if n not in ("gear", "controller", OUTER_SHARE)})
        if OUTER_SHARE in self.names:
            low = max(self.bounds["r_o"][0], values["r_i"] + COIL_GAP_M)
            values["r_o"] = low + float(x[OUTER_SHARE]) * (self.bounds["r_o"][1] - low)
        gear = self.gears[int(x["gear"])] if "gear" in self.names else self.gears[0]
        controller = str(x["controller"]) if "controller" in self.names else self.controllers[0]
        values.update(N_S=float(gear[0]), N_R=float(gear[1]), controller=controller)
        if controller == "tmd":  # with the damper locked its drums and current do nothing: one tmd, one answer
            nominal = parameter_values()
            values.update({n: nominal[n] for n in ("r_i", "w_i", "r_o", "w_o")}, current_a=0.0)
        return values

    def point(self, candidate: dict) -> dict | None:
        """The inverse of ``candidate`` (a known design in the search's terms); None where the space cannot hold it."""
        out = {}
        for n in self.names:
            if n == "gear":
                pair = (int(candidate["N_S"]), int(candidate["N_R"]))
                if pair not in self.gears:
                    return None
                out[n] = self.gears.index(pair)
            elif n == "controller":
                if candidate["controller"] not in self.controllers:
                    return None
                out[n] = candidate["controller"]
            elif n == OUTER_SHARE:
                low = max(self.bounds["r_o"][0], candidate["r_i"] + COIL_GAP_M)
                span = self.bounds["r_o"][1] - low
                out[n] = (candidate["r_o"] - low) / span if span > 0 else 0.0
            else:
                out[n] = float(candidate[n])
            if n not in ("gear", "controller"):
                low, high = self.variable_range(n)
                if not low <= out[n] <= high:
                    return None
        return out


def device_overrides(candidate: dict) -> dict[str, float]:
    """The device parameters of a candidate (its parameter-table names), checked against the table."""
    overrides = {n: float(v) for n, v in candidate.items() if n in table.PARAM_NAMES}
    parameter_values(overrides)
    return overrides


def geometry_violation(candidate: dict) -> float:
    """How far [m] the drums leave less than the coil's room between them (<= 0: buildable; the paper's drums
    where a system does not give its own)."""
    nominal = parameter_values()
    return COIL_GAP_M - (candidate.get("r_o", nominal["r_o"]) - candidate.get("r_i", nominal["r_i"]))


def paper_candidate(controller: str = "stft") -> dict:
    """The paper's device in a candidate's terms, at its 3 A ceiling (or its 1.8 A passive-on tuning; a tmd's
    current does nothing)."""
    nominal = parameter_values()
    values = {n: nominal[n] for n in DEVICE_VARIABLES}
    values.update(N_S=nominal["N_S"], N_R=nominal["N_R"], controller=controller)
    values["current_a"] = {"passive": 1.8, "tmd": 0.0}.get(controller, 3.0)
    return values
