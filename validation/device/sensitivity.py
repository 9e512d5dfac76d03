"""How much the 0 A and 3 A resonances move when the settings the paper leaves open change.

The paper gives no values for the frame coupling (k_a, c_a: "arbitrarily high"), no frequency
resolution and no integrator; c_GB is stated as chosen "consistent with observed prototype behaviour".
Each variant here changes one of them and re-locates the absolute-displacement resonance, so the report
can say whether the gap to 2.3 Hz and 4.6 Hz lies within what those choices move. The variants run on
the finite coupling (k_a and c_a must exist to be varied); the last two rows are the paper's ground
forcing and the rigid coupling that the other studies use, each against that same finite nominal.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from mrptmd.base.errors import InputError
from mrptmd.generated import parameters as table
from mrptmd.validation.device.sine import sine_response
from mrptmd.validation.parameters import parameter_vector

VARIANTS = (
    ("nominal", {}, 1.0),
    ("k_a x 0.1", {"k_a": 0.1}, 1.0),
    ("k_a x 10", {"k_a": 10.0}, 1.0),
    ("c_a x 0.1", {"c_a": 0.1}, 1.0),
    ("c_a x 10", {"c_a": 10.0}, 1.0),
    ("c_GB x 0.5", {"c_GB": 0.5}, 1.0),
    ("c_GB x 2", {"c_GB": 2.0}, 1.0),
    ("amplitude 8 mm", {}, 0.8),
    ("amplitude 12 mm", {}, 1.2),
)


PAPER_FORCING = "paper's Q_2 (no cos on the ground forcing)"
RIGID = "rigid coupling (x_a = 0)"
SWITCHES = ((PAPER_FORCING, {"ground_forcing": "paper"}), (RIGID, {"coupling": "rigid"}))


def check_resolvable(p, f_min_hz: float) -> None:
    """Refuse, before any work, parameters whose stiffest variant (the frame on k_a) no stepper can resolve."""
    from mrptmd.validation.device.march import MAX_STEPS_PER_CYCLE, stable_steps_per_cycle

    nominal = dict(zip(table.PARAM_NAMES, p, strict=True))
    for name, factors, _ in VARIANTS:
        p_var = parameter_vector({**nominal, **{k: nominal[k] * f for k, f in factors.items()}})
        steps = stable_steps_per_cycle(p_var, np.array([f_min_hz]))
        if steps > MAX_STEPS_PER_CYCLE:
            raise InputError(
                f"k_a = {nominal['k_a']:g} N/m: the sensitivity variant {name!r} needs {steps} steps per cycle at "
                f"{f_min_hz:g} Hz to keep RK4 stable for the frame mode, more than {MAX_STEPS_PER_CYCLE}; the paper's "
                "'arbitrarily high' coupling is met by 1e6 N/m (and exactly by the rigid coupling)"
            )


def resonance_sensitivity(centres: dict[float, float], amplitude_m=0.01, span=0.6, step=0.02, p=None, **kw):
    """Absolute-displacement resonance at each current in ``centres`` (current -> nominal resonance [Hz]).

    Refuses a result whose peak lies on the edge of the +-``span`` window (it would be a bound, not a peak).
    """
    p = parameter_vector() if p is None else np.asarray(p, dtype=float)
    kw = {**kw, "coupling": "finite"}
    nominal = dict(zip(table.PARAM_NAMES, p, strict=True))
    offsets = np.round(np.arange(-span, span + step / 2, step), 10)
    freqs, currents, amplitudes, columns, labels = [], [], [], [], []
    for name, factors, scale in VARIANTS:
        p_var = parameter_vector({**nominal, **{k: nominal[k] * f for k, f in factors.items()}})
        for current, centre in centres.items():
            grid = np.round(centre + offsets, 10)
            freqs.append(grid)
            currents.append(np.full(grid.size, current))
            amplitudes.append(np.full(grid.size, amplitude_m * scale))
            columns.append(np.repeat(p_var[:, None], grid.size, axis=1))
            labels.append((name, current))
    result = sine_response(
        np.concatenate(freqs), np.concatenate(currents), np.concatenate(amplitudes), p=np.hstack(columns), **kw
    )
    rows, start = [], 0
    for (name, current), grid in zip(labels, freqs, strict=True):
        values = result.absolute_transmissibility[start : start + grid.size]
        start += grid.size
        if np.argmax(values) in (0, grid.size - 1):
            raise InputError(
                f"variant {name!r} at {current:g} A: resonance outside +-{span} Hz of {grid.mean():.2f} Hz; parameters "
                "far from the paper's move the peak out of the window this study searches"
            )
        rows.append(
            {
                "variant": name,
                "current_A": current,
                "resonance_hz": float(grid[np.argmax(values)]),
                "peak_transmissibility": float(values.max()),
            }
        )
    # The switches, each in its own batch: the paper's Q_2 (no cos(theta_p), Eq. 15) and the rigid coupling.
    freqs = [np.round(centre + offsets, 10) for centre in centres.values()]
    for label, switch in SWITCHES:
        result = sine_response(
            np.concatenate(freqs),
            np.concatenate([np.full(f.size, c) for c, f in zip(centres, freqs, strict=True)]),
            amplitude_m,
            p=p,
            **{**kw, **switch},
        )
        start = 0
        for current, grid in zip(centres, freqs, strict=True):
            values = result.absolute_transmissibility[start : start + grid.size]
            start += grid.size
            rows.append(
                {
                    "variant": label,
                    "current_A": current,
                    "resonance_hz": float(grid[np.argmax(values)]),
                    "peak_transmissibility": float(values.max()),
                }
            )
    frame = pd.DataFrame(rows)
    base = frame[frame["variant"] == "nominal"].set_index("current_A")["resonance_hz"]
    frame["shift_hz"] = frame["resonance_hz"] - frame["current_A"].map(base)
    order = {name: k for k, (name, _, _) in enumerate(VARIANTS)}
    for label, _ in SWITCHES:
        order[label] = len(order)
    return frame.sort_values(["current_A", "variant"], key=lambda s: s.map(order) if s.name == "variant" else s)
