"""Design your own device: change the torsional spring and see the damper's resonance range at 10 mm.

Each spring stiffness k_t gets the 0 A and 3 A resonances (absolute transmissibility, compiled steady state);
the dashed line marks the paper's spring. Any other parameter of generated/parameters.py changes the same way.

    python examples/design_device.py [--out DIR] [--small]
"""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from _common import arguments

from mrptmd.validation.device.sine import sine_response
from mrptmd.validation.parameters import parameter_values, parameter_vector


def resonance(p, current, frequencies):
    response = sine_response(frequencies, current, 0.01, p=p).absolute_transmissibility
    return float(frequencies[int(np.argmax(response))])


def main():
    args = arguments(__doc__.splitlines()[0])
    nominal = parameter_values()["k_t"]
    springs = nominal * (np.array([0.5, 1.0, 2.0]) if args.small else np.geomspace(0.25, 4.0, 9))
    frequencies = np.round(np.arange(0.5, 12.0, 0.1 if args.small else 0.02), 4)
    rows = []
    for k_t in springs:
        p = parameter_vector({"k_t": float(k_t)})
        rows.append((k_t, resonance(p, 0.0, frequencies), resonance(p, 3.0, frequencies)))
        print(f"k_t = {k_t:.3f} N m/rad: resonance {rows[-1][1]:.2f} Hz at 0 A, {rows[-1][2]:.2f} Hz at 3 A")
    k, low, high = np.array(rows).T
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.fill_between(k, low, high, alpha=0.3, label="tunable range (0-3 A)")
    ax.plot(k, low, "C0o-", label="0 A")
    ax.plot(k, high, "C3o-", label="3 A")
    ax.axvline(nominal, color="k", ls="--", lw=0.8, label="the paper's spring")
    ax.set(xscale="log", xlabel="torsional spring k_t [N m/rad]", ylabel="resonance at 10 mm [Hz]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    path = args.out / "design_device.png"
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    print(f"figure: {path}")


if __name__ == "__main__":
    main()
