"""The resonance map over current and amplitude, and the collapse measure."""

import numpy as np
import pandas as pd
import pytest
from mrptmd.validation import amplitude_map
from mrptmd.validation.resonance import resonance_curve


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


def test_the_10_mm_slice_is_figure_6(small_map):
    _, table = resonance_curve((0.0, 1.0, 2.0), 1.0, 12.0, 0.1, 0.01, 0.01, log=lambda *_: None)
    ten = small_map[small_map["amplitude_mm"] == 10.0].drop(columns=["amplitude_mm", "pendulum_angle_rad"])
    merged = ten.merge(table, on=["current_A", "definition"], suffixes=("", "_figure6"))
    assert len(merged) == 6
    np.testing.assert_allclose(merged["resonance_hz"], merged["resonance_hz_figure6"])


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
