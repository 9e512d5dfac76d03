"""Run your own record through the scale building: passive-off, passive-on and the paper's controller.

Give a record file in any of the three supported formats (PEER .AT2, the Peknold text format, or columns of
time [s] and acceleration [g]); without one, a synthetic firm-soil motion is written and used.

    python examples/own_record.py [RECORD] [--out DIR] [--small]
"""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from _common import arguments

from mrptmd.validation.building import identification, simulation
from mrptmd.validation.building.controllers import StftController
from mrptmd.validation.building.records import load_file
from mrptmd.validation.building.synthetic_motions import SITES, motion, write_columns


def main():
    args = arguments(__doc__.splitlines()[0], record=True)
    if args.record:
        path = args.record
    else:
        site = SITES["firm"]
        if args.small:
            from dataclasses import replace

            site = replace(site, duration_s=10.0, rise_s=1.0, strong_end_s=5.0)
        path = write_columns(args.out / "synthetic_firm.txt", *motion(site, seed=7))
    record = load_file(path)
    print(f"{record.name}: {record.acceleration_g.size} samples at {record.dt} s, PGA {record.pga_g:.3f} g")
    p = identification.vector_of(identification.identify())
    fig, ax = plt.subplots(figsize=(9, 3.5))
    for mode in ("passive_off", "passive_on", "semi_active"):
        run = simulation.simulate(record, mode, p, controller=StftController())
        metrics = simulation.floor_metrics(run)
        peak, rms = metrics["peak_disp_mm"][4], metrics["rms_disp_mm"][4]
        print(f"  {mode:12s} 5th floor: peak {peak:.2f} mm, RMS {rms:.2f} mm")
        ax.plot(run.t, 1000 * run.displacement[4], lw=0.8, label=mode.replace("_", "-"))
    ax.set(xlabel="model time [s]", ylabel="5th-floor displacement [mm]", title=record.name)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    out = args.out / "own_record.png"
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(f"figure: {out}")


if __name__ == "__main__":
    main()
