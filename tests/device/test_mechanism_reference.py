"""The gear play and the Maxwell creep: the event reference against the compiled shooting path, the published
element unchanged by both at b = 0 and lambda = 0, the derived updates against direct solutions, and refusals."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import scipy.integrate

from mrptmd.base.errors import InputError
from mrptmd.generated import device_forms
from mrptmd.validation.building import simulation
from mrptmd.validation.building.records import Record
from mrptmd.validation.device import hybrid
from mrptmd.validation.device.forms import DeviceForm
from mrptmd.validation.device.sine import sine_response
from mrptmd.validation.parameters import parameter_vector

AMPLITUDE = 0.01
CYCLES, RECORD_CYCLES = 40, 10
# Frequencies where the steady state is unique and a run from rest reaches it within CYCLES (checked in each test):
# at 0 A the element slips every cycle; at 3 A below ~4.5 Hz it sticks for good after the start, and a cycle that
# never slips leaves the slider (and with the play, where the pendulum meets it) wherever the transient put it.
PLAY_CASES = ((0.0, 2.0), (0.0, 3.0), (0.0, 4.0), (3.0, 4.5), (3.0, 5.0))
CREEP_CASES = ((0.0, 2.0), (0.0, 3.0), (3.0, 5.0))


def _window(run: hybrid.HybridRun, cycles_back: int) -> hybrid.HybridRun:
    """The run cut ``cycles_back`` cycles before its end, for a settledness check on the same integration."""
    keep = run.t <= run.t[-1] - cycles_back / run.frequency_hz + 1e-12
    return dataclasses.replace(run, t=run.t[keep], states=run.states[:, keep])


def _event_amplitudes(cases, gap=0.0, form=None) -> np.ndarray:
    """(relative, absolute) transmissibility per case from the event reference, after checking it has settled."""
    p = parameter_vector()
    out = []
    for current, freq in cases:
        creep = 0.0 if form is None else float(form.creep_rate(current, p))
        run = hybrid.simulate_sine(
            freq, current, AMPLITUDE, cycles=CYCLES, coupling="rigid", gap_rad=gap, creep_rate_per_s=creep
        )
        last = np.array(run.amplitudes(RECORD_CYCLES))
        before = np.array(_window(run, RECORD_CYCLES).amplitudes(RECORD_CYCLES))
        # The comparison is with a periodic orbit: a run still drifting would measure its transient instead. A
        # transient that at least halves every ten cycles leaves less than this change in the last ten.
        np.testing.assert_allclose(before, last, rtol=1e-3, err_msg=f"not settled at {freq} Hz, {current} A")
        out.append(last / AMPLITUDE)
    return np.array(out)


def _shooting_amplitudes(cases, form, steps_per_cycle) -> np.ndarray:
    currents = [c for c, _ in cases]
    freqs = [f for _, f in cases]
    result = sine_response(freqs, currents, AMPLITUDE, device=form, steps_per_cycle=steps_per_cycle)
    assert result.stats.unsettled == 0
    return np.column_stack([result.relative_transmissibility, result.absolute_transmissibility])


@pytest.mark.parametrize("gap", [0.01, 0.03])
def test_shooting_with_the_gear_play_matches_the_event_reference_within_a_tenth_of_a_percent(gap):
    # The tolerance of the published element's check (test_core, rigid coupling), with 400 steps rather than 200:
    # the compiled RK4 steps over the play's corners without locating them, which at 200 steps already costs up to
    # 0.09% (0.06% at 400; the corner errors partly cancel, so they do not shrink steadily).
    events = _event_amplitudes(PLAY_CASES, gap=gap)
    shooting = _shooting_amplitudes(PLAY_CASES, DeviceForm("backlash", gap_rad=gap), 400)
    difference = np.abs(shooting / events - 1)
    assert difference.max() < 1e-3, difference


@pytest.mark.parametrize("creep_damping", [0.3, 1.0])
def test_shooting_with_the_creep_converges_to_the_event_reference(creep_damping):
    # The compiled step holds the slider and creeps it afterwards: a splitting error of first order in the step
    # (up to 0.7% at 200 steps), which the published tolerance cannot hold at a practical step. So the test is the
    # convergence: the error shrinks with each halving of the step, and the Richardson extrapolation from 800 and
    # 1600 steps, which removes the first-order term, is within the published tenth of a percent.
    form = DeviceForm("rate_dependent", creep_damping_nms=creep_damping, creep_damping_nms_per_a=0.1)
    events = _event_amplitudes(CREEP_CASES, form=form)
    levels = [_shooting_amplitudes(CREEP_CASES, form, n) for n in (400, 800, 1600)]
    errors = [np.abs(level / events - 1) for level in levels]
    # Below 0.02% the splitting no longer dominates (the extremes are taken at step ends; the run from rest settles
    # to ~1e-5): such errors need not shrink.
    for coarse, fine in zip(errors, errors[1:], strict=False):
        assert (fine <= 0.75 * coarse + 2e-4).all(), errors
    extrapolated = np.abs((2 * levels[2] - levels[1]) / events - 1)
    assert extrapolated.max() < 1e-3, extrapolated


def test_energy_balance_closes_with_the_play_and_the_creep():
    p = parameter_vector()
    form = DeviceForm("rate_dependent", creep_damping_nms=0.3)
    for kwargs in ({"gap_rad": 0.03}, {"gap_rad": 0.01, "creep_rate_per_s": float(form.creep_rate(0.0, p))}):
        run = hybrid.simulate_sine(3.0, 0.0, AMPLITUDE, cycles=10, coupling="rigid", **kwargs)
        assert {-1.0, 0.0, 1.0, float(hybrid.FREE)} <= set(run.state("mode").tolist()), kwargs
        assert run.energy_balance_error() < 1e-6, kwargs
        assert np.abs(run.gearbox_torque()).max() <= run.yield_torque * (1 + 1e-6)


def test_without_play_and_creep_the_event_reference_is_the_published_one_bit_for_bit():
    published = hybrid.simulate_sine(4.3, 1.8, cycles=4)
    explicit = hybrid.simulate_sine(4.3, 1.8, cycles=4, gap_rad=0.0, creep_rate_per_s=0.0)
    assert np.array_equal(published.states, explicit.states)
    # The mechanism mode set with a vanishing play is the published element to the integrator's tolerance only.
    tiny = hybrid.simulate_sine(4.3, 1.8, cycles=4, gap_rad=1e-12)
    np.testing.assert_allclose(tiny.amplitudes(1), published.amplitudes(1), rtol=1e-6)


def test_a_zero_play_device_form_is_the_published_element_bit_for_bit(building_p):
    freqs, currents = [2.2, 3.5, 4.7], [0.0, 1.0, 3.0]
    published = sine_response(freqs, currents)
    for form in (DeviceForm("backlash", gap_rad=0.0), DeviceForm("rate_dependent")):
        other = sine_response(freqs, currents, device=form)
        assert np.array_equal(published.absolute_transmissibility, other.absolute_transmissibility)
        assert np.array_equal(published.relative_transmissibility, other.relative_transmissibility)
    t = np.arange(0.0, 4.0, 0.01)
    burst = 0.5 * np.sin(6 * np.pi * t) * np.exp(-t / 2)
    record = Record("burst", "a decaying 3 Hz burst [g]", Path("burst.txt"), 0.01, burst)
    on = simulation.simulate(record, "passive_on", building_p)
    gapless = simulation.simulate(record, "passive_on", building_p, device=DeviceForm("backlash", gap_rad=0.0))
    assert on.slip_fraction > 0  # the slider moves, so the update's play and creep branches are exercised
    for name in ("displacement", "velocity", "acceleration", "theta_p"):
        assert np.array_equal(getattr(on, name), getattr(gapless, name)), name


@pytest.mark.parametrize("dz0", [0.0, 0.02, -0.015])
def test_crept_slider_solves_the_creep_ode_with_the_pendulum_held(dz0):
    gap, k, c, duration, theta_p = 0.01, 34.7, 0.8, 0.03, 0.2
    # dz0 = 0 is a deflection inside the play, where the slider must not move.
    e0 = dz0 + np.sign(dz0) * gap if dz0 else 0.6 * gap
    theta_s0 = theta_p - e0

    def rate(_, y):
        return k * device_forms.engaged_deflection(theta_p - y, gap) / c

    solved = scipy.integrate.solve_ivp(rate, (0.0, duration), [theta_s0], rtol=1e-12, atol=1e-14).y[0, -1]
    dz = float(device_forms.engaged_deflection(e0, gap))
    assert dz == pytest.approx(dz0, abs=1e-15)
    crept = float(device_forms.crept_slider(theta_s0, dz, k / c, duration))
    assert crept == pytest.approx(solved, rel=0, abs=1e-11)
    assert (crept == theta_s0) == (dz0 == 0)


def test_the_play_sits_where_the_spring_energy_is_least():
    gap, k = 0.01, 34.7
    deltas = np.linspace(-gap, gap, 20001)
    for e in (-0.03, -0.01, -0.004, 0.0, 0.007, 0.01, 0.025):
        brute = deltas[np.argmin(k * (e - deltas) ** 2 / 2)]
        play = e - float(device_forms.engaged_deflection(e, gap))
        assert abs(play - brute) <= deltas[1] - deltas[0], e


def _hand_made_run(mode, theta_p, thetad_p=0.0, creep=0.0):
    """Three output points at 3 A (T_y,p = 1.09 N*m) with a play of 0.01 rad and the slider at 0."""
    p = parameter_vector()
    t = np.linspace(0, 1, 3)
    states = np.zeros((len(hybrid.HYBRID_STATE_NAMES), t.size))
    states[hybrid.HYBRID_STATE_NAMES.index("mode")] = mode
    states[hybrid.HYBRID_STATE_NAMES.index("theta_p")] = theta_p
    states[hybrid.HYBRID_STATE_NAMES.index("thetad_p")] = thetad_p
    return hybrid.HybridRun(t, states, p, 0.01, 3.0, 3.0, 0.01, creep)


@pytest.mark.parametrize(
    ("mode", "theta_p", "thetad_p", "creep", "valid"),
    [
        # engaged stick that entered the play at the last point without the event to the free mode
        (0, [0.02, 0.011, 0.005], 0.0, 0.0, (0, 0.012, 0.0)),
        # free beyond the play (the engagement missed)
        (hybrid.FREE, [0.0, 0.008, 0.012], 0.0, 0.0, (hybrid.FREE, 0.0, 0.0)),
        # slip with the pendulum slower than the creep at yield (50/s * 0.0316 rad = 1.58 rad/s)
        (1, 0.05, [2.0, 1.8, 1.0], 50.0, (1, 0.05, 2.0)),
        # a mode value that no transition produces
        ([hybrid.FREE, hybrid.FREE, 3], 0.0, 0.0, 0.0, None),
    ],
)
def test_a_missed_event_in_the_new_modes_is_refused(mode, theta_p, thetad_p, creep, valid):
    with pytest.raises(hybrid.MissedEventError, match=r"event missed near t = 1\.0"):
        hybrid.check_invariants(_hand_made_run(mode, theta_p, thetad_p, creep))
    if valid is not None:  # the same mode where it holds passes: what is refused is the missed event
        hybrid.check_invariants(_hand_made_run(*valid, creep))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"gap_rad": np.nan}, r"gap_rad = nan: allowed \[0, inf\)"),
        ({"gap_rad": -0.01}, r"gap_rad = -0.01: allowed \[0, inf\)"),
        ({"gap_rad": np.inf}, r"gap_rad = inf: allowed \[0, inf\)"),
        ({"creep_rate_per_s": -1.0}, r"creep_rate_per_s = -1.0: allowed \[0, inf\)"),
        ({"creep_rate_per_s": np.nan}, r"creep_rate_per_s = nan: allowed \[0, inf\)"),
    ],
)
def test_the_event_reference_refuses_a_bad_play_or_creep_rate(kwargs, message):
    with pytest.raises(InputError, match=message):
        hybrid.simulate_sine(3.0, 1.0, cycles=2, **kwargs)
