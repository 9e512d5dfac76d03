"""The compiled steady-state core: compiled == virtual machine, shooting == event reference, the rigid
coupling against the finite one, and refusals."""

import casadi as ca
import numpy as np
import pytest
import scipy.signal

from mrptmd.validation.device import hybrid, integrator_checks, jenkin, period_map, shooting
from mrptmd.validation.device.resonance import resonance_curve
from mrptmd.validation.device.sine import sine_response
from mrptmd.validation.numerics import compiled, lti

FIGURE5_CURRENTS = (0.0, 0.5, 1.0, 1.5, 1.8, 2.0, 2.5, 3.0)


def _test_function():
    x = ca.SX.sym("x", 3)
    return ca.Function("mrptmd_test_square", [x], [ca.vertcat(ca.sin(x[0]) * x[1], x[2] ** 2, ca.fmax(x[0], x[2]))])


def test_compiled_function_equals_the_virtual_machine(tmp_path, monkeypatch):
    monkeypatch.setenv("MRPTMD_CACHE", str(tmp_path))
    original = _test_function()
    loaded = compiled.compiled("mrptmd_test_square", [original])["mrptmd_test_square"]
    assert loaded.is_a("External")
    for z in np.random.default_rng(7).normal(size=(5, 3)):
        np.testing.assert_allclose(np.array(loaded(z)), np.array(original(z)), rtol=1e-15, atol=0)


def test_compiled_library_is_cached_by_source(tmp_path, monkeypatch):
    monkeypatch.setenv("MRPTMD_CACHE", str(tmp_path))
    compiled.compiled("mrptmd_test_square", [_test_function()])
    libraries = sorted(tmp_path.glob("*.so"))
    assert len(libraries) == 1
    stamp = libraries[0].stat().st_mtime_ns
    compiled.compiled("mrptmd_test_square", [_test_function()])
    assert libraries[0].stat().st_mtime_ns == stamp  # loaded, not rebuilt
    x = ca.SX.sym("x", 3)
    changed = ca.Function("mrptmd_test_square", [x], [x * 3])
    compiled.compiled("mrptmd_test_square", [changed])
    assert len(list(tmp_path.glob("*.so"))) == 2


@pytest.mark.parametrize("how", ["switched off", "no compiler"])
def test_without_a_compiler_the_virtual_machine_runs_with_a_notice(how, monkeypatch, capsys):
    compiled._notice.cache_clear()
    if how == "switched off":
        monkeypatch.setenv("MRPTMD_COMPILE", "0")
    else:
        monkeypatch.setattr(compiled, "compiler", lambda: None)
    original = _test_function()
    result = compiled.compiled("mrptmd_test_square", [original])["mrptmd_test_square"]
    assert result is original
    assert "virtual machine" in capsys.readouterr().err


def test_buffered_call_equals_the_plain_call():
    x, y = ca.MX.sym("x", 3), ca.MX.sym("y", 1, 4)
    function = ca.Function("f", [x, y], [ca.mtimes(x, y), ca.sum2(y)])
    call = compiled.Buffered(function)
    call.inputs[0][0] = [1.0, 2.0, 3.0]
    call.inputs[1][:, 0] = [1.0, -1.0, 2.0, 0.5]
    product, total = call()
    expected = function(ca.DM([1.0, 2.0, 3.0]), ca.DM([[1.0, -1.0, 2.0, 0.5]]))[0]
    np.testing.assert_array_equal(product, np.array(expected).T)
    assert total[0, 0] == 2.5


@pytest.fixture(scope="module")
def rigid_references():
    cases = ((2.2, 0.0), (4.3, 1.8), (6.0, 1.5))
    return cases, integrator_checks.reference_runs(cases, 40, coupling="rigid")


def test_shooting_matches_the_event_reference_within_a_tenth_of_a_percent(rigid_references):
    cases, references = rigid_references
    table = integrator_checks.core_agreement(cases, couplings=("rigid",), references={"rigid": references})
    assert (table["absolute_diff_pct"] < 0.1).all(), table
    assert (table["relative_diff_pct"] < 0.1).all(), table
    assert (table["fallbacks"] == 0).all()


def test_shooting_finds_a_periodic_orbit_that_a_long_run_from_rest_confirms():
    freqs, currents = [2.2, 3.5, 4.7], [0.0, 1.0, 3.0]
    relative, absolute, x0, stats = shooting.steady_state(freqs, currents)
    assert stats.worst_residual <= 1e-6 and stats.unsettled == 0
    _, long_absolute, x_end = shooting.march(freqs, currents, cycles=80, record_cycles=10)
    np.testing.assert_allclose(long_absolute, absolute, rtol=1e-5)
    np.testing.assert_allclose(x_end[0], x0[0], rtol=1e-4, atol=1e-7)  # theta_p [rad]
    np.testing.assert_allclose(x_end[1], x0[1], rtol=1e-4, atol=1e-5)  # thetad_p [rad/s], swings of ~1 rad/s


def test_rigid_coupling_moves_no_resonance_by_more_than_a_hundredth_of_a_hertz():
    tables = {}
    for coupling in ("rigid", "finite"):
        _, tables[coupling] = resonance_curve(
            FIGURE5_CURRENTS, 1.5, 6.0, 0.1, 0.01, log=lambda *_: None, coupling=coupling
        )
    merged = tables["rigid"].merge(tables["finite"], on=["current_A", "definition"], suffixes=("_rigid", "_finite"))
    shift = (merged["resonance_hz_rigid"] - merged["resonance_hz_finite"]).abs()
    assert len(merged) == 2 * len(FIGURE5_CURRENTS)
    assert shift.max() <= 0.01 + 1e-9, merged


def test_a_cycle_that_never_slips_keeps_the_slider_where_the_run_from_rest_has_it():
    # 3 A at 1 Hz: the elastic torque stays far below yield, so every theta_s is periodic.
    _, absolute, x0, _ = shooting.steady_state([1.0], [3.0])
    _, from_rest, _ = shooting.march([1.0], [3.0], cycles=40, record_cycles=10)
    assert abs(x0[-1, 0]) < 1e-9
    assert absolute[0] == pytest.approx(from_rest[0], rel=1e-6)


def test_jenkin_slider_angle_follows_the_hysteresis_loop():
    theta_y, amplitude = 0.1, 1.0
    # Just past the top of a swing the element sticks at amplitude - theta_y; later it trails by theta_y.
    assert jenkin.slider_angle(0.95, -1.0, amplitude, theta_y) == pytest.approx(0.9)
    assert jenkin.slider_angle(0.2, -1.0, amplitude, theta_y) == pytest.approx(0.3)
    assert jenkin.slider_angle(-0.2, 1.0, amplitude, theta_y) == pytest.approx(-0.3)
    assert jenkin.slider_angle(0.05, 1.0, 0.08, theta_y) == 0.0  # never yields


def test_event_reference_on_the_rigid_coupling_keeps_the_frame_still():
    run = hybrid.simulate_sine(4.3, 1.8, coupling="rigid", cycles=4)
    assert np.all(run.state("x_a") == 0.0) and np.all(run.state("xd_a") == 0.0)
    assert run.energy_balance_error() < 1e-6


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"backend": "rk45"}, "backend"),
        ({"coupling": "elastic"}, "coupling"),
        ({"backend": "march", "coupling": "rigid"}, "finite coupling only"),
        ({"amplitude_m": 0.0}, "amplitude_m"),
        ({"current_a": 3.5}, "outside the fitted range"),
        ({"frequency_hz": [2.0, np.nan]}, "frequency_hz"),
        ({"steps_per_cycle": 10}, "steps_per_cycle"),
        ({"p": np.ones(3)}, "p has shape"),
    ],
)
def test_sine_response_refuses_bad_input(kwargs, message):
    arguments = {"frequency_hz": [2.0], "current_a": 1.0, **kwargs}
    with pytest.raises(ValueError, match=message):
        sine_response(**arguments)


def test_a_diverging_run_is_refused_with_its_frequency_and_current():
    with pytest.raises(FloatingPointError, match=r"diverged at f = 3 Hz, I = 1 A"):
        shooting.steady_state([3.0], [1.0], amplitude_m=1e200)


def test_period_map_layout_is_a_contract():
    for coupling, n_x in (("rigid", 3), ("finite", 5)):
        lay = period_map.layout(coupling, True)
        assert lay.n_x == n_x and lay.phi.stop - lay.phi.start == n_x**2
        assert lay.n_z == period_map.chunk_functions(coupling)["jacobian"].size1_in(0)
        assert period_map.layout(coupling, False).n_z == period_map.chunk_functions(coupling)["plain"].size1_in(0)


def test_first_order_hold_equals_lsim():
    rng = np.random.default_rng(3)
    a = -np.diag([1.0, 3.0, 7.0]) + 0.3 * rng.normal(size=(3, 3))
    b, c, d = rng.normal(size=(3, 1)), rng.normal(size=(2, 3)), rng.normal(size=(2, 1))
    u = np.sin(np.linspace(0, 20, 400)) + 0.2 * rng.normal(size=400)
    dt = 0.01
    reference = scipy.signal.lsim((a, b, c, d), u, np.arange(u.size) * dt, interp=True)[1]
    np.testing.assert_allclose(lti.first_order_hold(a, b, c, d, u, dt), reference, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("coupling", ["rigid", "finite"])
def test_carried_jacobian_equals_finite_differences_of_the_cycle(coupling):
    batch = shooting._prepare([3.5], [1.0], 0.01, None, coupling, "exact", 200)
    lay = batch.layout("jacobian")
    runs = np.array([0])
    x0 = np.zeros((lay.n_x, 1))
    x0[lay.pendulum], x0[lay.n_q + lay.pendulum], x0[-1] = 0.05, -0.8, 0.03  # slips within the cycle
    out = batch.cycle("jacobian", x0, runs)
    phi = out[lay.phi][:, 0].reshape(lay.n_x, lay.n_x, order="F")
    scale = np.where(np.abs(x0[:, 0]) > 0, np.abs(x0[:, 0]), 1e-3)
    for k in range(lay.n_x):
        step = 1e-6 * scale[k]
        plus, minus = x0.copy(), x0.copy()
        plus[k], minus[k] = plus[k] + step, minus[k] - step
        difference = batch.cycle("plain", plus, runs)[: lay.n_x] - batch.cycle("plain", minus, runs)[: lay.n_x]
        column = difference[:, 0] / (2 * step)
        # Each column against its own largest entry: the frame and pendulum rows differ by decades.
        assert np.abs(column - phi[:, k]).max() <= 1e-5 * max(np.abs(phi[:, k]).max(), 1e-12), (k, column, phi[:, k])


def test_a_small_batch_stepped_in_one_thread_gives_the_threads_numbers(monkeypatch):
    """Fewer than ``THREADED_RUNS`` runs are mapped serially: the same compiled column, so the same bits."""
    freqs, currents = np.linspace(3.0, 5.0, 6), np.linspace(0.5, 2.5, 6)
    answers = []
    for threaded_from in (2, shooting.THREADED_RUNS):
        monkeypatch.setattr(shooting, "THREADED_RUNS", threaded_from)
        shooting._mapped.cache_clear()
        answers.append(shooting.steady_state(freqs, currents, 0.005)[:3])
    shooting._mapped.cache_clear()
    assert freqs.size < shooting.THREADED_RUNS
    for threaded, serial in zip(*answers, strict=True):
        np.testing.assert_array_equal(threaded, serial)
