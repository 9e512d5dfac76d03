"""The gearboxes a gear maker would accept (validation/design/gears.py): the paper's box passes at the module its
docstring states; a gear that undercuts past the rule, or a ring that does not fit the damper's body, is refused
(by the module and by a design file); the involute relations agree with a published worked example; the gears'
inertia at the pendulum's axis is the hand computation's."""

from __future__ import annotations

import math
from collections import Counter
from pathlib import Path

import pytest

from mrptmd.base.errors import InputError
from mrptmd.cli import main
from mrptmd.validation.design import gears
from mrptmd.validation.design.config import load_design
from mrptmd.validation.design.gears import PAPER_GEAR, allowed_gearboxes, allowed_gears, gearbox, refusal

SIN2 = math.sin(math.radians(20.0)) ** 2
BODY_MM = 47.0  # the damper's major diameter, Section 2.2


def test_the_papers_box_passes_with_two_planets_at_module_0_8():
    box = gearbox(PAPER_GEAR)
    assert PAPER_GEAR in allowed_gears() and box.planets == 2 and box.planet == 16
    # the least shifts against undercut, by hand: x = 1 - z sin^2(20 deg)/2; the ring's keeps one centre distance
    assert box.shift_sun == pytest.approx(1 - 9 * SIN2 / 2) and box.shift_sun == pytest.approx(0.47, abs=0.005)
    assert box.shift_planet == pytest.approx(1 - 16 * SIN2 / 2)
    assert box.shift_ring == pytest.approx(box.shift_sun + 2 * box.shift_planet)
    assert box.shift_sun <= gears.PROFILE_SHIFT_MAX
    # module 0.8 mm: the ring's root m (41 + 2 (1.25 + x_R)) and a 3.5 m rim each side fit 47 mm; at 1 mm it does not
    outside = 0.8 * (41 + 2 * (1.25 + box.shift_ring) + 2 * 3.5)
    assert box.module_mm == 0.8 and box.ring_outside_mm == pytest.approx(outside) and outside <= BODY_MM
    assert 1.0 * outside / 0.8 > BODY_MM
    assert box.tip_land_sun_mm >= 0.25 * 0.8 and box.tip_land_planet_mm >= 0.25 * 0.8
    assert min(box.contact_ratio_sun_planet, box.contact_ratio_planet_ring) >= 1.2
    # planets on the carrier's circle clear each other's tips (on opposite sides: by far)
    assert 2 * box.centre_distance_mm > box.tip_diameter_planet_mm
    # the ring's teeth stand outside its base circle; its roots clear the planet's tips by the 0.25 m bottom clearance
    assert box.inside_diameter_ring_mm > 0.8 * 41 * math.cos(math.radians(20.0))
    ring_root = 0.8 * (41 + 2 * (1.25 + box.shift_ring)) / 2
    assert ring_root - (box.centre_distance_mm + box.tip_diameter_planet_mm / 2) >= 0.25 * 0.8


def test_the_involute_relations_match_a_published_worked_example():
    """A 12-tooth module-2 pinion shifted by x = 0.3 with an unshifted 36-tooth gear (a public profile-shift
    calculator's example, stated to 3-4 figures): least shift 0.298, working pressure angle 21.787 deg, centre
    distance 48.575 mm, the pinion's tip land (tip unshortened) 0.871 mm."""
    assert gears.least_shift(12) == pytest.approx(0.298, abs=5e-4)
    alpha_w = gears.working_pressure_angle(12 + 36, 0.3)
    assert math.degrees(alpha_w) == pytest.approx(21.787, abs=5e-4)
    assert 2 * (12 + 36) / 2 * math.cos(math.radians(20.0)) / math.cos(alpha_w) == pytest.approx(48.575, abs=5e-4)
    assert 2 * gears.tip_land(12, 0.3, 12 + 2 + 2 * 0.3) == pytest.approx(0.871, abs=5e-4)
    assert gears.least_shift(18) == 0.0 and gears.fewest_teeth() == gears.MIN_TEETH == 9


def test_a_gear_that_undercuts_past_the_rule_is_refused():
    # an 8-tooth sun needs x = 1 - 8 sin^2(20 deg)/2 = 0.53 > 0.5
    reason = refusal((8, 40))
    assert reason and "8-tooth sun undercuts" in reason and f"{1 - 8 * SIN2 / 2:.3f}" in reason
    assert (8, 40) not in allowed_gears((8, 8), (40, 40))
    # with shifts held to 0.3 the paper's 9-tooth sun (0.47) is refused too, and no sun under 12 teeth remains
    assert "9-tooth sun undercuts" in refusal(PAPER_GEAR, profile_shift_max=0.3)
    assert min(s for s, _ in allowed_gears(profile_shift_max=0.3)) == math.ceil(2 / SIN2 * 0.7)
    with pytest.raises(InputError, match="9/41 with 2 planets cannot be built: the 9-tooth sun undercuts"):
        gearbox(PAPER_GEAR, profile_shift_max=0.3)


def test_a_pointed_tooth_or_a_short_contact_is_refused():
    # a larger shift allowed does not make an 8-tooth sun: its tip comes to a point first
    assert "8-tooth sun's tip" in refusal((8, 40), profile_shift_max=0.6)
    # a 9-tooth sun with a 11-tooth planet: the shortened tips overlap too little
    assert "sun-planet mesh's contact ratio" in refusal((9, 31))


def test_a_ring_that_does_not_fit_the_dampers_body_is_refused():
    # 18 and 36 teeth need no shift: the ring is 0.5 (90 + 2.5 + 7) = 49.75 mm across even at the smallest module
    assert refusal((18, 90)) == "the ring is 49.8 mm across at module 0.5 mm, wider than the damper's 47 mm body"
    assert "51.7 mm across at module 1 mm" in refusal(PAPER_GEAR, module=1.0)
    assert (18, 90) not in allowed_gears((18, 18), (90, 90))


def test_a_bad_module_or_shift_limit_is_refused_naming_it():
    for module in (0, -0.8, math.nan, True):
        with pytest.raises(InputError, match="a module > 0 mm"):
            gearbox(PAPER_GEAR, module=module)
    for shift in (-0.1, 1.5, math.nan):
        with pytest.raises(InputError, match=r"profile_shift_max = .*: a profile shift coefficient in \[0, 1\]"):
            refusal(PAPER_GEAR, profile_shift_max=shift)


def test_each_allowed_box_carries_the_largest_standard_module_that_fits():
    boxes = allowed_gearboxes()
    assert boxes and [box.pair for box in boxes] == allowed_gears()
    for box in boxes:
        assert box.module_mm in gears.MODULES_MM and box.ring_outside_mm <= BODY_MM + 1e-9
        larger = [m for m in gears.MODULES_MM if m > box.module_mm]
        assert not larger or box.ring_outside_mm / box.module_mm * larger[0] > BODY_MM, box.pair
    assert Counter(box.module_mm for box in boxes) == {0.6: 93, 0.8: 79, 1.0: 5}  # the docstring's counts
    # a module given is kept where it fits, and drops the boxes whose ring it makes too wide
    given = allowed_gearboxes(module=0.8)
    assert {box.module_mm for box in given} == {0.8} and {b.pair for b in given} < {b.pair for b in boxes}


def test_the_papers_gear_inertia_at_the_pendulum_is_the_hand_computation():
    box = gearbox(PAPER_GEAR)
    m, width, rho = 0.8e-3, 12 * 0.8e-3, 7850.0  # module, face width 12 modules, steel

    def disc(teeth):
        r = m * teeth / 2
        return rho * math.pi * r**2 * width * r**2 / 2

    r_in, r_out = m * 41 / 2, box.ring_outside_mm / 2000
    ring = rho * math.pi * (r_out**2 - r_in**2) * width * (r_out**2 + r_in**2) / 2
    # damper held: the carrier still, the sun turning 41/9 and each planet 41/16 times the ring
    damper_held = ring + disc(9) * (41 / 9) ** 2 + 2 * disc(16) * (41 / 16) ** 2
    pendulum = 1.75 * 0.070**2  # the paper's m_p l_p^2
    assert gears.gear_inertia_ratio(PAPER_GEAR, 0.8) == pytest.approx(damper_held / pendulum, rel=1e-12)
    inertia = gears.referred_inertia(box)
    assert inertia["damper_held"] == pytest.approx(damper_held, rel=1e-12)
    assert inertia["spring_held"] < inertia["damper_held"]  # the larger state is the one reported
    assert damper_held / pendulum == pytest.approx(0.0019, abs=5e-5)  # the docstring's 0.19 %: neglected
    assert gears.gear_inertia_ratio(PAPER_GEAR, face_width_m=2 * width) == pytest.approx(2 * damper_held / pendulum)
    assert gears.gear_inertia_ratio(PAPER_GEAR, m_p=0.5, l_p=0.04) == pytest.approx(damper_held / (0.5 * 0.04**2))


def test_the_gear_inertia_across_the_allowed_set_is_what_the_docstring_states():
    pairs = allowed_gears()
    papers = [gears.gear_inertia_ratio(pair) for pair in pairs]
    lightest = [gears.gear_inertia_ratio(pair, m_p=0.5, l_p=0.04) for pair in pairs]  # the search's smallest pendulum
    assert min(papers) == pytest.approx(0.0007, abs=5e-5) and max(papers) == pytest.approx(0.0040, abs=5e-5)
    assert min(lightest) == pytest.approx(0.007, abs=5e-4) and max(lightest) == pytest.approx(0.043, abs=5e-4)


DESIGN = """\
[design]
controllers = ["passive"]
objectives = ["p50:rms_disp_top", "p90:peak_drift"]
population = 4
generations = 2

[[motions]]
site = "firm"
design = 1
held_out = 1
seed = 100

[gears]
"""


def _write(folder: Path, gears_table: str) -> Path:
    path = folder / "gears.toml"
    path.write_text(DESIGN + gears_table)
    return path


@pytest.mark.parametrize(
    ("table", "expected"),
    [
        ("module = 0.75\n", ["[gears] module = 0.75:", "one of 0.5, 0.6, 0.8, 1, 1.25, 1.5 mm"]),
        ("module = true\n", ["[gears] module = true:", "one of 0.5"]),
        ("profile_shift_max = 2\n", ["[gears] profile_shift_max = 2:", "a number in [0, 1]"]),
        ("profile_shift_max = 'x'\n", ["[gears] profile_shift_max = 'x':", "a number in [0, 1]"]),
        ("pairs = [[8, 40]]\n", ["[gears] pairs = [[8, 40]]:", "8/40: the 8-tooth sun undercuts"]),
        ("pairs = [[9, 41]]\nmodule = 1.0\n", ["[gears] pairs = [[9, 41]]:", "wider than the damper's 47 mm body"]),
        ("sun = [9, 9]\nring = [41, 41]\nprofile_shift_max = 0.3\n", ["no gearbox can be built", "undercut"]),
        ("modul = 0.8\n", ["[gears]", "modul", "module"]),
    ],
)
def test_a_bad_gears_table_is_refused_naming_the_key_and_the_range(tmp_path, capsys, table, expected):
    path = _write(tmp_path, table)
    out = tmp_path / "out"
    assert main(["design", "--config", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and "internal error" not in err, err
    for part in expected:
        assert part in err, f"{part!r} not in:\n{err}"
    assert not out.exists()


def test_the_gears_table_takes_a_module_and_a_shift_limit(tmp_path):
    config = load_design(_write(tmp_path, "pairs = [[9, 41], [10, 40]]\nmodule = 0.8\nprofile_shift_max = 0.5\n"))
    assert config.space.gears == ((10, 40), (9, 41))
    limited = load_design(_write(tmp_path, "sun = [9, 21]\nring = [30, 63]\nprofile_shift_max = 0.3\n"))
    assert limited.space.gears == tuple(allowed_gears(profile_shift_max=0.3)) and PAPER_GEAR not in limited.space.gears
