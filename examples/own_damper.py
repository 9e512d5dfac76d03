"""
Your own damper: identify it from rig tests, run the building with it, take its step to the lab
===============================================================================================

A variant of the paper's device (a lighter, longer pendulum, a stiffer spring, a damper of 60 % of Eq. 5's torque)
tested on a rig three ways: a frequency sweep at two amplitudes, the damper alone on a torque rig, and one chirp's
time history. Here the rig is the project's simulator with measurement noise, so the truth is known. ``identify``
fits what the tests inform and says what they do not; its parameter file runs the building; ``export_c`` writes the
device's step as plain C for a real-time hybrid simulation. Run it as ``python examples/own_damper.py [--out DIR]
[--small]``; the manual's gallery runs it with ``--small``.
"""

import matplotlib

matplotlib.use("Agg")
import shutil
import subprocess

import h5py
import numpy as np
from _common import arguments

import mrptmd
from mrptmd.validation.device.rig_synthesis import damper_test, sweep_table, time_history

args = arguments("Your own damper: identify it, run the building with it, export its step")
rig = args.out / "rig"
rig.mkdir(parents=True, exist_ok=True)

# %%
# The rig's tests
# ---------------
# The rig's device has its own pendulum (1.2 kg at 80 mm: the rig knows these) and a spring, gearbox damping and
# damper torque to be found. Its three tests, in the formats ``mrptmd identify`` reads.
pendulum = {"m_p": 1.2, "l_p": 0.08}
truth = {**pendulum, "k_t": 2.2, "c_GB": 0.02}
law = mrptmd.DeviceForm("torque_scale", kappa=0.6)
frequencies = np.linspace(1.5, 7.0, 8 if args.small else 23)
sweep_table(truth, law, (0.0, 1.0, 3.0), (5.0, 10.0), frequencies, seed=1).to_csv(rig / "sweep.csv", index=False)
damper_test(truth, law, (0.0, 1.5, 3.0), seed=2).to_csv(rig / "damper.csv", index=False)
rate_hz, seconds = 200.0, 9.0
t = np.arange(0.0, seconds, 1.0 / rate_hz)
displacement = 0.008 * np.sin(2 * np.pi * np.cumsum(1.5 + 4.5 * t / t[-1]) / rate_hz)  # a 1.5-6 Hz chirp
acceleration = np.gradient(np.gradient(displacement, 1.0 / rate_hz), 1.0 / rate_hz)
current = np.where(t < 3, 0.0, np.where(t < 6, 1.0, 3.0))
history = time_history(truth, law, acceleration, current, rate_hz, seed=3)
with h5py.File(rig / "history.h5", "w") as handle:  # one dataset per column, as a lab's logger writes
    for name in history.columns:
        handle[name] = history[name].to_numpy()

# %%
# Identify it
# -----------
# Every constant the tests inform, fitted together, each with its 90 % band and a verdict; what no test informs is
# held at the paper's value with its source. The folder gets the constants, each row beside the model, and
# ``identified.toml``, a parameter file every command takes (``mrptmd params --check``, ``seismic --params``).
files = [rig / "sweep.csv", rig / "damper.csv", rig / "history.h5"]
found = mrptmd.identify(files, "torque_scale", pendulum, out=args.out / "identified")
table = found.to_frame()[["name", "value", "low_90", "high_90", "identified", "verdict"]]
print(table.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
print("truth:", {"k_t": 2.2, "c_GB": 0.02, "kappa": 0.6, "torque_offset_nm": 0.0})
for name in ("sweep.csv", "history.h5"):
    ax = found.plot(name)
    ax.figure.savefig(args.out / f"identified_{name.split('.')[0]}.png", dpi=110)

# %%
# The building with it
# --------------------
# The identified device as the parameter file holds it (the torque scale carried into Eq. 5's yield stress), in the
# paper's building identified for it, under the paper's controller.
device = mrptmd.Device(found.device)
building = mrptmd.Building.identified(device=device)
run = mrptmd.seismic(mrptmd.synthetic_record("firm", seed=7), "semi_active", building)
ax = run.plot(floors=(1, 5))
ax.figure.savefig(args.out / "building_with_it.png", dpi=110)
print(run.to_frame().round(4).to_string(index=False))

# %%
# Its step for the lab
# --------------------
# The device's fixed step (4096 Hz, every form) as plain C with a harness; compiled here where a C compiler is found.
export = mrptmd.export_c(args.out / "c_step", device=device)
names = ", ".join(path.name for path in (export.header, export.source, export.harness))
print(f"{names}: dt {export.dt:.6g} s, {export.substeps} RK4 substeps a step")
compiler = shutil.which("cc")
if compiler:
    binary = export.folder / "harness"
    subprocess.run([compiler, "-O2", "-o", str(binary), str(export.harness), str(export.source), "-lm"], check=True)
    # The chirp at the step's own rate (4096 Hz): the lab's loop feeds one sample a step.
    fine = np.arange(0.0, seconds, export.dt)
    pairs = zip(np.interp(fine, t, acceleration), np.interp(fine, t, current), strict=True)
    lines = "".join(f"{float(a)!r} {float(i)!r}\n" for a, i in pairs)
    states = subprocess.run([str(binary)], input=lines, capture_output=True, text=True, check=True).stdout.split()
    theta = np.array(states, dtype=float).reshape(-1, 5)[:, 1]
    print(f"the C step ran the chirp's {fine.size} steps; the pendulum's peak angle {np.abs(theta).max():.4f} rad")
    timing = subprocess.run([str(binary), "--bench", "20000"], input=lines, capture_output=True, text=True, check=True)
    print("one C step:", timing.stdout.strip())
