"""A device with a gear play has more than one steady state at some sinusoidal runs, and which one a run reaches
depends on where it started: the sweep rows ``identify`` cannot use (``rig_model.several_steady_states``). At 3 A the
brake holds more than m g l, so it parks the pendulum where its history leaves it, and the rattle in the play can be
chaotic (docs/identify.md, *A play*)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from mrptmd.base.errors import InputError
from mrptmd.validation.device.forms import DeviceForm
from mrptmd.validation.device.rig_data import RigData
from mrptmd.validation.device.rig_model import STEADY_STATE_SPREAD, several_steady_states
from mrptmd.validation.device.sine import sine_response
from mrptmd.validation.parameters import parameter_vector

RIG = {"m_p": 1.2, "l_p": 0.08, "k_t": 2.2, "c_GB": 0.02}
# 3 A holds the carrier; at 3 mm the pendulum's swing is a few of the play's widths, between rattling in the play
# (near the gravity pendulum's 2.3 Hz) and swinging on the spring (near 4.6 Hz).
RUNS = {"frequency_hz": np.array([2.29, 3.07, 3.86, 5.43]), "current_a": np.full(4, 3.0), "amplitude_m": 0.003}


def _both(form):
    p = parameter_vector(RIG)
    return [
        sine_response(RUNS["frequency_hz"], RUNS["current_a"], RUNS["amplitude_m"], p, device=form, start=start)
        for start in ("harmonic", "rest")
    ]


def test_without_a_play_both_starts_reach_one_steady_state():
    harmonic, rest = _both(DeviceForm("published"))
    np.testing.assert_allclose(rest.absolute_transmissibility, harmonic.absolute_transmissibility, rtol=1e-5)


def test_a_play_has_two_steady_states_where_the_swing_spans_a_few_widths():
    harmonic, rest = _both(DeviceForm("backlash", gap_rad=0.01))
    spread = np.abs(np.log(rest.absolute_transmissibility / harmonic.absolute_transmissibility))
    assert spread.max() > 10 * STEADY_STATE_SPREAD, spread
    # Each is a steady state, not an unsettled run: the shooting closed its cycle for both starts.
    assert harmonic.stats.unsettled == 0 and rest.stats.unsettled == 0


def test_a_sweep_file_names_its_rows_of_several_steady_states_and_other_kinds_none():
    rows = pd.DataFrame(
        {
            "frequency_hz": RUNS["frequency_hz"],
            "current_a": RUNS["current_a"],
            "amplitude_mm": 3.0,
            "transmissibility": 1.0,
            "reading": "absolute",
        }
    )
    sweep = RigData("frequency_response", Path("sweep.csv"), rows)
    with_play = several_steady_states(sweep, RIG, DeviceForm("backlash", gap_rad=0.01))
    assert (with_play > STEADY_STATE_SPREAD).any()
    assert (several_steady_states(sweep, RIG, DeviceForm("published")) <= STEADY_STATE_SPREAD).all()
    damper = RigData("damper", Path("d.csv"), pd.DataFrame({"rotation_rad": [0.0], "rate_rad_s": [1.0]}))
    assert not several_steady_states(damper, RIG, DeviceForm("backlash", gap_rad=0.01)).any()


def test_an_unknown_start_is_refused_by_name():
    with pytest.raises(InputError, match=r"start = 'cold': one of \('harmonic', 'rest'\)"):
        sine_response(2.0, 1.0, 0.003, start="cold")
    with pytest.raises(InputError, match="start = 'rest': only the shooting backend takes a start"):
        sine_response(2.0, 1.0, 0.003, backend="march", coupling="finite", start="rest")
