"""The device's step for real-time hybrid simulation (RTHS): one fixed interval dt of the MR-PTMD on its frame's
mount, as a CasADi Function and as plain C that needs neither Python nor CasADi.

The step is the device core's scheme (``march``, ``period_map`` with the finite coupling): RK4 on the generated
2-DOF model (``device_slip``: the frame x_a on its mount k_a, c_a; the pendulum theta_p) with the element's torque
clipped to its yield torque and the slider held within a substep, then the element's update (``hysteresis``: the
Jenkin return map with the form's play and creep, or the Bouc-Wen law). The state is (x_a, theta_p, xd_a, thetad_p,
theta_s), the frame relative to the floor it stands on. The base acceleration and the current are held over the
interval: an RTHS loop knows this sample, not the next, so the step holds it (zero-order hold). The interval is cut
into RK4 substeps keeping omega_max*h <= 1 for the device's fastest mode, as the building's core does
(``building.simulation.substeps_for``). The current is clamped to Eq. 1-2's fitted range, 0-3 A: a controller's
command outside it is the amplifier's saturation, not a new torque.

Every device form runs through the same generated expressions (``forms``): its yield torque (kappa, T_0), its
stiffness (k_c), its law (Bouc-Wen n_BW), its play b and its creep rate lambda(I), so every form in ``FORMS`` is
supported. The parameters are baked in as constants (the C compiler folds them), so a C step is one device.
"""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import casadi as ca
import numpy as np

from mrptmd.base.errors import InputError, number
from mrptmd.generated import device_forms, device_slip, device_stick
from mrptmd.generated import parameters as generated_parameters
from mrptmd.validation.device import hysteresis
from mrptmd.validation.device.forms import FORMS, DeviceForm

STATE_NAMES = ("x_a", "theta_p", "xd_a", "thetad_p", "theta_s")
STATE_UNITS = ("m", "rad", "m/s", "rad/s", "rad")
N_STATE = len(STATE_NAMES)
# 4096 Hz: the controller rate of the RTHS loops the step is meant for (a 244 microsecond step).
DEFAULT_DT = 1.0 / 4096
# As the building's core: past 64 substeps a step the inputs (a spring a million times stiffer), not the scheme, are
# wrong, and a real-time step that size would no longer be cheap.
MAX_SUBSTEPS = 64
SUPPORTED_FORMS = FORMS
# The generated modules the step is built from; their model hashes go into the exported files.
SOURCES = ("device_slip", "device_stick", "mr_torque", "device_forms", "parameters")
CASADI_NAME = "mrptmd_device_step_casadi"


def fastest_mode(p) -> float:
    """omega_max [rad/s]: the largest eigenvalue modulus of the device locked (element stuck, the stiffest it gets).

    A compliant or a slipping element is softer, so its modes are slower: this bounds every form's."""
    a = device_stick.linear_state_space(np.asarray(p, dtype=float))[0]
    return float(np.abs(np.linalg.eigvals(a)).max())


def largest_dt(p) -> float:
    """The longest interval [s] that ``MAX_SUBSTEPS`` substeps keep at omega_max*h <= 1."""
    return MAX_SUBSTEPS / fastest_mode(p)


def substeps_for(p, dt: float, named: str | None = None) -> int:
    """RK4 substeps per interval dt [s] keeping omega_max*h <= 1 (at least 2, as the building's core), or an
    ``InputError`` beginning with ``named`` (the setting as given: ``dt = 0.5 s``, ``--dt 0.5``) and the allowed
    range."""
    high = largest_dt(p)
    real = not isinstance(dt, bool) and isinstance(dt, int | float | np.floating)
    if not real or not (0 < float(dt) <= high):
        shown = named or (f"dt = {number(dt)} s" if real else f"dt = {dt!r}")
        raise InputError(
            f"{shown}: allowed (0, {number(high)}] s (at most {MAX_SUBSTEPS} RK4 substeps for this device's fastest "
            f"mode, {fastest_mode(p) / (2 * np.pi):.4g} Hz)"
        )
    return max(2, int(np.ceil(fastest_mode(p) * float(dt))))


def check_form(form) -> DeviceForm:
    """The device form as a ``DeviceForm`` (a name gets that form's default constants), or refused naming the
    supported ones."""
    if isinstance(form, DeviceForm):
        return form
    if form not in SUPPORTED_FORMS:
        raise InputError(f"form {form!r}: the exported step supports {', '.join(SUPPORTED_FORMS)}")
    return DeviceForm(form)


def step_function(p, form: DeviceForm, dt: float) -> ca.Function:
    """The step as an SX Function: (x (5), xg_ddot [m/s^2], current [A]) -> x_next (5), p and form baked in."""
    p = np.asarray(p, dtype=float)
    substeps = substeps_for(p, dt)
    x = ca.SX.sym("x", N_STATE)
    xg_ddot, current_in = ca.SX.sym("xg_ddot"), ca.SX.sym("current")
    low, high = generated_parameters.CURRENT_RANGE_A
    current = ca.fmin(ca.fmax(current_in, low), high)
    q_form = form.q()
    k_p = float(form.stiffness(p))
    t_y = device_forms.scaled_yield_torque_casadi(current, q_form, p)
    # Exactly zero without the dashpot, as the other cores run it (k_e/1e30 would creep by 1e-29 a second).
    creep = device_forms.creep_rate_casadi(current, k_p, q_form) if form.creeps else 0.0
    exponent, gap = min(form.exponent, 1e6), form.gap_rad

    def rate(y, theta_s):
        q, qd = y[:2], y[2:]
        torque = hysteresis.element_torque(q[1], theta_s, k_p, t_y, gap)
        forcing = device_slip.forcing_with_torque_casadi(q, qd, ca.vertcat(xg_ddot, torque), p)
        return ca.vertcat(qd, ca.solve(device_slip.mass_matrix_casadi(q, p), forcing))

    h = float(dt) / substeps
    y, theta_s = x[:4], x[4]
    for _ in range(substeps):
        k1 = rate(y, theta_s)
        k2 = rate(y + h / 2 * k1, theta_s)
        k3 = rate(y + h / 2 * k2, theta_s)
        k4 = rate(y + h * k3, theta_s)
        y_next = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        theta_s = hysteresis.slider_after_step(form.law, y[1], y_next[1], theta_s, k_p, t_y, exponent, gap, creep, h)
        y = y_next
    # Common subexpressions: each substep's four stages share cos(theta_p), the mass matrix and its inverse.
    return ca.Function(
        CASADI_NAME, [x, xg_ddot, current_in], [ca.cse(ca.vertcat(y, theta_s))], ["x", "xg_ddot", "current"], ["next"]
    )


def model_hashes() -> dict[str, str]:
    """Each generated module's model hash (its header's SHA-256 line), by module, as the package holds it."""
    hashes = {}
    for name in SOURCES:
        text = resources.files("mrptmd.generated").joinpath(f"{name}.py").read_text()
        line = next((ln for ln in text.splitlines()[:5] if ln.startswith("# Model hash")), "")
        hashes[name] = line.rpartition(": ")[2] or "unknown"
    return hashes


@dataclass(frozen=True)
class CStep:
    """The C text of one device's step: ``header`` (.h), ``source`` (.c) and the ``harness`` (.c) calling it."""

    header: str
    source: str
    harness: str
    dt: float
    substeps: int
    form: DeviceForm
    parameters: dict[str, float]
    work_sizes: dict[str, int]


HEADER_NAME, SOURCE_NAME, HARNESS_NAME = "mrptmd_device.h", "mrptmd_device.c", "harness.c"
FILES = (HEADER_NAME, SOURCE_NAME)


def _casadi_c(function: ca.Function) -> str:
    with tempfile.TemporaryDirectory() as tmp:
        generator = ca.CodeGenerator(f"{CASADI_NAME}.c", {"with_header": False, "with_export": False})
        generator.add(function)
        generator.generate(tmp + os.sep)
        return (Path(tmp) / f"{CASADI_NAME}.c").read_text()


def _form_constants(form: DeviceForm) -> dict[str, float]:
    return {name: float(getattr(form, name)) for name in DeviceForm.__dataclass_fields__ if name != "name"}


def _comment(p, form: DeviceForm, dt: float, substeps: int, generator: str) -> str:
    rows = {row["name"]: row for row in generated_parameters.PARAMETER_TABLE}
    lines = [
        f"Generated by {generator}; do not edit (export again instead).",
        "",
        "The MR-PTMD device step for real-time hybrid simulation: pendulum, gearbox and the damper-spring element",
        f"(device form '{form.name}', law {form.law}) on its frame's mount, one fixed interval a call.",
        f"dt = {dt!r} s ({1 / dt:.6g} Hz), {substeps} RK4 substeps of {dt / substeps!r} s (omega_max*h <= 1 for the",
        f"fastest mode, {fastest_mode(p) / (2 * np.pi):.4g} Hz; the element's update after each substep).",
        "Base acceleration and current are held over the interval; the current is clamped to [0, 3] A.",
        "",
        "Model hashes of the generated modules (SHA-256 in their headers):",
        *(f"  {name:14s} {value}" for name, value in model_hashes().items()),
        "",
        "Device parameters (baked in; name, value, unit):",
        *(
            f"  {name:8s} {float(value)!r:>24s}  {rows[name]['unit']}"
            for name, value in zip(generated_parameters.PARAM_NAMES, p, strict=True)
        ),
        "",
        "Device form constants (mrptmd.DeviceForm's names; inf: none):",
        *(f"  {name:30s} {value!r}" for name, value in _form_constants(form).items()),
    ]
    return "/*\n" + "\n".join(f" * {line}".rstrip() for line in lines) + "\n */\n"


_HEADER = """\
#ifndef MRPTMD_DEVICE_H
#define MRPTMD_DEVICE_H

#ifdef __cplusplus
extern "C" {{
#endif

/* The state, in this order and these units: x_a [m] (the frame relative to the floor it stands on), theta_p [rad]
 * (the pendulum), xd_a [m/s], thetad_p [rad/s], theta_s [rad] (the element's slider, referred to the pendulum). At
 * rest every entry is 0. */
#define MRPTMD_N_STATE 5
#define MRPTMD_DT {dt!r}
#define MRPTMD_SUBSTEPS {substeps}
#define MRPTMD_N_PARAMETERS {n_p}

/* One interval MRPTMD_DT: next = the state after it, from state, the floor's (base) acceleration xg_ddot [m/s^2] and
 * the damper current [A], both held over the interval. next may be state (updated in place). No allocation, no
 * system call; the work arrays are static, so the step is not reentrant: one device per thread. Returns 0. */
int mrptmd_step(const double state[MRPTMD_N_STATE], double xg_ddot, double current, double next[MRPTMD_N_STATE]);

/* The parameter values baked into the step and their names, in the generator's order (for a log, not to change). */
extern const double mrptmd_parameters[MRPTMD_N_PARAMETERS];
extern const char *const mrptmd_parameter_names[MRPTMD_N_PARAMETERS];

#ifdef __cplusplus
}}
#endif

#endif
"""

_WRAPPER = """

/* The exported step: CasADi's function above with its work arrays sized statically (sz_arg {sz_arg}, sz_res
 * {sz_res}, sz_iw {sz_iw}, sz_w {sz_w}). */
#include "{header}"

const double mrptmd_parameters[MRPTMD_N_PARAMETERS] = {{{values}}};
const char *const mrptmd_parameter_names[MRPTMD_N_PARAMETERS] = {{{names}}};

static casadi_int mrptmd_iw[{n_iw}];
static casadi_real mrptmd_w[{n_w}];

int mrptmd_step(const double state[MRPTMD_N_STATE], double xg_ddot, double current, double next[MRPTMD_N_STATE]) {{
  /* A copy of the state: CasADi may write an output before it has read every input, and next may be state. */
  casadi_real x[MRPTMD_N_STATE];
  const casadi_real *arg[{n_arg}];
  casadi_real *res[{n_res}];
  int k;
  for (k = 0; k < MRPTMD_N_STATE; ++k) x[k] = state[k];
  arg[0] = x;
  arg[1] = &xg_ddot;
  arg[2] = &current;
  res[0] = next;
  return {casadi_name}(arg, res, mrptmd_iw, mrptmd_w, 0);
}}
"""

HARNESS = """\
/* How to call the exported step: reads one "xg_ddot current" pair a line (m/s^2, A) from standard input, starts at
 * rest and prints the state after each interval (x_a theta_p xd_a thetad_p theta_s, one line each).
 *
 *   cc -O2 -o harness harness.c mrptmd_device.c -lm
 *   ./harness < input.txt > states.txt
 *   ./harness --bench 200000 < input.txt     (the median time of one step [ns] over batches of the input)
 *
 * Written by mrptmd export; the step's own file is mrptmd_device.c. */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "mrptmd_device.h"

static double seconds(void) {
  struct timespec now;
  clock_gettime(CLOCK_MONOTONIC, &now);
  return (double)now.tv_sec + 1e-9 * (double)now.tv_nsec;
}

static int by_value(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

int main(int argc, char **argv) {
  size_t n = 0, room = 1024, k;
  double *input = malloc(2 * room * sizeof(double));
  double state[MRPTMD_N_STATE] = {0};
  long steps = argc == 3 && strcmp(argv[1], "--bench") == 0 ? atol(argv[2]) : 0;
  while (input && scanf("%lf %lf", &input[2 * n], &input[2 * n + 1]) == 2) {
    if (++n == room) input = realloc(input, 2 * (room *= 2) * sizeof(double));
  }
  if (!input || n == 0) {
    fprintf(stderr, "harness: no input (one 'xg_ddot current' pair a line)\\n");
    return 2;
  }
  if (steps > 0) {
    /* Batches of the input from rest, each timed; the median of their per-step times resists a noisy machine. */
    long batches = steps / (long)n + 1, b;
    double *per_step = malloc((size_t)batches * sizeof(double)), check = 0.0;
    for (b = 0; b < batches; ++b) {
      double start;
      memset(state, 0, sizeof state);
      start = seconds();
      for (k = 0; k < n; ++k) mrptmd_step(state, input[2 * k], input[2 * k + 1], state);
      per_step[b] = (seconds() - start) / (double)n;
      check += state[1];
    }
    qsort(per_step, (size_t)batches, sizeof(double), by_value);
    printf("%.3f ns median per step over %ld batches of %zu steps (min %.3f, max %.3f; check %g)\\n",
           1e9 * per_step[batches / 2], batches, n, 1e9 * per_step[0], 1e9 * per_step[batches - 1], check);
    free(per_step);
  } else {
    for (k = 0; k < n; ++k) {
      mrptmd_step(state, input[2 * k], input[2 * k + 1], state);
      printf("%.17g %.17g %.17g %.17g %.17g\\n", state[0], state[1], state[2], state[3], state[4]);
    }
  }
  free(input);
  return 0;
}
"""


def c_step(p, form: DeviceForm, dt: float, generator: str) -> CStep:
    """The C files of one device's step; ``generator`` names what wrote them (the files' first line)."""
    form = check_form(form)
    p = np.asarray(p, dtype=float)
    substeps = substeps_for(p, dt)
    function = step_function(p, form, dt)
    sizes = {name: int(getattr(function, name)()) for name in ("sz_arg", "sz_res", "sz_iw", "sz_w")}
    comment = _comment(p, form, float(dt), substeps, generator)
    header = comment + "\n" + _HEADER.format(dt=float(dt), substeps=substeps, n_p=p.size)
    values = ", ".join(repr(float(v)) for v in p)
    names = ", ".join(f'"{name}"' for name in generated_parameters.PARAM_NAMES)
    wrapper = _WRAPPER.format(
        header=HEADER_NAME,
        values=values,
        names=names,
        n_iw=max(1, sizes["sz_iw"]),
        n_w=max(1, sizes["sz_w"]),
        n_arg=max(3, sizes["sz_arg"]),
        n_res=max(1, sizes["sz_res"]),
        casadi_name=CASADI_NAME,
        **sizes,
    )
    source = comment + "\n" + _casadi_c(function) + wrapper
    parameters = dict(zip(generated_parameters.PARAM_NAMES, (float(v) for v in p), strict=True))
    return CStep(header, source, HARNESS, float(dt), substeps, form, parameters, sizes)
