"""The batched resonance maps of many devices against the map of each alone: the same tables, to the bit."""

import numpy as np
import pandas as pd
import pytest

from mrptmd.base.errors import InputError
from mrptmd.validation.device import amplitude_map, current_law, map_batch
from mrptmd.validation.parameters import parameter_vector

# The paper's device and a heavy, long, stiff one whose 10 mm fine sweeps need marching after Newton (the runs
# that settle last, which the batch steps together with other slices' runs).
DEVICES = ({}, {"m_p": 3.0, "l_p": 0.11, "k_t": 4.0})
GRID = ((0.0, 1.0, 2.0, 3.0), (2.0, 10.0))  # the fewest points a law is fitted from


def _alone(grid, p, **band):
    return amplitude_map.resonance_map(*grid, p=p, log=lambda *_: None, **band)


@pytest.fixture(scope="module")
def ps():
    return [parameter_vector(d) for d in DEVICES]


@pytest.fixture(scope="module")
def alone(ps):
    """Each device's map on its own (``resonance_map``, amplitude by amplitude)."""
    return [_alone(GRID, p) for p in ps]


def test_the_maps_of_two_devices_in_one_batch_are_each_devices_own_map_to_the_bit(ps, alone):
    batched = map_batch.resonance_maps(*GRID, ps)
    assert len(batched) == len(ps)
    for table, own in zip(batched, alone, strict=True):
        pd.testing.assert_frame_equal(table, own, check_exact=True)
    assert not batched[0]["resonance_hz"].equals(batched[1]["resonance_hz"])  # two devices, not one twice


def test_a_peak_at_the_edge_of_the_band_is_refined_within_it_as_alone(ps):
    """At 3 A the paper's device resonates above 4 Hz: its fine sweep is clipped to the band's edge and repeats it."""
    band = {"f_min": 2.0, "f_max": 4.0}
    batched = map_batch.resonance_maps((3.0, 0.0), (10.0,), ps, **band)  # currents unsorted: the map sorts them
    for p, table in zip(ps, batched, strict=True):
        pd.testing.assert_frame_equal(table, _alone(((0.0, 3.0), (10.0,)), p, **band), check_exact=True)
    assert batched[0]["resonance_hz"].max() == 4.0


def test_a_fine_step_as_coarse_as_the_coarse_one_runs_nothing_more_and_finds_the_same_peaks(ps):
    steps = {"f_min": 2.0, "f_max": 8.0, "coarse_step": 0.5, "fine_step": 0.5}
    (table,) = map_batch.resonance_maps((0.0, 2.0), (5.0,), ps[:1], **steps)
    pd.testing.assert_frame_equal(table, _alone(((0.0, 2.0), (5.0,)), ps[0], **steps), check_exact=True)


def test_the_laws_of_a_batch_are_each_devices_law_alone(ps, alone):
    """``law_for_device`` is ``fit`` of the device's own map: the batch's laws give its currents exactly."""
    together = current_law.laws_for_devices(ps, grid=GRID)
    f, amplitude = np.meshgrid(np.linspace(1.0, 12.0, 89), (2.0, 4.0, 10.0))
    for (law, table), own in zip(together, alone, strict=True):
        pd.testing.assert_frame_equal(table, own, check_exact=True)
        single = current_law.fit(own)
        assert law.frequency_range_hz == single.frequency_range_hz
        np.testing.assert_array_equal(law.current(f, amplitude), single.current(f, amplitude))


def test_no_devices_is_no_maps_and_a_vector_of_the_wrong_length_is_refused_by_its_place(ps):
    assert map_batch.resonance_maps(*GRID, []) == [] and current_law.laws_for_devices([]) == []
    with pytest.raises(InputError, match=r"device 1: a parameter vector of shape \(3,\), need \(24,\)"):
        map_batch.resonance_maps(*GRID, [ps[0], np.ones(3)])
