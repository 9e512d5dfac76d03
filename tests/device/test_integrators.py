"""The hybrid stick/slip integrators: invariants, agreement, limits, convergence and bad input."""

import numpy as np
import pytest

from mrptmd.generated import mr_torque
from mrptmd.validation.device import hybrid, integrator_checks
from mrptmd.validation.device.march import simulate_sine_batch, switch_times
from mrptmd.validation.device.sine import sine_response
from mrptmd.validation.parameters import parameter_vector

CASES = ((2.2, 0.0), (4.3, 1.8))


@pytest.fixture(scope="module")
def agreement_table():
    return integrator_checks.agreement(CASES, cycles=24, record_cycles=6, steps_per_cycle=400)


def test_fast_path_matches_event_integrator_within_half_a_percent(agreement_table):
    assert (agreement_table["relative_diff_pct"] < 0.5).all()
    assert (agreement_table["absolute_diff_pct"] < 0.5).all()


def test_switching_times_agree_within_one_step(agreement_table):
    assert (agreement_table["switches_recorded"] > 0).all()
    assert (agreement_table["worst_switch_offset_steps"] <= 1.0).all()


def test_energy_balance_closes_and_torque_never_exceeds_yield(agreement_table):
    assert (agreement_table["energy_balance_error"] < 1e-6).all()
    assert (agreement_table["max_torque_over_yield"] <= 1 + 1e-6).all()


def test_batch_torque_bound_holds_at_every_step():
    p = parameter_vector()
    run = simulate_sine_batch([3.0, 5.0], [0.5, 2.0], cycles=8, record_cycles=2, keep_history=True)
    k_p = float(mr_torque.pendulum_stiffness(p))
    t_y = np.asarray(mr_torque.pendulum_yield_torque(run.current_a, p))
    torque = k_p * (run.history["theta_p"] - run.history["theta_s"])
    assert np.all(np.abs(torque) <= t_y * (1 + 1e-12))
    assert len(switch_times(run, p, 0)) > 0


def test_locked_and_free_limits_reproduce_the_linear_resonances():
    table = integrator_checks.linear_limits(span=0.03)
    assert set(table["limit"]) == {"locked", "free"}
    assert (np.abs(table["time_domain_resonance_hz"] - table["linear_resonance_hz"]) <= 0.011).all()
    locked = table[table["limit"] == "locked"]["natural_frequency_hz"].iloc[0]
    free = table[table["limit"] == "free"]["natural_frequency_hz"].iloc[0]
    assert locked == pytest.approx(10.254, abs=1e-3) and free == pytest.approx(1.884, abs=1e-3)


def test_step_refinement_converges_at_fourth_order_without_switching():
    table = integrator_checks.convergence(steps=(200, 400, 800), cycles=6)
    for case in ("locked", "free"):
        order = table[table["case"] == case]["fitted_order"].iloc[0]
        assert 3.5 < order < 4.5, (case, order)
    hybrid_errors = table[table["case"] == "hybrid"]["final_angle_error_rad"].to_numpy()
    assert hybrid_errors[-1] < hybrid_errors[0]


def test_missed_event_is_refused():
    p = parameter_vector()
    t = np.linspace(0, 1, 5)
    states = np.zeros((len(hybrid.HYBRID_STATE_NAMES), t.size))
    states[hybrid.HYBRID_STATE_NAMES.index("theta_p")] = 1.0  # stuck far beyond the yield angle
    run = hybrid.HybridRun(t, states, p, 0.01, 3.0, 1.0)
    with pytest.raises(hybrid.MissedEventError, match="event missed"):
        hybrid.check_invariants(run)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"frequency_hz": 0.0, "current_a": 1.0}, "frequency_hz"),
        ({"frequency_hz": 3.0, "current_a": 3.5}, "outside the fitted range"),
        ({"frequency_hz": 3.0, "current_a": 1.0, "amplitude_m": -0.01}, "amplitude_m"),
        ({"frequency_hz": 3.0, "current_a": 1.0, "points_per_cycle": 20}, "points_per_cycle"),
        ({"frequency_hz": 3.0, "current_a": 1.0, "plugin": "idas"}, "plugin"),
    ],
)
def test_event_integrator_refuses_bad_input(kwargs, message):
    with pytest.raises(ValueError, match=message):
        hybrid.simulate_sine(**kwargs)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"frequency_hz": [1.0, -2.0], "current_a": 1.0}, "frequency_hz"),
        ({"frequency_hz": [1.0], "current_a": [4.0]}, "outside the fitted range"),
        ({"frequency_hz": [1.0], "current_a": 1.0, "steps_per_cycle": 5}, "steps_per_cycle"),
        ({"frequency_hz": [1.0], "current_a": 1.0, "p": np.ones(3)}, "p has shape"),
    ],
)
def test_batch_refuses_bad_input(kwargs, message):
    with pytest.raises(ValueError, match=message):
        simulate_sine_batch(**kwargs)


def test_sweeps_reach_steady_state():
    table = integrator_checks.steady_state(((2.2, 0.0), (4.3, 1.8)), cycles=30, record_cycles=8, factor=1.5)
    assert (table["absolute_change_pct"] < 0.1).all() and (table["relative_change_pct"] < 0.1).all()


def test_paper_ground_forcing_switch_matters_only_at_large_angles():
    """Eq. 15's Q_2 without cos(theta_p): the difference shrinks like theta^2 with the amplitude."""
    for coupling in ("rigid", "finite"):
        gaps = []
        for amplitude in (0.01, 0.001):
            exact = sine_response([2.2], 0.0, amplitude, coupling=coupling)
            paper = sine_response([2.2], 0.0, amplitude, coupling=coupling, ground_forcing="paper")
            gaps.append(abs(paper.absolute_transmissibility[0] / exact.absolute_transmissibility[0] - 1))
        assert gaps[0] > 1e-3 and gaps[1] < gaps[0] / 10, coupling
    with pytest.raises(ValueError, match="ground_forcing"):
        simulate_sine_batch([2.2], 0.0, ground_forcing="approximate")
    with pytest.raises(ValueError, match="ground_forcing"):
        sine_response([2.2], 0.0, ground_forcing="approximate")


def test_building_an_event_integrator_drops_casadis_experimental_line_and_nothing_else(capsys):
    import sys

    import casadi as ca

    x = ca.SX.sym("x")
    dae = {"x": x, "ode": ca.SX(1), "zero": 0.5 - x}
    with hybrid._without_experimental_event_warning():
        print("a line of ours", file=sys.stderr)
        ca.integrator("plain", "cvodes", dae, 0.0, np.linspace(0.0, 1.0, 3))
        print("no newline", end="", file=sys.stderr)
    hybrid._event_integrator("ours", "cvodes", dae, np.linspace(0.0, 1.0, 3), {})
    err = capsys.readouterr().err
    assert "experimental" not in err.lower()
    assert err == "a line of ours\nno newline"
