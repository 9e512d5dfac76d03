"""The one calibration routine (numerics.calibration) and the building calibration both studies share."""

import numpy as np
import pandas as pd
import pytest

from mrptmd.base.errors import InputError
from mrptmd.validation.building import calibration as building_calibration
from mrptmd.validation.building import identification, simulation
from mrptmd.validation.building.controllers import StftController
from mrptmd.validation.numerics.calibration import (
    Search,
    calibrate,
    fit_status,
    global_calibrate,
    sobol_points,
    spread_lowest,
)
from mrptmd.validation.studies import model_form_study, seismic_study

T = np.linspace(0.0, 4.0, 40)
TRUTH = np.array([2.0, 0.7, 0.3])  # amplitude, decay rate, offset


def _decay(x):
    return x[0] * np.exp(-x[1] * T) + x[2]


def test_recovers_known_parameters_from_several_starts_one_far_off():
    data = _decay(TRUTH)
    starts = [[1.0, 1.0, 0.0], [3.0, 0.3, 1.0], [9.0, 4.5, -4.0]]  # the last far off, near the bounds
    result = calibrate(lambda x: _decay(x) - data, [0.1, 0.01, -5.0], [10.0, 5.0, 5.0], starts, 1e-10, 200)
    assert result.converged and result.cost < 1e-12 and not result.active_bounds
    np.testing.assert_allclose(result.x, TRUTH, rtol=1e-6)
    assert len(result.starts) == 3
    for start in result.starts:  # every start, the far one too, finds the truth
        assert start.converged
        np.testing.assert_allclose(start.x, TRUTH, rtol=1e-5)
    assert result.evaluations == sum(s.evaluations for s in result.starts)
    record = result.record()
    assert record["starts_converged"] == 3 and record["final_step"] < 1e-3
    assert abs(record["cost_change_last_iterations"]) < 1e-3


def test_reports_hitting_its_budget_honestly_and_counts_every_call():
    calls = [0]
    data = _decay(TRUTH)

    def residuals(x):
        calls[0] += 1
        return _decay(x) - data

    result = calibrate(residuals, [0.1, 0.01, -5.0], [10.0, 5.0, 5.0], [[9.0, 4.5, -4.0]], 1e-12, 12)
    assert not result.converged and result.status == "budget" and result.record()["converged"] is False
    assert result.evaluations == calls[0] <= 12
    assert result.cost > 1e-6  # not there yet, and it does not say it is
    assert result.cost <= float(np.sum(residuals(np.array([9.0, 4.5, -4.0])) ** 2))


def _two_valleys(x):
    # A shallow valley near x = -2 (cost 0.25) and the deep one at x = 3 (cost 0), a ridge between them.
    (v,) = x
    return np.array([(v + 2.0) * (v - 3.0) / 3.0, 0.5 * (1.0 - np.exp(-((v - 3.0) ** 2)))])


def test_the_sobol_screen_finds_the_valley_a_local_start_misses_and_counts_the_starts_that_agree():
    lower, upper = [-5.0], [5.0]
    local = calibrate(_two_valleys, lower, upper, [[-3.0]], 1e-10, 200)
    assert local.converged and abs(local.x[0] + 2.0) < 1e-3  # the shallow valley: a converged local fit
    found = global_calibrate(_two_valleys, lower, upper, [[-3.0]], Search(200, 16, 3, 4), tolerance=1e-10)
    assert found.converged and abs(found.x[0] - 3.0) < 1e-4 and found.cost < local.cost
    assert len(found.starts) == 4 and found.screened == 16 and found.sobol_seed == 4
    assert found.evaluations == 16 + sum(s.evaluations for s in found.starts)
    ends = sorted(round(float(s.x[0]), 3) for s in found.starts)
    assert found.agreeing == ends.count(3.0) == 2  # two starts reach the deep valley; the shallow one's do not
    record = found.record()
    assert record["starts_agreeing"] == found.agreeing and record["screened"] == 16


def test_a_batched_screen_gives_the_same_fit_and_the_design_is_seeded_and_balanced():
    batch_calls = [0]

    def batch(points):
        batch_calls[0] += 1
        return np.array([_two_valleys(x) for x in points])

    args = (_two_valleys, [-5.0], [5.0], [[-3.0]])
    one = global_calibrate(*args, Search(200, 8, 2, 1), tolerance=1e-10)
    two = global_calibrate(*args, Search(200, 8, 2, 1), batch, tolerance=1e-10)
    assert batch_calls[0] == 1 and np.array_equal(one.x, two.x) and one.cost == two.cost
    a, b = sobol_points([0.0, 1.0], [1.0, 3.0], 8, 2), sobol_points([0.0, 1.0], [1.0, 3.0], 8, 2)
    assert np.array_equal(a, b) and not np.array_equal(a, sobol_points([0.0, 1.0], [1.0, 3.0], 8, 3))
    assert np.all(a >= [0.0, 1.0]) and np.all(a <= [1.0, 3.0])
    # a balanced design: every half of each axis holds half the points
    assert np.sum(a[:, 0] < 0.5) == 4 and np.sum(a[:, 1] < 2.0) == 4
    with pytest.raises(InputError, match="power of two"):
        sobol_points([0.0], [1.0], 12, 0)
    with pytest.raises(InputError, match="refine"):
        Search(screen=2, refine=3)
    assert Search(seed=2, diff_step=1e-3).robustness() == Search(seed=3, diff_step=1e-2)


def test_spread_starts_are_the_lowest_points_of_different_valleys():
    # Five low points in one corner, one a little higher in the far corner: the lowest three are all the corner's;
    # spread, the second start is the far one, and the rest are filled from the lowest left.
    points = np.array([[0.0, 0.0], [0.05, 0.0], [0.0, 0.05], [0.05, 0.05], [0.02, 0.02], [1.0, 1.0]])
    costs = [1.0, 1.1, 1.2, 1.3, 1.4, 2.0]
    assert spread_lowest(points, costs, 3, 0.0, np.zeros(2), np.ones(2)) == [0, 1, 2]
    assert spread_lowest(points, costs, 3, 0.25, np.zeros(2), np.ones(2)) == [0, 5, 1]
    # In the bounds' own units: the same points on [0, 10]^2 are the same distances apart
    assert spread_lowest(10 * points, costs, 2, 0.25, np.zeros(2), 10 * np.ones(2)) == [0, 5]
    with pytest.raises(InputError, match="spread"):
        Search(spread=1.0)
    assert Search(spread=0.25).record()["spread"] == 0.25


@pytest.mark.parametrize(
    ("stopped_cost", "converged"),
    [(10.0 - 5e-3, True), (9.0, False)],  # a hair below the converged start (within AGREEMENT of it), far below
)
def test_a_start_stopped_a_hair_below_a_converged_one_leaves_the_fit_converged(monkeypatch, stopped_cost, converged):
    from mrptmd.validation.numerics import calibration as routine

    ends = {1.0: (10.0, True, "converged after 1 restart(s): test"), 2.0: (stopped_cost, False, "budget")}

    def one_start(residuals, lower, upper, start, *args):
        cost, done, status = ends[float(start[0])]
        x = np.array(start, dtype=float)
        r = np.array([np.sqrt(cost)])
        return routine.StartResult(x, x, cost, 5, 2, done, status), [(x, cost, r), (x, cost, r)]

    monkeypatch.setattr(routine, "_one_start", one_start)
    fit = calibrate(lambda x: x, [0.0], [5.0], [[1.0], [2.0]], 1e-6, 10)
    assert fit.converged is converged
    assert fit.cost == (10.0 if converged else stopped_cost)


def test_names_the_active_bounds_and_refuses_bad_input():
    result = calibrate(lambda x: x - np.array([3.0, -3.0]), [0.0, -1.0], [1.0, 1.0], [[0.5, 0.5]], 1e-10, 100)
    assert set(result.active_bounds) == {"x0 upper", "x1 lower"}
    with pytest.raises(InputError):
        calibrate(lambda x: x, [1.0], [0.0], [[0.5]])
    with pytest.raises(InputError):
        calibrate(lambda x: x, [0.0], [1.0], [])
    with pytest.raises(InputError):
        calibrate(lambda x: x, [0.0], [1.0], [[0.5]], max_evaluations=1)


def _passive_off_tables(record, design, gain):
    p, sim = identification.vector_of(design), simulation.Similitude(amplitude_factor=gain)
    metrics = simulation.floor_metrics(simulation.simulate(record, "passive_off", p, sim, StftController()))
    rows = [
        {"record": "elcentro", "quantity": q, "floor": k + 1, "passive_off": metrics[q][k], "passive_on": 1.0}
        for q in simulation.QUANTITIES
        for k in range(5)
    ]
    return pd.DataFrame(rows)


def test_seismic_and_model_form_studies_give_the_same_building_for_the_published_device(some_records):
    """Tables from a known building: both studies' calibrations of the published device agree, on a small budget."""
    record = some_records["elcentro"]
    nominal_f1 = identification.identify()["f_1_hz"]
    truth = identification.design(0.9 * nominal_f1, 0.01, 1.8)
    tables = _passive_off_tables(record, truth, 1.2)
    seismic = seismic_study.calibrate(
        record, tables, simulation.Similitude(), StftController(), 60, log=lambda *_: None
    )
    assert seismic["convergence"]["evaluations"] <= 60 * len(building_calibration.STARTS)
    # The model-form study also starts once from its own published fit's building (here a perturbed one).
    own = ({"design": identification.design(nominal_f1, 0.02, 1.2), "gain": 0.9}, None)
    check = model_form_study.published_building(
        {"elcentro": record}, tables, seismic, {"published (zeta_1 held at 1 %)": own}, 60
    )
    assert check["starts"] == len(building_calibration.STARTS)
    assert check["same_as_seismic"], check
    assert check["from_own_fit"]["model"].startswith("published (")  # reported, a different minimum allowed
    assert seismic["cost"] < 1e-6
    for key, value in (("f_1_hz", truth["f_1_hz"]), ("first_storey_ratio", 1.8), ("zeta_1", 0.01)):
        assert seismic[key] == pytest.approx(value, rel=building_calibration.SAME_BUILDING_RTOL)
    assert seismic["amplitude_factor"] == pytest.approx(1.2, rel=building_calibration.SAME_BUILDING_RTOL)


@pytest.mark.parametrize("batched", [False, True])
def test_differential_evolution_finds_the_deep_valley_under_either_seed_and_counts_its_calls(batched):
    calls = [0]

    def residuals(x):
        calls[0] += 1
        return _two_valleys(x)

    def batch(points):
        calls[0] += len(points)
        return np.array([_two_valleys(x) for x in points])

    ends = []
    for seed in (0, 1):
        calls[0] = 0
        search = Search(200, 16, 2, seed, method="differential_evolution", generations=20, population=8)
        found = global_calibrate(residuals, [-5.0], [5.0], [[-3.0]], search, batch if batched else None, 1e-10)
        assert found.converged and abs(found.x[0] - 3.0) < 1e-4
        assert found.evaluations == calls[0] and found.screened > 16  # the evolution's calls, not the screen's size
        ends.append(found.x[0])
    assert ends[0] == pytest.approx(ends[1], abs=1e-6)
    assert Search(method="differential_evolution").record()["generations"] == 40


def test_an_evolution_stopped_at_its_generations_says_so():
    enough = Search(200, 16, 2, 0, method="differential_evolution", generations=300, population=8)
    found = global_calibrate(_two_valleys, [-5.0], [5.0], [[-3.0]], enough, tolerance=1e-10)
    assert found.evolution_converged and 1 < found.generations < 300  # it met SciPy's test before the cap
    assert "evolution" not in fit_status(found.record())
    capped = Search(200, 16, 2, 0, method="differential_evolution", generations=1, population=8)
    found = global_calibrate(_two_valleys, [-5.0], [5.0], [[-3.0]], capped, tolerance=1e-10)
    record = found.record()
    assert record["generations"] == 1 and record["evolution_converged"] is False
    assert "evolution stopped at 1 generations" in fit_status(record)
    sobol = global_calibrate(_two_valleys, [-5.0], [5.0], [[-3.0]], Search(200, 16, 2, 0), tolerance=1e-10)
    assert sobol.record()["evolution_converged"] is None and "evolution" not in fit_status(sobol.record())
    with pytest.raises(InputError, match="method"):
        Search(method="annealing")
