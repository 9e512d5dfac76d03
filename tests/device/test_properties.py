"""Property tests (hypothesis): the stick/slip element on the NumPy path, and the record loaders on any text."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mrptmd.generated import mr_torque
from mrptmd.validation.building.records import (
    DT_RANGE_S,
    MAX_ABS_ACCELERATION_G,
    RecordFormatError,
    load_at2,
    load_columns,
)
from mrptmd.validation.device.march import simulate_sine_batch
from mrptmd.validation.parameters import parameter_vector

runs = st.tuples(
    st.floats(1.0, 10.0),  # frequency [Hz]
    st.floats(0.0, 3.0),  # current [A]
    st.floats(1e-4, 0.03),  # base amplitude [m]
)


@settings(max_examples=12, deadline=None, derandomize=True)
@given(st.lists(runs, min_size=1, max_size=4))
def test_the_jenkin_element_never_exceeds_yield_sticks_below_it_and_only_dissipates(cases):
    freqs, currents, amplitudes = (np.array(column) for column in zip(*cases, strict=True))
    short = {"cycles": 1, "record_cycles": 1, "steps_per_cycle": 100, "keep_history": True}
    run = simulate_sine_batch(freqs, currents, amplitudes, **short)
    p = parameter_vector()
    k_p = float(mr_torque.pendulum_stiffness(p))
    t_y = np.asarray(mr_torque.pendulum_yield_torque(currents, p))
    h = run.history
    torque = k_p * (h["theta_p"] - h["theta_s"])
    assert np.all(np.abs(torque) <= t_y * (1 + 1e-12) + 1e-15)
    moved = np.diff(h["theta_s"], axis=0)
    sticking = h["slipping"][1:] == 0
    assert np.all(moved[sticking] == 0.0)  # below yield the slider holds
    # The slider moves only with the torque that drives it: its work, T_GB * d(theta_s), is never negative.
    assert np.all(moved * torque[1:] >= -1e-18)


def _check_loaded(dt, values):
    assert np.isfinite(dt) and DT_RANGE_S[0] <= dt <= DT_RANGE_S[1]
    assert values.size >= 1 and np.all(np.isfinite(values))
    assert np.all(np.abs(values) <= MAX_ABS_ACCELERATION_G)


_edits = st.tuples(st.integers(0, 60), st.text(st.characters(codec="utf-8"), max_size=40))


@pytest.mark.parametrize(
    ("file", "load"),
    [
        ("northridge_1994_newhall_360.AT2", load_at2),
        ("mexico_sct_1985_ns_ew_v.txt", lambda path: load_columns(path, 2)),
    ],
)
@settings(max_examples=60, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(edits=st.lists(_edits, min_size=1, max_size=3))
def test_any_text_parses_to_a_finite_uniform_record_or_is_refused_with_the_file_name(
    records_folder, tmp_path, file, load, edits
):
    lines = (records_folder / file).read_text().splitlines()[:60]
    if file.endswith(".AT2"):
        lines[3] = "NPTS=    280, DT=   .0200 SEC"  # 56 data lines of 5 values in the kept part
    for index, text in edits:
        lines[min(index, len(lines) - 1)] = text
    path = tmp_path / file
    path.write_text("\n".join(lines) + "\n")
    try:
        dt, values = load(path)
    except RecordFormatError as err:
        assert str(path) in str(err)
    else:
        _check_loaded(dt, values)
