"""Gearboxes a gear maker would accept: tooth counts, profile shifts, module and size, and the gears' inertia.

The box is the paper's (Section 2.3, Figure 4): sun (spring), ring (pendulum), carrier (damper) and ``planets``
equally spaced planets of N_P = (N_R - N_S)/2 teeth, all spur gears of the ISO 53 basic rack (20 deg pressure angle,
addendum 1, dedendum 1.25, module units). A pair (N_S, N_R) is buildable when every rule below holds; with each
rule, its source and what it makes of the paper's 9/41 with two planets (the default reading of its Figure 4):

1. Equal spacing: (N_S + N_R)/planets whole, so that the planets go in at equal angles. 50/2 is whole.
2. No undercut. The rack cutter undercuts a gear of fewer than 2/sin^2(20 deg) = 17.1 teeth unless it is shifted
   outwards by x >= 1 - z sin^2(20 deg)/2 = (17.1 - z)/17.1 (the undercut limit of generating cutting: KHK Gear
   Technical Reference and SDP/SI Elements of Metric Gear Technology, Section 4, on profile shifting; ISO 21771
   defines the shift). The sun and the planets are cut with that least shift (none from 18 teeth), which may not
   exceed ``PROFILE_SHIFT_MAX`` = 0.5: the value that admits the paper's 9-tooth sun and no fewer teeth (8 need
   0.53), so that no gear is smaller than a gear the paper built. Paper: sun x_S = 0.474, planet x_P = 0.064: passes.
3. One carrier radius. The shifts open the sun-planet centre distance to a_w = a cos(20 deg)/cos(alpha_w), with
   inv(alpha_w) = inv(20 deg) + 2 tan(20 deg) (x_S + x_P)/(N_S + N_P). The planet-ring mesh has the same reference
   centre distance, m (N_R - N_P)/2 = m (N_S + N_P)/2, so it works at the same a_w and alpha_w when the ring is
   shifted by x_R = x_S + 2 x_P (the internal-gear form of the same relation, inv(alpha_w) = inv(20 deg) +
   2 tan(20 deg) (x_R - x_P)/(N_R - N_P)). The sun's and planets' tips are shortened by k = x_S + x_P - y
   (y = (a_w - a)/m) to keep the bottom clearance of 0.25 m (SDP/SI, Section 4). Kinematics (Eq. 6) is untouched:
   the working pitch radii stay proportional to the tooth counts. Paper: alpha_w = 25.15 deg, a_w = 12.98 m,
   x_R = 0.602, k = 0.061.
4. Tip land: the sun's and the planets' teeth keep at least ``TIP_LAND_MIN`` = 0.25 m of tip (a pointed tooth is
   refused; 0.25 m is the customary floor, 0.4 m the customary aim). Paper's sun: 0.288 m (0.17 m were its tip not
   shortened): passes. A 9-tooth sun or planet whose partner has 23 teeth or more (9/55-9/63) keeps 0.242-0.249 m,
   its tip shortened less, and is refused; an 8-tooth sun would keep 0.20 m whatever shift were allowed.
5. Meshes. The ring's inside (tip) diameter is opened, where the standard m (N_R - 2 + 2 x_R) is smaller, to the
   circle through the interference point, sqrt(d_bR^2 + (2 a_w sin(alpha_w))^2) (Dudley, Handbook of Practical Gear
   Design: the smallest inside diameter free of involute interference); both meshes must then keep a transverse
   contact ratio of at least ``CONTACT_RATIO_MIN`` = 1.2 (the customary least: SDP/SI, Section 4; Dudley).
   Trochoid interference arises only when N_R - N_P < 10 (SDP/SI, Section 5.2) and here N_R - N_P = N_S + N_P >= 18;
   the external mesh's tips stay clear of the other gear's generated involute (by at least 0.29 m for suns of 4-30
   teeth, rings to 100 and shifts to 1), so neither is a rule. Paper: the ring's standard inside diameter, 40.20 m,
   already clears the interference circle (40.08 m); contact ratios 1.21 (sun-planet) and 1.60 (planet-ring):
   passes, the sun-planet mesh with little to spare (a 9-tooth sun with a smaller ring, 9/31-9/39, does not).
6. Neighbouring planets clear each other's tips: 2 a_w sin(pi/planets) > d_aP. Paper: two planets clear; five
   16-tooth planets would collide (and 50/3, 50/4 are not whole), so two planets is its reading of Figure 4.
7. Size. The ring's outside diameter is its root diameter m (N_R + 2.5 + 2 x_R) plus a rim of ``RIM_MODULES`` =
   3.5 m on each side (from 3.5 m_n, ISO 6336-3's rim-thickness factor of an internal gear is 1: the rim does not
   weaken the teeth). It must fit ``BODY_DIAMETER_M`` = 47 mm, the damper's major diameter (Section 2.2): the
   gearbox sits on the damper's axis between damper and spring inside the same frame (Figure 1, Section 2.1), whose
   3.2 kg the search holds; a wider ring would need a wider frame. (Figure 1's own dimensions are not in the text
   of the paper.) The module is the largest of the preferred series ``MODULES_MM`` (0.5, 0.6, 0.8 mm of
   JIS B 1701-2 series I, below ISO 54's range; 1, 1.25, 1.5 mm of ISO 54 series I) with which the ring fits, the
   largest teeth being the strongest, or the one the design file gives. 0.5 mm is the smallest module stock
   steel internal gears are sold in (KHK's range, 0.5-3). Paper: outside diameter 51.7 m, so m <= 0.909 mm:
   module 0.8 mm, a ring 41.4 mm across (at 1 mm it would be 51.7 mm and not fit). In the default allowed set (two
   planets) 93 boxes take module 0.6 mm, 79 take 0.8 mm and 5 take 1 mm.

Inertia. The model (Eq. 10-17) has the pendulum's m_p l_p^2 and no gear inertia. Each gear is steel
(``STEEL_DENSITY``), ``FACE_WIDTH_MODULES`` = 12 modules wide (the top of the usual 8-12 m, so an upper bound), the
sun and the planets solid discs of their pitch diameters (no bore), the ring an annulus from its pitch to its
outside diameter. Referred to the pendulum's (ring's) axis through the gear ratios, in the two states the gearbox's
element moves between (Section 2.3): damper held (carrier still, sun at N_R/N_S and planets spinning at N_R/N_P
times the ring) and spring held (sun still, carrier at N_R/(N_R + N_S), planets spinning at N_R/(N_R - N_S) and
orbiting at a_w). ``gear_inertia_ratio`` gives the larger of the two over m_p l_p^2. The paper's box: 0.19 % of its
pendulum's 1.75 kg x (70 mm)^2 with the damper held (0.18 % spring held), 81 % of it the ring's. Across the allowed
set (two planets, each box at its own module) the ratio is 0.07-0.40 % for the paper's pendulum: neglected, a
resonance lower by at most 0.2 %. For the lightest, shortest pendulum the search may build (0.5 kg at 40 mm) it is
0.7-4.3 %, a resonance lower by up to 2.1 %: there the neglect is not small, and a design chosen in that corner
should be tuned with its gears. The carrier's own plate and the damper's rotor are not gears and not counted here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from scipy.optimize import brentq

from mrptmd.base.errors import InputError
from mrptmd.validation.fields import is_number
from mrptmd.validation.parameters import parameter_values

GEAR_LIMITS = {"sun": (9, 21), "ring": (30, 63)}  # teeth: the paper's 9 and 41 inside; a ring within the frame
DEFAULT_PLANETS = 2
PAPER_GEAR = (9, 41)

PRESSURE_ANGLE = math.radians(20.0)
ADDENDUM, DEDENDUM = 1.0, 1.25  # the ISO 53 basic rack, module units
UNDERCUT_TEETH = 2.0 / math.sin(PRESSURE_ANGLE) ** 2  # 17.1: fewer teeth undercut without a profile shift
PROFILE_SHIFT_MAX = 0.5
TIP_LAND_MIN = 0.25  # module units
CONTACT_RATIO_MIN = 1.2
RIM_MODULES = 3.5
BODY_DIAMETER_M = 0.047
MODULES_MM = (0.5, 0.6, 0.8, 1.0, 1.25, 1.5)
STEEL_DENSITY = 7850.0  # kg/m^3
FACE_WIDTH_MODULES = 12.0


def least_shift(teeth: int) -> float:
    """The least profile shift coefficient that keeps a rack-cut gear of ``teeth`` teeth free of undercut."""
    return max(0.0, ADDENDUM - teeth * math.sin(PRESSURE_ANGLE) ** 2 / 2)


def fewest_teeth(profile_shift_max: float = PROFILE_SHIFT_MAX) -> int:
    """The fewest teeth a gear of the box may have without undercut at shifts up to ``profile_shift_max``."""
    # less a hair, so that a product a rounding above a whole number is not taken for the next one
    return math.ceil(UNDERCUT_TEETH * (1 - profile_shift_max) - 1e-9)


# The fewest teeth of any gear of the box: 9, the paper's sun.
MIN_TEETH = fewest_teeth()


def _inv(angle: float) -> float:
    return math.tan(angle) - angle


def working_pressure_angle(teeth_sum: int, shift_sum: float) -> float:
    """The working pressure angle [rad] of an external pair of ``teeth_sum`` teeth shifted by ``shift_sum`` in all
    (an internal pair: the difference of teeth and of shifts, ring less planet)."""
    target = _inv(PRESSURE_ANGLE) + 2 * math.tan(PRESSURE_ANGLE) * shift_sum / teeth_sum
    if shift_sum == 0:
        return PRESSURE_ANGLE
    return brentq(lambda a: _inv(a) - target, 1e-6, math.radians(80.0))


def tip_land(teeth: int, shift: float, tip_diameter: float) -> float:
    """The thickness of a tooth on its tip circle of ``tip_diameter``, both in module units."""
    base = teeth * math.cos(PRESSURE_ANGLE)
    tip_angle = math.acos(base / tip_diameter)
    reference = (math.pi / 2 + 2 * shift * math.tan(PRESSURE_ANGLE)) / teeth
    return tip_diameter * (reference + _inv(PRESSURE_ANGLE) - _inv(tip_angle))


@dataclass(frozen=True)
class Gearbox:
    """A buildable box: teeth, planets, module [mm], profile shifts, working geometry and diameters [mm]."""

    sun: int
    ring: int
    planets: int
    module_mm: float
    shift_sun: float
    shift_planet: float
    shift_ring: float
    working_pressure_angle_deg: float
    centre_distance_mm: float  # sun-planet and planet-ring: the carrier's arm
    tip_diameter_sun_mm: float
    tip_diameter_planet_mm: float
    inside_diameter_ring_mm: float  # the ring's tip circle
    ring_outside_mm: float
    tip_land_sun_mm: float
    tip_land_planet_mm: float
    contact_ratio_sun_planet: float
    contact_ratio_planet_ring: float

    @property
    def pair(self) -> tuple[int, int]:
        return self.sun, self.ring

    @property
    def planet(self) -> int:
        return (self.ring - self.sun) // 2


def _geometry(n_s, n_r, planets, profile_shift_max):
    """The box in module units (every length / m), or the reason it cannot be cut, whatever the module."""
    n_p = (n_r - n_s) // 2
    x_s, x_p = least_shift(n_s), least_shift(n_p)
    for name, teeth, shift in (("sun", n_s, x_s), ("planet", n_p, x_p)):
        if shift > profile_shift_max:
            return None, (
                f"the {teeth}-tooth {name} undercuts unless shifted by x = {shift:.3f}, more than the "
                f"{profile_shift_max:g} allowed (fewer than {fewest_teeth(profile_shift_max)} teeth)"
            )
    x_r = x_s + 2 * x_p
    alpha = PRESSURE_ANGLE
    alpha_w = working_pressure_angle(n_s + n_p, x_s + x_p)
    a_ref = (n_s + n_p) / 2
    a_w = a_ref * math.cos(alpha) / math.cos(alpha_w)
    shortening = x_s + x_p - (a_w - a_ref)
    r_tip = {g: z / 2 + ADDENDUM + x - shortening for g, z, x in (("sun", n_s, x_s), ("planet", n_p, x_p))}
    r_base = {g: z * math.cos(alpha) / 2 for g, z in (("sun", n_s), ("planet", n_p), ("ring", n_r))}
    path = a_w * math.sin(alpha_w)  # the line of action between the base circles' tangent points
    r_in = max(n_r / 2 - ADDENDUM + x_r, math.hypot(r_base["ring"], path))
    lands = {}
    for g, z, x in (("sun", n_s, x_s), ("planet", n_p, x_p)):
        lands[g] = tip_land(z, x, 2 * r_tip[g])
        if lands[g] < TIP_LAND_MIN:
            return None, (
                f"the {z}-tooth {g}'s tip, shifted by x = {x:.3f}, is {lands[g]:.3f} modules wide, under the "
                f"{TIP_LAND_MIN:g} allowed"
            )
    base_pitch = math.pi * math.cos(alpha)
    reach = {g: math.sqrt(r_tip[g] ** 2 - r_base[g] ** 2) for g in r_tip}
    sun_planet = (reach["sun"] + reach["planet"] - path) / base_pitch
    planet_ring = (reach["planet"] - math.sqrt(r_in**2 - r_base["ring"] ** 2) + path) / base_pitch
    for mesh, ratio in (("sun-planet", sun_planet), ("planet-ring", planet_ring)):
        if ratio < CONTACT_RATIO_MIN:
            return None, f"the {mesh} mesh's contact ratio is {ratio:.3f}, under the {CONTACT_RATIO_MIN:g} allowed"
    if planets > 1 and not 2 * a_w * math.sin(math.pi / planets) > 2 * r_tip["planet"]:
        return None, f"{planets} planets of {n_p} teeth strike each other's tips"
    outside = n_r + 2 * (DEDENDUM + x_r) + 2 * RIM_MODULES
    return {
        "shifts": (x_s, x_p, x_r),
        "alpha_w": alpha_w,
        "a_w": a_w,
        "tips": (2 * r_tip["sun"], 2 * r_tip["planet"], 2 * r_in),
        "outside": outside,
        "lands": (lands["sun"], lands["planet"]),
        "contact": (sun_planet, planet_ring),
    }, None


def _teeth_problem(n_s, n_r, planets) -> str | None:
    if not (isinstance(planets, int) and not isinstance(planets, bool) and planets >= 1):
        raise InputError(f"planets = {planets!r}: a whole number of planets >= 1")
    if n_r <= n_s:
        return f"the ring's {n_r} teeth must exceed the sun's {n_s}"
    if (n_r - n_s) % 2:
        return f"N_R - N_S = {n_r - n_s} is odd: the planet has (N_R - N_S)/2 teeth"
    if (n_s + n_r) % planets:
        return f"{planets} planets cannot be equally spaced: (N_S + N_R)/planets = {n_s + n_r}/{planets} is not whole"
    return None


def refusal(pair, planets=DEFAULT_PLANETS, module=None, profile_shift_max=PROFILE_SHIFT_MAX) -> str | None:
    """Why a gear maker would refuse the box (N_S, N_R) with ``planets`` planets (module [mm] given or chosen),
    or None when it can be built."""
    return _build(pair, planets, module, profile_shift_max)[1]


def gearbox(pair, planets=DEFAULT_PLANETS, module=None, profile_shift_max=PROFILE_SHIFT_MAX) -> Gearbox:
    """The box (N_S, N_R) as it would be cut: at ``module`` [mm], or the largest of ``MODULES_MM`` that fits."""
    box, problem = _build(pair, planets, module, profile_shift_max)
    if problem:
        raise InputError(f"gears {pair[0]}/{pair[1]} with {planets} planets cannot be built: {problem}")
    return box


def _build(pair, planets, module, profile_shift_max):
    if module is not None and not (is_number(module) and math.isfinite(module) and module > 0):
        raise InputError(f"module = {module!r}: a module > 0 mm, such as one of {', '.join(map(str, MODULES_MM))}")
    if not (is_number(profile_shift_max) and 0 <= profile_shift_max <= 1):
        raise InputError(f"profile_shift_max = {profile_shift_max!r}: a profile shift coefficient in [0, 1]")
    n_s, n_r = int(pair[0]), int(pair[1])
    problem = _teeth_problem(n_s, n_r, planets)
    if problem:
        return None, problem
    geometry, problem = _geometry(n_s, n_r, planets, profile_shift_max)
    if problem:
        return None, problem
    limit_mm = BODY_DIAMETER_M * 1000
    candidates = (float(module),) if module is not None else tuple(reversed(MODULES_MM))
    fitting = [m for m in candidates if geometry["outside"] * m <= limit_mm + 1e-9]
    if not fitting:
        m = candidates[-1]
        return None, (
            f"the ring is {geometry['outside'] * m:.1f} mm across at module {m:g} mm, wider than the damper's "
            f"{limit_mm:g} mm body"
        )
    m = fitting[0]
    x_s, x_p, x_r = geometry["shifts"]
    tips = [t * m for t in geometry["tips"]]
    return Gearbox(
        n_s,
        n_r,
        planets,
        m,
        x_s,
        x_p,
        x_r,
        math.degrees(geometry["alpha_w"]),
        geometry["a_w"] * m,
        *tips,
        geometry["outside"] * m,
        geometry["lands"][0] * m,
        geometry["lands"][1] * m,
        *geometry["contact"],
    ), None


def allowed_gearboxes(
    sun=GEAR_LIMITS["sun"],
    ring=GEAR_LIMITS["ring"],
    planets=DEFAULT_PLANETS,
    module=None,
    profile_shift_max=PROFILE_SHIFT_MAX,
) -> list[Gearbox]:
    """Every buildable box with sun and ring teeth within the limits, ordered by ratio (then teeth)."""
    boxes = []
    for n_s in range(int(sun[0]), int(sun[1]) + 1):
        for n_r in range(int(ring[0]), int(ring[1]) + 1):
            box, _ = _build((n_s, n_r), planets, module, profile_shift_max)
            if box is not None:
                boxes.append(box)
    return sorted(boxes, key=lambda box: (box.ring / box.sun, box.pair))


def allowed_gears(
    sun=GEAR_LIMITS["sun"],
    ring=GEAR_LIMITS["ring"],
    planets=DEFAULT_PLANETS,
    module=None,
    profile_shift_max=PROFILE_SHIFT_MAX,
) -> list[tuple[int, int]]:
    """(N_S, N_R) pairs a gearbox of ``planets`` equally spaced planets can be built with, ordered by ratio."""
    return [box.pair for box in allowed_gearboxes(sun, ring, planets, module, profile_shift_max)]


def referred_inertia(box: Gearbox, face_width_m: float | None = None) -> dict[str, float]:
    """The gears' inertia [kg*m^2] referred to the pendulum's axis: {"damper_held": ..., "spring_held": ...}."""
    m = box.module_mm / 1000
    width = FACE_WIDTH_MODULES * m if face_width_m is None else float(face_width_m)
    if not (math.isfinite(width) and width > 0):
        raise InputError(f"face_width_m = {face_width_m!r}: a face width > 0 m")

    def disc(teeth):  # mass and inertia about its own axis of a solid disc of the pitch diameter
        radius = m * teeth / 2
        mass = STEEL_DENSITY * math.pi * radius**2 * width
        return mass, mass * radius**2 / 2

    n_s, n_r, n_p = box.sun, box.ring, box.planet
    inner, outer = m * n_r / 2, box.ring_outside_mm / 2000
    ring = STEEL_DENSITY * math.pi * (outer**2 - inner**2) * width * (outer**2 + inner**2) / 2
    _, sun = disc(n_s)
    planet_mass, planet = disc(n_p)
    arm = box.centre_distance_mm / 1000
    damper_held = ring + sun * (n_r / n_s) ** 2 + box.planets * planet * (n_r / n_p) ** 2
    carrier = n_r / (n_r + n_s)
    spring_held = ring + box.planets * (planet * (n_r / (n_r - n_s)) ** 2 + planet_mass * (arm * carrier) ** 2)
    return {"damper_held": damper_held, "spring_held": spring_held}


def gear_inertia_ratio(
    pair,
    module=None,
    planets=DEFAULT_PLANETS,
    face_width_m=None,
    m_p=None,
    l_p=None,
    profile_shift_max=PROFILE_SHIFT_MAX,
) -> float:
    """The gears' inertia at the pendulum's axis (the larger state) over the pendulum's m_p*l_p^2 (the paper's
    1.75 kg at 70 mm where not given): what the model neglects."""
    nominal = parameter_values()
    m_p = nominal["m_p"] if m_p is None else float(m_p)
    l_p = nominal["l_p"] if l_p is None else float(l_p)
    if not (math.isfinite(m_p) and m_p > 0 and math.isfinite(l_p) and l_p > 0):
        raise InputError(f"m_p = {m_p!r} kg, l_p = {l_p!r} m: a pendulum of mass > 0 and length > 0")
    box = gearbox(pair, planets, module, profile_shift_max)
    return max(referred_inertia(box, face_width_m).values()) / (m_p * l_p**2)
