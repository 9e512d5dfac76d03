"""The resonance map over current and amplitude, and the collapse measure."""

import numpy as np
import pandas as pd
import pytest

from mrptmd.validation.device import amplitude_map, linear_analysis
from mrptmd.validation.device.resonance import resonance_curve
from mrptmd.validation.parameters import parameter_vector


@pytest.fixture(scope="module")
def small_map():
    return amplitude_map.resonance_map((0.0, 1.0, 2.0), (1.0, 10.0), log=lambda *_: None)


def test_map_has_its_columns_and_the_physical_trends(small_map):
    assert tuple(small_map.columns) == amplitude_map.MAP_COLUMNS
    absolute = small_map[small_map["definition"] == "absolute"].pivot(
        index="amplitude_mm", columns="current_A", values="resonance_hz"
    )
    assert (np.diff(absolute.to_numpy(), axis=1) > 0).all()  # more current, stiffer
    assert (np.diff(absolute.to_numpy(), axis=0) < 0).all()  # larger swings slip more, softer
    assert (small_map["pendulum_angle_rad"] > 0).all()


def test_the_10_mm_slice_is_figure_6_found_again_on_another_grid(small_map):
    """Figure 6's curve searched afresh: another band (1.55-7.05 Hz) and a coarse step of 0.25 Hz, not 0.1 Hz."""
    _, table = resonance_curve((0.0, 1.0, 2.0), 1.55, 7.05, 0.25, 0.01, 0.01, log=lambda *_: None)
    ten = small_map[small_map["amplitude_mm"] == 10.0].drop(columns=["amplitude_mm", "pendulum_angle_rad"])
    merged = ten.merge(table, on=["current_A", "definition"], suffixes=("", "_figure6"))
    assert len(merged) == 6
    np.testing.assert_allclose(merged["resonance_hz"], merged["resonance_hz_figure6"], atol=0.01 + 1e-9)
    np.testing.assert_allclose(merged["peak_transmissibility"], merged["peak_transmissibility_figure6"], rtol=1e-3)


def test_every_resonance_lies_between_the_free_and_the_locked_linear_mode(small_map):
    """Slipping throughout, the pendulum is free (sqrt(g/l)); stuck throughout, it is locked to the spring. At
    these swings (well below a radian, where the pendulum itself would soften) every resonance lies between."""
    p = parameter_vector()
    free = linear_analysis.natural_frequencies("slip", p)[0][0]
    locked = linear_analysis.natural_frequencies("stick", p)[0][0]
    assert free == pytest.approx(1.884, abs=1e-3) and locked == pytest.approx(10.254, abs=1e-3)
    assert (small_map["pendulum_angle_rad"] < 0.3).all()
    assert (small_map["resonance_hz"] > free).all() and (small_map["resonance_hz"] < locked).all()


def test_collapse_is_perfect_for_a_function_of_the_yield_ratio_and_not_otherwise(small_map):
    frame = small_map.copy()
    ratio = amplitude_map.yield_ratio(frame)
    frame["resonance_hz"] = 3.0 + 0.4 * np.log(ratio)
    exact = amplitude_map.collapse(frame, degree=2)
    assert exact["r_squared_yield_ratio"] == pytest.approx(1.0, abs=1e-12)
    assert exact["rms_residual_hz"] < 1e-9
    frame["resonance_hz"] += np.where(frame["amplitude_mm"] > 5, 1.0, -1.0)  # an amplitude effect r misses
    spoiled = amplitude_map.collapse(frame, degree=2)
    assert spoiled["rms_residual_hz"] > 0.3 and spoiled["r_squared_yield_ratio"] < exact["r_squared_yield_ratio"]


def test_describing_function_map_is_near_the_time_domain_at_10_mm(small_map):
    df_map = amplitude_map.describing_function_map((1.0, 2.0), (10.0,))
    time_domain = small_map[(small_map["definition"] == "absolute") & (small_map["amplitude_mm"] == 10.0)]
    merged = pd.merge(df_map, time_domain, on=["current_A", "amplitude_mm"], suffixes=("_df", ""))
    assert (np.abs(merged["resonance_hz_df"] - merged["resonance_hz"]) <= 0.15).all()


@pytest.fixture(scope="module")
def law_map():
    return amplitude_map.resonance_map((0.0, 1.0, 2.0, 3.0), (0.5, 2.0, 5.0, 10.0), log=lambda *_: None)


def test_current_law_returns_the_map_and_saturates(law_map):
    from mrptmd.validation.device import current_law

    law = current_law.fit(law_map)
    interior = law_map[(law_map["definition"] == "absolute") & (law_map["current_A"].between(0.5, 2.5))]
    for row in interior.itertuples():
        assert law.current(row.resonance_hz, row.amplitude_mm) == pytest.approx(row.current_A, abs=0.1)
    assert law.current(1.0, 10.0) == 0.0 and law.current(11.0, 0.5) == 3.0  # below 0 A's and above 3 A's resonance
    f = np.linspace(1.0, 11.0, 3000)
    for amplitude in np.geomspace(0.3, 12.0, 9):  # between the slices as well as on them
        current = law.current(f, amplitude)
        assert np.diff(current).min() >= -1e-9 and current.min() >= 0.0 and current.max() <= 3.0
    errors = current_law.resonance_errors(law, law_map)
    assert np.abs(errors["resonance_error_hz"]).max() < 0.05


def test_one_current_asked_alone_is_the_array_paths_to_the_bit(law_map):
    """A controller asks one (f, A) per hop through the buffered path; it gives the array path's numbers exactly,
    NaN and out-of-range values included, and a law used so still pickles (to a worker)."""
    import pickle

    from mrptmd.validation.device import current_law

    law = current_law.fit(law_map)
    rng = np.random.default_rng(3)
    f = np.concatenate([rng.uniform(0.5, 12.0, 400), [np.nan, 2.5, 0.0, 50.0]])
    a = np.concatenate([rng.uniform(0.01, 40.0, 400), [5.0, np.nan, 1e-9, 1e3]])
    one = np.array([law.current(float(x), float(y)) for x, y in zip(f, a, strict=True)])
    assert np.array_equal(one, law.current(f, a), equal_nan=True)
    assert np.isnan(one[-4:-2]).all() and not np.isnan(one[-2:]).any()
    again = pickle.loads(pickle.dumps(law))
    assert again.current(3.0, 5.0) == law.current(np.array(3.0), np.array(5.0))


def test_eq24_is_nearest_to_its_own_10_mm_slice(law_map):
    from mrptmd.validation.device import current_law

    law = current_law.fit(law_map)
    gaps = current_law.eq24_gaps(law, law_map).set_index("amplitude_mm")
    assert gaps["eq24_max_gap_A"].idxmin() == 10.0
    assert gaps.loc[10.0, "eq24_max_gap_A"] < 0.5 < gaps.loc[2.0, "eq24_max_gap_A"]


def test_current_law_refuses_a_map_too_small_for_a_spline(small_map):
    from mrptmd.validation.device import current_law

    with pytest.raises(ValueError, match="at least 2 amplitudes"):
        current_law.fit(small_map)
