"""The device step exported as C for real-time hybrid simulation: compiled with the machine's C compiler beside its
own harness, run on a record, and held against the Python evaluation of the same step and, at matched conditions,
against the building-free device march."""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest

import mrptmd
from mrptmd.cli import main
from mrptmd.generated import parameters as generated_parameters
from mrptmd.validation.building.records import G
from mrptmd.validation.device import march, realtime
from mrptmd.validation.numerics.compiled import Buffered

CC = shutil.which("cc")
needs_cc = pytest.mark.skipif(CC is None, reason="no C compiler (cc) on this machine: the exported C cannot be built")

# The C is the Python Function's own expression graph in IEEE double, built with -O2 and no fast-math: the two agree
# to the bit here (measured: 0). What a compiler may still change is the last bit of a sin/cos or a fused
# multiply-add, 1e-16 of a state; through ~8000 steps of a stick-slip history that stays far below 1e-9 of its peak.
SAME_STEP_RTOL = 1e-9
# The march evaluates the sine at each RK4 stage, the exported step holds the mid-interval sample over its interval:
# a second-order difference, (omega*dt)^2 = 1e-5 for 2 Hz at 4096 Hz, amplified up to tenfold at resonance.
MARCH_RTOL = 1e-4


def _compile(folder) -> str:
    program = folder / "harness"
    subprocess.run(
        [CC, "-O2", "-std=c99", "-o", str(program), str(folder / "harness.c"), str(folder / "mrptmd_device.c"), "-lm"],
        check=True,
        capture_output=True,
    )
    return str(program)


def _run_c(program: str, acceleration, current) -> np.ndarray:
    text = "".join(f"{float(a)!r} {float(c)!r}\n" for a, c in zip(acceleration, current, strict=True))
    out = subprocess.run([program], input=text, capture_output=True, text=True, check=True).stdout
    return np.loadtxt(out.splitlines(), ndmin=2)


def _run_python(function, acceleration, current) -> np.ndarray:
    step = Buffered(function)
    x_in, a_in, i_in = step.inputs
    x, states = np.zeros(realtime.N_STATE), np.zeros((len(acceleration), realtime.N_STATE))
    for k, (a, i) in enumerate(zip(acceleration, current, strict=True)):
        x_in[...], a_in[...], i_in[...] = x, a, i
        x = states[k] = step()[0].ravel()
    return states


def _record_slice(dt: float, seconds: float = 2.0):
    """Two seconds of a synthetic firm-site motion from its strong part [m/s^2] at the step's rate, and a current
    that steps 0 -> 1 -> 3 A."""
    record = mrptmd.synthetic_record("firm", seed=0)
    t = 5.0 + np.arange(int(round(seconds / dt))) * dt
    acceleration = np.interp(t, np.arange(record.acceleration_g.size) * record.dt, record.acceleration_g) * G
    current = np.select([t < 5.6, t < 6.2], [0.0, 1.0], 3.0)
    return acceleration, current


@pytest.fixture(scope="module")
def published(tmp_path_factory):
    folder = tmp_path_factory.mktemp("export") / "published"
    found = mrptmd.export_c(folder)
    return found, _compile(folder) if CC else None


@needs_cc
def test_the_compiled_c_runs_a_record_as_the_python_step_does(published):
    found, program = published
    acceleration, current = _record_slice(found.dt)
    ours = _run_c(program, acceleration, current)
    python = _run_python(found.step(), acceleration, current)
    peak = np.abs(python).max(axis=0)
    assert ours.shape == python.shape == (acceleration.size, 5)
    np.testing.assert_array_less(np.abs(ours - python).max(axis=0), SAME_STEP_RTOL * peak)
    assert 0.05 < np.mean(np.diff(python[:, 4]) != 0) < 0.95  # the record moves the element through both regimes


@needs_cc
def test_a_current_outside_the_fitted_range_runs_as_its_end(published):
    """-0.5 A runs as 0 A and 4 A as 3 A, on a motion strong enough that the element slips at either end (so the
    yield torque, which the current sets, shapes the history: 2.9 A's differs from 3 A's)."""
    found, program = published
    acceleration, _ = _record_slice(found.dt, seconds=1.0)
    strong = 8 * acceleration
    runs = {i: _run_c(program, strong, np.full(strong.size, i)) for i in (-0.5, 0.0, 2.9, 3.0, 4.0)}
    for current in (0.0, 3.0):
        assert np.count_nonzero(np.diff(runs[current][:, 4])) > 100, current
    np.testing.assert_array_equal(runs[-0.5], runs[0.0])
    np.testing.assert_array_equal(runs[4.0], runs[3.0])
    assert np.abs(runs[2.9][:, 1] - runs[3.0][:, 1]).max() > 1e-3 * np.abs(runs[3.0][:, 1]).max()


@needs_cc
def test_the_exported_step_follows_the_device_march_at_matched_conditions(published):
    """A 10 mm sine at 2.048 Hz, 0 A (near the 0 A resonance: the element slips most of each cycle). The march's
    RK4 step is the exported step's substep, so the two differ only in how the base acceleration is sampled."""
    found, program = published
    frequency, amplitude, current = 2.048, 0.01, 0.0
    steps_per_cycle = int(round(found.substeps / (frequency * found.dt)))
    assert steps_per_cycle * frequency * found.dt == pytest.approx(found.substeps, rel=1e-12)
    cycles = 2
    run = march.simulate_sine_batch(
        [frequency],
        [current],
        amplitude,
        cycles=cycles,
        record_cycles=1,
        steps_per_cycle=steps_per_cycle,
        keep_history=True,
    )
    n = cycles * steps_per_cycle // found.substeps
    omega = 2 * np.pi * frequency
    middle = (np.arange(n) + 0.5) * found.dt
    ours = _run_c(program, -amplitude * omega**2 * np.sin(omega * middle), np.full(n, current))
    rows = np.arange(1, n + 1) * found.substeps
    assert run.history["slipping"][:, 0].mean() > 0.5
    for column, name in enumerate(realtime.STATE_NAMES):
        if name == "xd_a":  # the march keeps no frame velocity
            continue
        reference = run.history[name][rows, 0]
        assert np.abs(ours[:, column] - reference).max() < MARCH_RTOL * np.abs(reference).max(), name


def test_the_files_name_their_generator_parameters_dt_and_model_hashes(published):
    found, _ = published
    header, source = found.header.read_text(), found.source.read_text()
    rows = {row["name"]: row for row in generated_parameters.PARAMETER_TABLE}
    for text in (header, source):
        assert "do not edit" in text and "Generated by mrptmd" in text and f"dt = {found.dt!r} s" in text
        for name, value in found.parameters.items():
            assert any(line.split()[1:4] == [name, repr(value), rows[name]["unit"]] for line in text.splitlines()), name
        for module, digest in realtime.model_hashes().items():
            assert len(digest) == 64 and f"{module:14s} {digest}" in text, module
    assert f"#define MRPTMD_SUBSTEPS {found.substeps}" in header and "malloc" not in source
    assert "int mrptmd_step(const double state[MRPTMD_N_STATE], double xg_ddot, double current" in header


@needs_cc
@pytest.mark.parametrize(
    "form",
    [
        mrptmd.DeviceForm("backlash_rate_dependent", gap_rad=0.002, creep_damping_nms=0.5),
        mrptmd.DeviceForm("bouc_wen", exponent=2.0),
        mrptmd.DeviceForm("torque_scale_compliance", kappa=0.6, carrier_stiffness_nm_per_rad=50.0),
    ],
    ids=lambda form: form.name,
)
def test_a_device_form_runs_in_c_as_in_python_and_changes_the_history(form, published, tmp_path):
    found = mrptmd.export_c(tmp_path / "c", device=mrptmd.Device({"m_p": 2.0}, form))
    acceleration, current = _record_slice(found.dt, seconds=1.0)
    ours = _run_c(_compile(tmp_path / "c"), acceleration, current)
    python = _run_python(found.step(), acceleration, current)
    np.testing.assert_array_less(np.abs(ours - python).max(axis=0), SAME_STEP_RTOL * np.abs(python).max(axis=0))
    paper = _run_python(published[0].step(), acceleration, current)
    assert np.abs(python[:, 1] - paper[:, 1]).max() > 0.05 * np.abs(paper[:, 1]).max()
    assert f"device form '{form.name}'" in found.header.read_text()


@pytest.mark.parametrize(
    ("argv", "said"),
    [
        (["--dt", "0"], "--dt 0: allowed (0, "),
        (["--dt", "-0.001"], "--dt -0.001: allowed (0, "),
        (["--dt", "nan"], "--dt nan: allowed (0, "),
        (["--dt", "0.2"], "--dt 0.2: allowed (0, 0.114"),
        (["--form", "viscous"], "--form viscous: the exported step supports published, torque_scale"),
        (["--form", "backlash", "--form-set", "kappa=2"], "--form-set kappa: form 'backlash' has no such constant"),
        (["--set", "k_q=1"], "k_q"),
    ],
)
def test_bad_input_is_refused_naming_it_and_its_range_before_any_file_is_written(argv, said, tmp_path, capsys):
    out = tmp_path / "c"
    assert main(["export", "--c", str(out), *argv]) == 2
    assert said in capsys.readouterr().err
    assert not out.exists()


def test_a_folder_of_another_command_or_a_file_is_refused_and_a_second_export_replaces_the_first(tmp_path, capsys):
    bench = tmp_path / "bench"
    bench.mkdir()
    (bench / "bench.csv").write_text("an earlier bench\n")
    assert main(["export", "--c", str(bench)]) == 2
    assert "holds the output of `mrptmd bench`" in capsys.readouterr().err
    assert sorted(p.name for p in bench.iterdir()) == ["bench.csv"]
    (tmp_path / "file").write_text("")
    assert main(["export", "--c", str(tmp_path / "file")]) == 2
    assert "--c " in capsys.readouterr().err
    out = tmp_path / "c"
    assert main(["export", "--c", str(out), "--dt", "0.001"]) == 0
    assert main(["export", "--c", str(out), "--dt", "0.002", "--set", "m_p=2"]) == 0
    assert "#define MRPTMD_DT 0.002" in (out / "mrptmd_device.h").read_text()
    assert sorted(p.name for p in out.iterdir()) == sorted([".mrptmd-output.json", "harness.c", *realtime.FILES])
