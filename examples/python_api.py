"""
The Python API: a Figure 5 sweep, one seismic run and a small design
====================================================================

Only ``import mrptmd``: each result is typed, turns into a pandas frame (``to_frame``) and draws itself (``plot``,
returning the axes). Run it as ``python examples/python_api.py [--out DIR] [--small]``; the manual's gallery runs it
with ``--small``.
"""

import matplotlib

matplotlib.use("Agg")
from pathlib import Path

import numpy as np
from _common import arguments

import mrptmd

args = arguments("The Python API: a Figure 5 sweep, one seismic run and a small design")

# %%
# The device's frequency response
# -------------------------------
# The steady state on a 10 mm sine base motion (the rig of the paper's Figures 5-6) at four currents, by the compiled
# periodic solver. ``resonances`` locates each peak finely, as Figure 6 reads it.
device = mrptmd.Device()
step = 0.25 if args.small else 0.02
response = device.frequency_response(np.arange(1.0, 8.0 + step / 2, step), current_a=(0.0, 1.0, 2.0, 3.0))
ax = response.plot()
ax.figure.savefig(args.out / "frequency_response.png", dpi=110)
print("the grid's peak at each current [Hz]:", response.peaks_hz().to_dict())
print("resonances located finely [Hz]:", device.resonances((0.0, 3.0)).round(3).to_dict())

# %%
# One seismic run
# ---------------
# A synthetic firm-site motion through the identified building under the paper's controller (a published record
# by name works the same: ``mrptmd.seismic("mexico", ...)`` with the records folder at hand). ``sources`` says
# where each setting came from.
motion = mrptmd.synthetic_record("firm", seed=7)
run = mrptmd.seismic(motion, "semi_active", mrptmd.Building.identified())
ax = run.plot(floors=(1, 5))
ax.figure.savefig(args.out / "seismic_run.png", dpi=110)
print(run.to_frame().round(4).to_string(index=False))
print({name: run.sources[name] for name in ("building", "law", "window_s")})

# %%
# A small damper design
# ---------------------
# The search for the paper's building and two synthetic motions, judged on two held-out ones and beside the best
# passive TMD the same search finds. A design file of the smallest useful size: one controller, one seed, a
# population of 4 for 2 generations; ``examples/design.toml`` shows every table. ``in_process`` evaluates here, one
# candidate at a time: a search of this size needs no worker processes (which would import this script again).
config = Path(args.out) / "small_design.toml"
config.write_text(
    '[design]\ncontrollers = ["passive"]\nobjectives = ["p50:rms_disp_top", "p90:peak_drift"]\npopulation = 4\n'
    "generations = 2\nseeds = [1]\nfragility_scales = [1.0]\ndetuning = [1.0]\n[levels]\ndesign = 1.0\n"
    '[baseline]\npopulation = 4\ngenerations = 1\n[building]\n[[motions]]\nsite = "firm"\ndesign = 2\n'
    "held_out = 2\nseed = 100\n"
)
found = mrptmd.design(
    config, Path(args.out) / "design", fresh=True, in_process=True, log=lambda *_: None, progress=None
)
ax = found.plot("held_out")
ax.figure.savefig(args.out / "design_front.png", dpi=110)
print(f"{found.evaluations_run} evaluations, a front of {found.front_size}; chosen: {found.chosen}")
