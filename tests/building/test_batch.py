"""Many parameter sets through one motion in one compiled call per chunk (building.batch, issue 17)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from mrptmd.base.errors import DivergedError, InputError
from mrptmd.generated import building as generated_building
from mrptmd.validation.building import batch, identification, simulation
from mrptmd.validation.building.test_chain import IDEAL_CHAIN, TestChain
from mrptmd.validation.device.forms import DeviceForm

DEVICES = (
    DeviceForm(),
    DeviceForm("backlash", gap_rad=0.01),
    DeviceForm("rate_dependent", creep_damping_nms=1.0, creep_damping_nms_per_a=1.0),
    DeviceForm(),
)
GAINS = np.array([1.0, 0.7, 1.4, 1.1])
CHAINS = (IDEAL_CHAIN, TestChain(sensor_hz=20.0), TestChain(table_hz=20.0, table_delay_s=0.005), IDEAL_CHAIN)


@pytest.fixture(scope="module")
def buildings():
    """Three runs on the identified building (2 RK4 substeps alone) and one twice as stiff (3 substeps alone)."""
    nominal = identification.vector_of(identification.identify())
    stiff = identification.vector_of(identification.design(2.0 * identification.identify()["f_1_hz"], 0.02, 1.0))
    return np.column_stack([nominal, nominal, nominal, stiff])


def _single(record, mode, p, gain, device, chain, current_a=None):
    similitude = simulation.Similitude(amplitude_factor=gain)
    return simulation.simulate(record, mode, p, similitude, current_a=current_a, device=device, chain=chain)


def _worst(ours: dict, theirs: dict) -> float:
    return max(float(np.max(np.abs(ours[q] / theirs[q] - 1))) for q in simulation.QUANTITIES)


@pytest.mark.parametrize("mode, current_a, threads", [("passive_off", None, 2), ("constant_current", 1.2, 1)])
def test_a_batch_is_its_single_runs_at_the_batchs_substeps(
    some_records, buildings, monkeypatch, mode, current_a, threads
):
    record = some_records["elcentro"]
    assert list(batch.substeps(record, buildings)) == [2, 2, 2, 3]  # the batch runs all four at 3
    runs = batch.simulate_batch_runs(record, mode, buildings, GAINS, DEVICES, CHAINS, threads, current_a=current_a)
    metrics = batch.simulate_batch(record, mode, buildings, GAINS, DEVICES, CHAINS, threads, current_a=current_a)
    monkeypatch.setattr(simulation, "substeps_for", lambda *_: 3)
    for r in range(buildings.shape[1]):
        alone = _single(record, mode, buildings[:, r], GAINS[r], DEVICES[r], CHAINS[r], current_a)
        for name in ("displacement", "velocity", "acceleration", "theta_p", "ground_acceleration", "current"):
            np.testing.assert_allclose(getattr(runs[r], name), getattr(alone, name), rtol=1e-12, atol=0, err_msg=name)
        assert runs[r].slip_fraction == alone.slip_fraction
        expected = simulation.floor_metrics(alone)
        for quantity in simulation.QUANTITIES:
            np.testing.assert_allclose(metrics[r][quantity], expected[quantity], rtol=1e-12, atol=0)


def test_a_batch_is_plain_simulate_within_its_own_discretisation_error(some_records, buildings):
    """The three runs on the identified building take 3 substeps in the batch and 2 alone. The change is the
    default run's own RK4 error: against 8 substeps it is at most 1.3e-3 (relative, every floor metric, El Centro
    passive-off, these three devices; measured when this was written). 2e-3 is that with margin, and below the
    rounding of the published tables (half a unit in the third figure: 1.5e-3 to 5e-3)."""
    record = some_records["elcentro"]
    metrics = batch.simulate_batch(record, "passive_off", buildings, GAINS, DEVICES, CHAINS, threads=2)
    worst = []
    for r in range(buildings.shape[1]):
        alone = simulation.floor_metrics(
            _single(record, "passive_off", buildings[:, r], GAINS[r], DEVICES[r], CHAINS[r])
        )
        worst.append(_worst(metrics[r], alone))
    assert worst[3] == 0.0  # the stiffest run sets the batch's substeps: it is its own single run, to the bit
    assert all(0.0 < w < 2e-3 for w in worst[:3]), worst  # > 0: the softer runs really took more substeps


def test_one_device_and_one_chain_serve_every_run(some_records, buildings):
    record = some_records["elcentro"]
    nominal = np.column_stack([buildings[:, 0]] * 3)
    gains = np.array([1.0, 0.5, 2.0])
    shared = batch.simulate_batch(record, "passive_on", nominal, gains, DEVICES[1], TestChain(sensor_hz=30.0))
    listed = batch.simulate_batch(record, "passive_on", nominal, gains, [DEVICES[1]], [TestChain(sensor_hz=30.0)])
    for r in range(3):
        alone = simulation.floor_metrics(
            _single(record, "passive_on", nominal[:, r], gains[r], DEVICES[1], TestChain(sensor_hz=30.0))
        )
        for quantity in simulation.QUANTITIES:
            np.testing.assert_array_equal(shared[r][quantity], alone[quantity])
            np.testing.assert_array_equal(listed[r][quantity], alone[quantity])


P_ROWS = len(generated_building.PARAM_NAMES)


@pytest.mark.parametrize(
    "change, message",
    [
        ({"mode": "semi_active"}, r"mode 'semi_active' cannot be batched: the controller schedules each run's current"),
        ({"mode": "no_tmd"}, r"mode 'no_tmd' cannot be batched: the building without the pendulum is linear"),
        ({"mode": "passive"}, r"mode must be one of \('passive_off', 'passive_on', 'constant_current'\)"),
        ({"gains": [1.0, 1.0]}, r"similitude_gains has shape \(2,\): must be \(3,\), one gain per run"),
        ({"gains": [1.0, float("nan"), 1.0]}, r"similitude_gains\[1\] = nan: must be finite and > 0"),
        ({"gains": [1.0, 1.0, -2.0]}, r"similitude_gains\[2\] = -2.0: must be finite and > 0"),
        ({"p": "rows"}, rf"p_buildings has shape \({P_ROWS - 1}, 3\): must be \({P_ROWS}, runs\)"),
        ({"p": "nan"}, r"p_buildings\[0, 2\] \(\w+\) = nan: must be finite"),
        ({"devices": [DeviceForm()] * 2}, r"devices: one DeviceForm for all runs, or a list of 1 or 3"),
        ({"devices": [DeviceForm(), "published", DeviceForm()]}, r"devices\[1\] = 'published': must be a DeviceForm"),
        ({"devices": [DeviceForm(), DeviceForm("bouc_wen", exponent=2.0)]}, r"devices: one DeviceForm for all"),
        (
            {"devices": [DeviceForm(), DeviceForm("bouc_wen", exponent=2.0), DeviceForm()]},
            r"share one law \(one compiled core\), got \['bouc_wen', 'jenkin'\]",
        ),
        ({"chain": [IDEAL_CHAIN] * 4}, r"chain: one TestChain for all runs, or a list of 1 or 3"),
        ({"threads": 0}, r"threads = 0: must be an integer in \[1, 64\]"),
        ({"threads": 1.5}, r"threads = 1.5: must be an integer in \[1, 64\]"),
        ({"current_a": 1.0}, r"current_a goes with mode 'constant_current' and only with it"),
        ({"mode": "constant_current", "current_a": 4.0}, r"current_a = 4.0: must be in \[0, 3\] A"),
    ],
)
def test_bad_input_is_refused_naming_it(some_records, building_p, change, message):
    p = np.column_stack([building_p] * 3)
    if change.get("p") == "rows":
        p = p[:-1]
    elif change.get("p") == "nan":
        p = p.copy()
        p[0, 2] = np.nan
    kwargs = {k: change[k] for k in ("devices", "chain", "threads", "current_a") if k in change}
    with pytest.raises(InputError, match=message):
        batch.simulate_batch(
            some_records["elcentro"], change.get("mode", "passive_off"), p, change.get("gains", np.ones(3)), **kwargs
        )


def test_a_diverged_run_is_refused_naming_it(some_records, building_p):
    """A storey dashpot of negative rate far beyond the step's stability limit: that run overflows, the other not."""
    diverging = building_p.copy()
    diverging[generated_building.PARAM_NAMES.index("c_1")] = -1e6
    p = np.column_stack([building_p, diverging])
    with pytest.raises(DivergedError, match=r"^run 1 of the batch of 2 \(similitude gain 1\.3, device DeviceForm"):
        batch.simulate_batch(some_records["elcentro"], "passive_off", p, [1.0, 1.3])


@pytest.mark.parametrize("name", ["published", "table_tracking", "backlash_rate_dependent", "joint_friction"])
def test_residuals_batch_is_residuals_row_by_row(some_records, name):
    """Points around a calibrated building, one of them stiff enough (f_factor 2) to need 3 RK4 substeps where the
    others need 2: the batch groups the rows by substeps, so every row is its residuals(x)."""
    from mrptmd.validation.studies.mechanism_problem import BY_NAME, MechanismProblem

    problem = MechanismProblem(BY_NAME[name], some_records)
    start = problem.start({"f_1_hz": 3.27, "first_storey_ratio": 2.5, "zeta_1": 0.007, "amplitude_factor": 1.3})
    xs = start + 0.05 * np.random.default_rng(4).standard_normal((4, start.size))
    xs[2, 0] = np.log(2.0)
    xs = np.clip(xs, problem.low, problem.high)
    p = np.column_stack([problem.unpack(x).p_building for x in xs])
    assert list(batch.substeps(some_records["elcentro"], p)) == [2, 2, 3, 2]
    batched = problem.residuals_batch(xs)
    assert batched.shape == (4, problem.n_data)
    for row, x in zip(batched, xs, strict=True):
        np.testing.assert_allclose(row, problem.residuals(x), rtol=1e-9, atol=0)
    with pytest.raises(InputError, match=rf"xs has shape \(4,\): must be \(runs >= 1, {start.size}\)"):
        problem.residuals_batch(xs[:, 0])


@dataclass(frozen=True)
class _Line:
    """y = a + b t + noise, with residuals_batch as one matrix product (its rounding may differ from the matvec's)."""

    batched: bool = True

    def build(self):
        from mrptmd.validation.numerics import posterior

        t = np.linspace(0.0, 1.0, 30)
        a = np.column_stack([np.ones_like(t), t])
        y = a @ [0.3, -0.7] + 0.1 * np.random.default_rng(1).standard_normal(t.size)
        return posterior.Problem(
            names=("c0", "c1"),
            low=np.full(2, -50.0),
            high=np.full(2, 50.0),
            residuals=lambda x: a @ x - y,
            predictions=lambda x: x,
            published_predictions=np.zeros(2),
            best=np.linalg.lstsq(a, y, rcond=None)[0],
            residuals_batch=(lambda xs: xs @ a.T - y) if self.batched else None,
        )


@dataclass(frozen=True)
class _Published:
    """The published mechanism's problem around a calibrated building, with and without its batched residuals."""

    folder: str

    def build(self):
        from mrptmd.validation.numerics import posterior
        from mrptmd.validation.studies.mechanism_problem import ProblemFactory

        problem = ProblemFactory("published", self.folder).build()
        start = problem.start({"f_1_hz": 3.27, "first_storey_ratio": 2.5, "zeta_1": 0.007, "amplitude_factor": 1.3})
        return posterior.Problem(
            names=problem.names,
            low=problem.low,
            high=problem.high,
            residuals=problem.residuals,
            predictions=problem.predictions,
            published_predictions=problem.published_predictions,
            best=start,
            residuals_batch=problem.residuals_batch,
        )


def test_a_vectorised_chain_is_the_unvectorised_chain(tmp_path, records_folder):
    """emcee's vectorize changes only how the half-step's walkers are evaluated, never which random numbers are
    drawn: the same seed gives the same chain (on the mechanism problem to the bit, its batch being exact; on the
    toy whose batch is a matrix product, the same positions and log-probabilities equal to rounding)."""
    from mrptmd.validation.numerics import posterior

    toy = _Line()
    one = posterior.sample(toy, 6, 30, tmp_path / "one.h5", seed=7, vectorized=False)
    many = posterior.sample(toy, 6, 30, tmp_path / "many.h5", seed=7, vectorized=True)
    np.testing.assert_array_equal(many.chain, one.chain)
    np.testing.assert_allclose(many.log_prob, one.log_prob, rtol=1e-12)
    assert 0.1 < one.acceptance.mean() < 0.95  # walkers moved: the equality is of chains that go somewhere

    mechanism = _Published(str(records_folder))
    alone = posterior.sample(mechanism, 8, 3, tmp_path / "alone.h5", seed=3, vectorized=False)
    batched = posterior.sample(mechanism, 8, 3, tmp_path / "batched.h5", seed=3)  # None: batched, in-process
    np.testing.assert_array_equal(batched.chain, alone.chain)
    np.testing.assert_array_equal(batched.log_prob, alone.log_prob)
    assert np.isfinite(alone.log_prob).all() and alone.acceptance.mean() > 0


def test_vectorised_sampling_is_refused_where_it_cannot_run(tmp_path):
    from mrptmd.validation.numerics import posterior

    with pytest.raises(InputError, match="vectorized sampling needs a problem with residuals_batch"):
        posterior.sample(_Line(batched=False), 6, 2, tmp_path / "a.h5", vectorized=True)
    with pytest.raises(InputError, match="vectorized sampling runs in this process: give no client"):
        posterior.sample(_Line(), 6, 2, tmp_path / "b.h5", client=object(), vectorized=True)


def test_the_bench_times_the_loop_beside_the_batch_on_one_and_two_threads(some_records):
    from mrptmd.bench import cases, harness

    table = harness.Table(log=lambda *_: None)
    cases.batch_cases(table, some_records["elcentro"], repeat=1, quick=True, log=lambda *_: None)
    frame = table.frame()
    assert list(frame["implementation"]) == [
        "simulate in a loop",
        "simulate_batch, 1 thread",
        "simulate_batch, 2 threads",
    ]
    assert list(frame["size"]) == [f"{cases.QUICK_BATCH_SIZES[0]} runs"] * 3
    assert (frame["max_error"] == 0.0).all() and (frame["runs_per_s"] > 0).all()
    # Each row's ratio is the first row's (the baseline's) median over its own: the table's arithmetic, row by row.
    expected = frame["median_s"].iloc[0] / frame["median_s"]
    assert np.allclose(frame["ratio_vs_baseline"], expected, rtol=1e-12) and (frame["median_s"] > 0).all()
