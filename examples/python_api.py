"""The Python API from a notebook: a Figure 5 sweep, one seismic run and a small damper design, with only
``import mrptmd``.

Each result is typed, turns into a pandas frame (``to_frame``) and draws itself (``plot``, returning the axes).

    python examples/python_api.py [--out DIR] [--small]
"""

import matplotlib

matplotlib.use("Agg")
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from _common import arguments

import mrptmd

# A design file of the smallest useful size: one controller, one seed, a population of 4 for 2 generations, and
# synthetic motions (no records needed). examples/design.toml shows every table.
SMALL_DESIGN = """\
[design]
controllers = ["passive"]
objectives = ["p50:rms_disp_top", "p90:peak_drift"]
population = 4
generations = 2
seeds = [1]
fragility_scales = [1.0]
detuning = [1.0]

[levels]
design = 1.0

[baseline]
population = 4
generations = 1

[building]

[[motions]]
site = "firm"
design = 2
held_out = 2
seed = 100
"""


def main():
    args = arguments(__doc__.splitlines()[0])
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.2))

    # 1. The device's frequency response at the rig's 10 mm base amplitude (the paper's Figure 5).
    device = mrptmd.Device()
    step = 0.25 if args.small else 0.02
    response = device.frequency_response(np.arange(1.0, 8.0 + step / 2, step), current_a=(0.0, 1.0, 2.0, 3.0))
    response.plot(ax=axes[0])
    print("Figure 5 sweep, the grid's peak at each current [Hz]:")
    print(response.peaks_hz().to_string())
    print("resonances located finely (Figure 6's reading) [Hz]:", device.resonances((0.0, 3.0)).round(3).tolist())

    # 2. One seismic run: a synthetic firm-site motion (or a published record: mrptmd.seismic("mexico", ...)).
    motion = mrptmd.synthetic_record("firm", seed=7)
    run = mrptmd.seismic(motion, "semi_active", mrptmd.Building.identified())
    run.plot(floors=(1, 5), ax=axes[1])
    print(f"\n{run.record}, {run.mode}:")
    print(run.to_frame().round(4).to_string(index=False))
    print("where each setting came from:", run.sources)

    # 3. A small damper design: the search, the held-out motions and the best passive TMD beside it.
    config = Path(args.out) / "small_design.toml"
    config.write_text(SMALL_DESIGN)
    found = mrptmd.design(config, Path(args.out) / "design", workers=2, fresh=True, log=lambda *_: None)
    found.plot(ax=axes[2])
    print(f"\ndesign: {found.evaluations_run} evaluations, front of {found.front_size}; chosen: {found.chosen}")

    fig.tight_layout()
    path = Path(args.out) / "python_api.png"
    fig.savefig(path, dpi=110)
    print(f"figure: {path}")


if __name__ == "__main__":
    main()
