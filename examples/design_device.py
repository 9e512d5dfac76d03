"""Design your own device: change the torsional spring and see the damper's resonance range at 10 mm.

Each spring stiffness k_t gets the 0 A and 3 A resonances (absolute transmissibility, compiled steady state);
the dashed line marks the paper's spring. Any other parameter of generated/parameters.py changes the same way.

At 3 A the resonance is not a clean linear peak: it lies between the slip mode's 1.9 Hz and the stick mode's
14-20 Hz (springs from twice the paper's on; both linear modes from linear_analysis), so the element sticks over
part of each cycle and slips over the rest. With a stiffer spring that stick-slip peak grows low and flat (peak
transmissibility barely above 1) and splits into two humps of almost equal height; the argmax may take either,
and the "resonance" can drop by half a hertz from one spring to the next. The figure marks both humps, and its
lower panel shows how little there is to tune there.

    python examples/design_device.py [--out DIR] [--small]
"""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from _common import arguments

from mrptmd.validation.device import linear_analysis
from mrptmd.validation.device.sine import sine_response
from mrptmd.validation.parameters import parameter_values, parameter_vector

SWEEP_HZ = (0.5, 12.0)
# A local maximum this close to the highest (relative height) is a second candidate for "the" resonance: the two
# humps of the split 3 A peak differ by 0.1-3 % from twice the paper's spring on.
RIVAL = 0.05


def humps(frequencies, response):
    """(frequency, height) of each local maximum within RIVAL of the highest, highest first."""
    top = response.max()
    inner = (response[1:-1] > response[:-2]) & (response[1:-1] >= response[2:]) & (response[1:-1] >= (1 - RIVAL) * top)
    found = [(float(frequencies[j + 1]), float(response[j + 1])) for j in np.flatnonzero(inner)]
    if not found:  # the maximum at an edge of the sweep: the resonance is outside it
        j = int(np.argmax(response))
        found = [(float(frequencies[j]), float(response[j]))]
    return sorted(found, key=lambda h: -h[1])


def main():
    args = arguments(__doc__.splitlines()[0])
    nominal = parameter_values()["k_t"]
    springs = nominal * (np.array([0.5, 1.0, 2.0]) if args.small else np.geomspace(0.25, 4.0, 9))
    frequencies = np.round(np.arange(*SWEEP_HZ, 0.1 if args.small else 0.02), 4)
    rows = []
    for k_t in springs:
        p = parameter_vector({"k_t": float(k_t)})
        off, on = (
            humps(frequencies, sine_response(frequencies, c, 0.01, p=p).absolute_transmissibility) for c in (0, 3)
        )
        stick = float(linear_analysis.natural_frequencies("stick", p)[0][0])
        rows.append((k_t, off, on, stick))
        rival = f" (second hump {on[1][0]:.2f} Hz, {on[1][1]:.3f})" if len(on) > 1 else ""
        print(
            f"k_t = {k_t:.3f} N m/rad: resonance {off[0][0]:.2f} Hz at 0 A, {on[0][0]:.2f} Hz at 3 A "
            f"(peak {on[0][1]:.3f}){rival}; linear stick mode {stick:.1f} Hz"
        )
    k = np.array([r[0] for r in rows])
    low, high = (np.array([r[i][0][0] for r in rows]) for i in (1, 2))
    fig, (ax, ax_peak) = plt.subplots(
        2, 1, figsize=(7, 6.2), sharex=True, gridspec_kw={"height_ratios": (2.2, 1)}, layout="constrained"
    )
    ax.fill_between(k, low, high, alpha=0.25, label="tunable range (0-3 A)")
    ax.plot(k, low, "C0o-", label="0 A")
    ax.plot(k, high, "C3o-", label="3 A (highest hump)")
    split = [(r[0], r[2][1]) for r in rows if len(r[2]) > 1]
    if split:
        ax.plot(*zip(*[(kk, h[0]) for kk, h in split], strict=True), "C3o", mfc="none", label="3 A, second hump")
        last_k, last_hump = split[-1]
        last = next(r for r in rows if r[0] == last_k)
        ax.annotate(
            f"3 A peak split in two humps\n{last[2][0][1]:.3f} vs {last_hump[1]:.3f}: "
            f"the argmax\ntakes either (stick-slip; the\nstick mode is at {last[3]:.0f} Hz)",
            xy=(last_k, last[2][0][0]),
            xytext=(0.98, 0.45),
            textcoords="axes fraction",
            ha="right",
            fontsize=9,
            arrowprops={"arrowstyle": "->", "lw": 0.8},
        )
    ax.axvline(nominal, color="k", ls="--", lw=0.8, label="the paper's spring")
    ax.set(ylabel="resonance at 10 mm [Hz]", title="Resonance range against the torsional spring")
    ax.legend(fontsize=9, loc="upper left")
    for current, i, style in ((0, 1, "C0o-"), (3, 2, "C3o-")):
        ax_peak.plot(k, [r[i][0][1] for r in rows], style, label=f"{current} A")
    ax_peak.axhline(1.0, color="grey", lw=0.6)
    ax_peak.axvline(nominal, color="k", ls="--", lw=0.8)
    ax_peak.set(ylabel="peak absolute\ntransmissibility [-]", xlabel="torsional spring k_t [N m/rad]")
    ax_peak.legend(fontsize=9)
    # log axis with the springs themselves as ticks: matplotlib's default minor labels (4x10^-1, 6x10^-1, ...)
    # run into each other at this width
    ax_peak.set_xscale("log")
    for axis in (ax, ax_peak):
        axis.grid(alpha=0.3)
        axis.minorticks_off()
    ax_peak.set_xticks(k, [f"{v:.2g}" for v in k])
    path = args.out / "design_device.png"
    fig.savefig(path, dpi=110)
    print(f"figure: {path}")


if __name__ == "__main__":
    main()
