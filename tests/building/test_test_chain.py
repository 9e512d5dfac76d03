"""The test chain (issue 17): shake-table tracking, the accelerometers' low-pass, the building's damping form."""

import math
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

from mrptmd.base.errors import InputError
from mrptmd.generated import building as generated_building
from mrptmd.validation.building import identification, simulation
from mrptmd.validation.building.records import G, Record
from mrptmd.validation.building.test_chain import BOUNDS, IDEAL_CHAIN, TestChain, delayed

FINE_DT = 1e-4  # [s] fine enough that sampling a sine costs < 1e-4 of its amplitude under first-order hold


def _sine_record(duration_s=4.0, dt=0.02, frequency_hz=1.2, amplitude_g=0.05) -> Record:
    """A sine ramped up over 1 s, in record time (4 s: 1 s of model time at 1:4), short enough for a fast run."""
    t = np.arange(int(round(duration_s / dt)) + 1) * dt
    envelope = np.minimum(1.0, t / 1.0)
    return Record("sine", "test sine", Path("sine"), dt, amplitude_g * envelope * np.sin(2 * np.pi * frequency_hz * t))


def _steady_gain_phase(signal, dt, frequency_hz, last_s=1.0):
    """Amplitude and phase [rad] of ``signal``'s component at ``frequency_hz`` over its last ``last_s`` (whole
    periods), by least squares on sin and cos."""
    n = signal.size
    t = np.arange(n) * dt
    tail = slice(n - int(round(last_s / dt)), n)
    w = 2 * np.pi * frequency_hz
    basis = np.column_stack([np.sin(w * t[tail]), np.cos(w * t[tail])])
    (a, b), *_ = np.linalg.lstsq(basis, signal[tail], rcond=None)
    return math.hypot(a, b), math.atan2(b, a)


def _sine(frequency_hz, duration_s=2.0, dt=FINE_DT):
    return np.sin(2 * np.pi * frequency_hz * np.arange(int(round(duration_s / dt)) + 1) * dt)


def _wrapped(angle):
    return (angle + np.pi) % (2 * np.pi) - np.pi


@pytest.fixture(scope="module")
def building():
    return identification.vector_of(identification.identify())


@pytest.mark.parametrize("mode", ["no_tmd", "passive_off"])
def test_the_ideal_chain_leaves_a_run_bit_for_bit_unchanged(building, mode):
    record = _sine_record()
    plain = simulation.simulate(record, mode, building)
    for chain in (IDEAL_CHAIN, TestChain(), TestChain(table_damping=0.4)):  # damping without a filter is no filter
        assert chain.ideal or chain.table_hz == math.inf
        run = simulation.simulate(record, mode, building, chain=chain)
        for name in ("t", "displacement", "velocity", "acceleration", "theta_p", "current", "ground_acceleration"):
            assert np.array_equal(getattr(run, name), getattr(plain, name)), name
    # and the same record through a real chain is not the same run: the comparison above can fail
    changed = simulation.simulate(record, mode, building, chain=TestChain(table_hz=15.0, sensor_hz=10.0))
    assert not np.array_equal(changed.acceleration, plain.acceleration)


@pytest.mark.parametrize("mode", ["no_tmd", "passive_off"])
def test_simulate_integrates_against_the_table_and_reports_what_the_sensors_read(building, mode):
    record = _sine_record()
    chain = TestChain(table_hz=15.0, table_damping=0.7, table_delay_s=0.0123, sensor_hz=10.0)
    run = simulation.simulate(record, mode, building, chain=chain)
    dt, commanded = simulation.Similitude().scaled(record)
    table = chain.table_acceleration(dt, commanded)
    np.testing.assert_array_equal(run.ground_acceleration, table)
    # the same building driven by a record that already is the table's motion, with ideal sensors
    as_table = Record("table", "", Path("table"), record.dt, table / (G * simulation.Similitude().acceleration_scale))
    ideal = simulation.simulate(as_table, mode, building)
    for name in ("displacement", "velocity"):
        expected = getattr(ideal, name)
        np.testing.assert_allclose(getattr(run, name), expected, rtol=0, atol=1e-12 * np.abs(expected).max())
    sensed = chain.sensor_acceleration(dt, ideal.acceleration)
    np.testing.assert_allclose(run.acceleration, sensed, rtol=0, atol=1e-12 * np.abs(sensed).max())
    assert np.abs(sensed - ideal.acceleration).max() > 1e-3 * np.abs(ideal.acceleration).max()  # it did filter


@pytest.mark.parametrize("delay_s", [0.005, 0.00523])
@pytest.mark.parametrize("frequency_hz", [2.0, 10.0, 25.0])
def test_the_table_filter_has_the_gain_and_phase_of_its_transfer_function(frequency_hz, delay_s):
    table_hz, zeta = 15.0, 0.7
    chain = TestChain(table_hz=table_hz, table_damping=zeta, table_delay_s=delay_s)
    out = chain.table_acceleration(FINE_DT, _sine(frequency_hz))
    gain, phase = _steady_gain_phase(out, FINE_DT, frequency_hz)
    w, wt = 2 * np.pi * frequency_hz, 2 * np.pi * table_hz
    expected = wt**2 / (wt**2 - w**2 + 2j * zeta * wt * w) * np.exp(-1j * w * delay_s)
    assert gain == pytest.approx(abs(expected), rel=1e-3)
    assert abs(_wrapped(phase - np.angle(expected))) < 1e-3


def test_a_delay_of_whole_samples_is_an_exact_shift():
    rng = np.random.default_rng(17)
    signal = rng.standard_normal(400)
    dt = 0.005
    for k in (1, 3, 7):
        shifted = np.concatenate([np.zeros(k), signal[:-k]])
        assert np.array_equal(delayed(signal, k), shifted)
        # k*dt/dt is not k in floating point (0.015/0.005 = 2.9999999999999996): still an exact shift
        assert np.array_equal(TestChain(table_delay_s=k * dt).table_acceleration(dt, signal), shifted)
    half = delayed(signal, 2.5)
    np.testing.assert_allclose(half[3:], 0.5 * (signal[:-3] + signal[1:-2]), rtol=1e-15)
    assert np.array_equal(half[:2], np.zeros(2)) and half[2] == 0.5 * signal[0]


@pytest.mark.parametrize("frequency_hz", [1.0, 10.0, 30.0])
def test_the_sensor_low_pass_has_a_first_order_amplitude_ratio(frequency_hz):
    cutoff = 10.0
    chain = TestChain(sensor_hz=cutoff)
    out = chain.sensor_acceleration(FINE_DT, _sine(frequency_hz))
    gain, phase = _steady_gain_phase(out, FINE_DT, frequency_hz)
    assert gain == pytest.approx(1 / math.sqrt(1 + (frequency_hz / cutoff) ** 2), rel=1e-3)
    assert abs(_wrapped(phase + math.atan(frequency_hz / cutoff))) < 1e-3
    # rows are filtered one by one, each starting in steady state on its first sample (a constant passes unchanged)
    rows = np.vstack([_sine(frequency_hz), np.full(_sine(frequency_hz).size, 0.3)])
    both = chain.sensor_acceleration(FINE_DT, rows)
    np.testing.assert_allclose(both[0], out, rtol=0, atol=1e-14)
    np.testing.assert_allclose(both[1], 0.3, rtol=1e-12)


def test_measured_filters_accelerations_and_leaves_displacements(building):
    record = _sine_record()
    plain = simulation.simulate(record, "no_tmd", building)
    dt = record.dt * simulation.TIME_SCALE
    measured = TestChain(sensor_hz=10.0).measured(plain, dt)
    assert measured.displacement is plain.displacement and measured.velocity is plain.velocity
    assert np.abs(measured.acceleration - plain.acceleration).max() > 1e-3 * np.abs(plain.acceleration).max()


def _independent_damping_ratios(design, p_building):
    """Damping ratios of modes 1 and 2 of the floors (device rigid on floor 5), from M, C, K built here."""
    names = generated_building.PARAM_NAMES
    m_f = p_building[names.index("m_f")]
    device = p_building[names.index("m_a")] + p_building[names.index("m_p")]
    mass = np.diag([m_f] * 4 + [m_f + device])

    def storey_matrix(values):
        matrix = np.zeros((5, 5))
        for storey, value in enumerate(values):  # storey s joins floor s-1 (or the ground) and floor s
            matrix[storey, storey] += value
            if storey:
                matrix[storey - 1, storey - 1] += value
                matrix[storey - 1, storey] -= value
                matrix[storey, storey - 1] -= value
        return matrix

    stiffness, damping = storey_matrix(design["stiffness"]), storey_matrix(design["damping"])
    # the quadratic eigenproblem (s^2 M + s C + K) v = 0 as a generalised linear one
    zero, eye = np.zeros((5, 5)), np.eye(5)
    s = scipy.linalg.eig(np.block([[zero, eye], [-stiffness, -damping]]), np.block([[eye, zero], [zero, mass]]))[0]
    s = s[s.imag > 0]
    s = s[np.argsort(np.abs(s))]
    return -s.real[:2] / np.abs(s[:2]), np.abs(s[:2])


@pytest.mark.parametrize("zeta_2", [0.035, 0.05, 0.0615, 0.1])
def test_the_two_mode_form_gives_the_requested_damping_at_modes_1_and_2(zeta_2):
    nominal = identification.identify()
    chain = TestChain(damping="two_mode", zeta_2=zeta_2)
    design = chain.design(nominal["f_1_hz"], 0.02)
    p_building = identification.vector_of(design)
    ratios, _ = _independent_damping_ratios(design, p_building)
    np.testing.assert_allclose(ratios, [0.02, zeta_2], rtol=0, atol=1e-9)
    assert (design["damping"] >= 0).all()
    np.testing.assert_allclose(design["stiffness"], nominal["stiffness"], rtol=1e-15)  # damping alone moves
    assert identification.modal_frequencies_hz(p_building)[0] == pytest.approx(nominal["f_1_hz"], rel=1e-12)


def test_the_modal_form_is_stiffness_proportional_and_damps_mode_2_at_the_frequency_ratio():
    nominal = identification.identify()
    design = TestChain().design(nominal["f_1_hz"], 0.02)
    assert set(design) == set(nominal)  # the default adds nothing to what design returns
    for key in ("stiffness", "damping"):
        assert np.array_equal(design[key], nominal[key])
    ratios, omegas = _independent_damping_ratios(design, identification.vector_of(design))
    np.testing.assert_allclose(ratios, [0.02, 0.02 * omegas[1] / omegas[0]], rtol=1e-9)


@pytest.mark.parametrize(
    ("name", "value"),
    [
        ("table_hz", float("nan")),
        ("table_hz", 0.0),
        ("table_hz", -15.0),
        ("table_damping", 0.0),
        ("table_damping", -0.5),
        ("table_damping", 5.01),
        ("table_damping", float("nan")),
        ("table_delay_s", -0.001),
        ("table_delay_s", float("inf")),
        ("table_delay_s", float("nan")),
        ("table_delay_s", "0.005"),
        ("sensor_hz", 0.0),
        ("sensor_hz", -10.0),
        ("sensor_hz", float("nan")),
        ("joint_friction_n", -0.1),
        ("joint_friction_n", float("inf")),
        ("table_highpass_hz", -1.0),
        ("table_highpass_hz", float("nan")),
    ],
)
def test_bad_constants_are_refused_naming_them(name, value):
    with pytest.raises(InputError, match=name):
        TestChain(**{name: value})


def test_bad_damping_forms_are_refused_naming_them():
    with pytest.raises(InputError, match="damping = 'rayleigh'"):
        TestChain(damping="rayleigh")
    with pytest.raises(InputError, match="zeta_2"):
        TestChain(zeta_2=0.05)  # zeta_2 without the form it belongs to
    with pytest.raises(InputError, match="zeta_2"):
        TestChain(damping="two_mode")
    for bad in (0.0, -0.01, float("nan"), 1.0):
        with pytest.raises(InputError, match="zeta_2"):
            TestChain(damping="two_mode", zeta_2=bad)
    nominal = identification.identify()
    with pytest.raises(InputError, match=r"zeta_2 = 0\.2.*reachable zeta_2 is about"):
        TestChain(damping="two_mode", zeta_2=0.2).design(nominal["f_1_hz"], 0.02)
    with pytest.raises(InputError, match="damping = 'rayleigh'"):
        identification.design(nominal["f_1_hz"], 0.02, damping="rayleigh")


def test_a_cutoff_above_the_nyquist_frequency_is_refused_naming_both(building):
    dt = 0.005  # a 0.02 s record at 1:4: Nyquist 100 Hz
    for name in ("table_hz", "sensor_hz", "table_highpass_hz"):
        chain = TestChain(**{name: 150.0})
        with pytest.raises(InputError, match=rf"{name} = 150 Hz .*Nyquist frequency 100 Hz"):
            chain.table_acceleration(dt, np.zeros(10))
        with pytest.raises(InputError, match=rf"{name} = 150 Hz .*Nyquist frequency 100 Hz"):
            simulation.simulate(_sine_record(), "no_tmd", building, chain=chain)
    assert TestChain(sensor_hz=100.0).sensor_acceleration(dt, np.zeros(10)).shape == (10,)


def test_bounds_are_physical_ranges_inside_what_the_chain_accepts():
    assert set(BOUNDS) == {
        "table_hz",
        "table_damping",
        "table_delay_s",
        "sensor_hz",
        "zeta_2",
        "joint_friction_n",
        "table_highpass_hz",
        "table_stroke_mm",
        "table_velocity_mm_s",
    }
    for name, (low, high, unit, why) in BOUNDS.items():
        assert 0 < low < high < math.inf and unit and len(why) > 40, name
        value = math.sqrt(low * high)  # the middle of the range in log space
        chain = TestChain(damping="two_mode", zeta_2=value) if name == "zeta_2" else TestChain(**{name: value})
        assert getattr(chain, name) == value


@pytest.mark.parametrize("frequency_hz", [0.5, 2.0, 8.0])
def test_the_table_high_pass_has_the_gain_and_phase_of_a_second_order_butterworth(frequency_hz):
    corner = 2.0
    out = TestChain(table_highpass_hz=corner).table_acceleration(FINE_DT, _sine(frequency_hz, duration_s=6.0))
    gain, phase = _steady_gain_phase(out, FINE_DT, frequency_hz, last_s=2.0)
    s, w = 2j * np.pi * frequency_hz, 2 * np.pi * corner
    expected = s**2 / (s**2 + math.sqrt(2.0) * w * s + w**2)
    assert gain == pytest.approx(abs(expected), rel=1e-3)
    assert abs(_wrapped(phase - np.angle(expected))) < 1e-3


def test_joint_friction_forces_do_the_negative_work_of_the_storey_frictions(rng):
    """Q . qd = -sum F*tanh(drift rate/v)*drift rate: what the storeys' friction dissipates, and the pendulum free."""
    friction, slip = 0.7, 2e-3
    for _ in range(5):
        qd = rng.normal(scale=0.01, size=6)
        q_j = np.ravel(generated_building.joint_friction_forces(qd, [friction, slip]))
        rates = np.diff(np.concatenate([[0.0], qd[:5]]))
        assert q_j[5] == 0.0
        assert q_j @ qd == pytest.approx(-np.sum(friction * np.tanh(rates / slip) * rates), rel=1e-12)


def test_joint_friction_damps_a_run_and_is_refused_where_the_model_is_linear(building):
    record = _sine_record(amplitude_g=0.02)
    plain = simulation.simulate(record, "passive_off", building)
    rubbed = simulation.simulate(record, "passive_off", building, chain=TestChain(joint_friction_n=0.5))
    assert np.abs(rubbed.displacement[4]).max() < 0.98 * np.abs(plain.displacement[4]).max()
    with pytest.raises(InputError, match="joint_friction_n = 0.5 N with mode 'no_tmd'"):
        simulation.simulate(record, "no_tmd", building, chain=TestChain(joint_friction_n=0.5))
    # the stiffer the friction, the more RK4 substeps, in powers of two (each count is a compiled core)
    counts = [simulation.friction_substeps(building, 0.005, f) for f in (0.0, 0.2, 1.0, 5.0)]
    assert counts[0] == 0 and counts == sorted(counts) and all(c & (c - 1) == 0 for c in counts[1:])
    with pytest.raises(InputError, match=r"joint_friction_n = 1e\+06 N needs .* substeps .*allowed up to"):
        simulation.simulate(record, "passive_off", building, chain=TestChain(joint_friction_n=1e6))
