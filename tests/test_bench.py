"""The benchmark harness: medians over repeats and ratios against the case's baseline (no speed asserted)."""

import itertools

import pytest

from mrptmd.bench import harness


def test_time_call_warms_up_then_reports_the_median_of_the_repeats(monkeypatch):
    clock = itertools.count(0.0, 0.5)  # each perf_counter call advances half a second
    monkeypatch.setattr(harness.time, "perf_counter", lambda: next(clock))
    calls = []
    timing = harness.time_call(lambda: calls.append(1) or len(calls), repeat=5, warmup=2)
    assert len(calls) == 7 and timing.result == 7
    assert timing.median_s == timing.min_s == timing.max_s == pytest.approx(0.5)


def test_ratios_are_against_the_baseline_of_the_same_case():
    table = harness.Table(log=lambda *_: None)
    table.add("sweep", "fast", "n", harness.Timing(0.5, 0.4, 0.6, None), 1e-4)
    table.add("sweep", "slow", "n", harness.Timing(10.0, 9.0, 11.0, None), 1e-5, baseline=True)
    table.add("alone", "only", "n", harness.Timing(2.0, 2.0, 2.0, None))
    frame = table.frame()
    assert tuple(frame.columns[: len(harness.COLUMNS)]) == harness.COLUMNS
    ratios = dict(zip(frame["implementation"], frame["ratio_vs_baseline"], strict=True))
    assert ratios["fast"] == pytest.approx(20.0) and ratios["slow"] == 1.0
    assert ratios["only"] != ratios["only"]  # NaN: no baseline in that case
