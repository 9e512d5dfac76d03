"""The Python API: ``import mrptmd`` and its typed results, checked against the rooms it calls and the command
line it stands beside."""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest

import mrptmd
from mrptmd.base.errors import InputError
from mrptmd.cli import main
from mrptmd.validation.device.sine import sine_response


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def test_import_mrptmd_is_light_and_exports_exactly_the_api_s_names():
    import inspect
    import subprocess
    import sys

    probe = "import sys, mrptmd; print('mrptmd.validation' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True).stdout.strip() == "False"
    from mrptmd.validation import api

    public = {name for name, value in vars(api).items() if not name.startswith("_") and not inspect.ismodule(value)}
    # A researcher's names, not every room's: a few more as the library grows (identify, the C step), never all.
    assert set(mrptmd.__all__) == public and 15 <= len(mrptmd.__all__) <= 30
    assert all(getattr(mrptmd, name) is getattr(api, name) for name in mrptmd.__all__)
    with pytest.raises(AttributeError, match="no attribute 'simulate'"):
        mrptmd.simulate  # noqa: B018  a room's name is not the package's


def test_a_frequency_response_is_the_steady_state_solver_s_and_peaks_where_the_rig_reads_its_resonance():
    device = mrptmd.Device()
    frequencies = np.round(np.arange(1.8, 5.01, 0.1), 2)
    response = device.frequency_response(frequencies, current_a=(0.0, 3.0))
    direct = sine_response(frequencies, 3.0, 0.01, device.p)
    assert np.array_equal(response.absolute[1], direct.absolute_transmissibility)
    assert np.array_equal(response.relative[1], direct.relative_transmissibility)
    fine = device.resonances((0.0, 3.0))
    assert np.abs(response.peaks_hz().to_numpy() - fine.to_numpy()).max() <= 0.05 + 1e-9  # half the grid step
    frame = response.to_frame()
    assert len(frame) == 2 * frequencies.size and set(frame["current_a"]) == {0.0, 3.0}
    ax = response.plot()
    assert len(ax.lines) == 2 and "transmissibility" in ax.get_ylabel()
    given = plt.subplots()[1]
    assert response.plot("relative", ax=given) is given and len(given.lines) == 2


def test_a_resonance_map_is_the_device_s_resonances_at_each_amplitude():
    device = mrptmd.Device()
    found = device.resonance_map((0.0, 3.0), (10.0,))
    frame = found.to_frame()
    absolute = frame[frame["definition"] == "absolute"].set_index("current_A")["resonance_hz"]
    assert np.allclose(absolute.to_numpy(), device.resonances((0.0, 3.0)).to_numpy(), atol=0.011)  # its 0.01 Hz grid
    assert len(found.plot().lines) == 1
    with pytest.raises(InputError, match="definition = 'absolut'"):
        found.plot("absolut")
    with pytest.raises(InputError, match=r"amplitude_mm = \(-1.0,\)"):
        device.resonance_map((0.0,), (-1.0,))


def test_a_changed_device_changes_its_response_and_a_bad_name_or_value_is_refused_by_name():
    stiff = mrptmd.Device({"k_t": 2 * mrptmd.Device().parameters["k_t"]})
    assert stiff.resonances((0.0,)).iloc[0] > mrptmd.Device().resonances((0.0,)).iloc[0]
    with pytest.raises(InputError, match="m_pp"):
        mrptmd.Device({"m_pp": 1.0})
    with pytest.raises(InputError, match="m_p"):
        mrptmd.Device({"m_p": -1.0})
    with pytest.raises(InputError, match=r"current_a = \(4.0,\): one or more numbers, each in \[0, 3\] A"):
        mrptmd.Device().frequency_response([2.0], current_a=(4.0,))
    with pytest.raises(InputError, match=r"amplitude_mm = -10: a finite number > 0 \[mm\]"):
        mrptmd.Device().frequency_response([2.0], amplitude_mm=-10)
    with pytest.raises(InputError, match="form = 3"):
        mrptmd.Device(form=3)


def test_a_device_is_immutable_hashable_and_takes_a_form_by_name():
    device = mrptmd.Device({"m_p": 2})
    with pytest.raises(TypeError):
        device.overrides["m_p"] = -5.0  # checked once, so never changed after
    assert device == mrptmd.Device({"m_p": 2.0}) and len({device, mrptmd.Device({"m_p": 2.0})}) == 1
    assert mrptmd.Device(form="torque_scale").form == mrptmd.DeviceForm("torque_scale")


def _printed_floors(capsys) -> np.ndarray:
    lines = capsys.readouterr().out.splitlines()
    table = [line.split() for line in lines if line.startswith("  ") and len(line.split()) == 5]
    assert [int(row[0]) for row in table] == [1, 2, 3, 4, 5]
    return np.array([row[1:] for row in table], dtype=float)


@pytest.mark.parametrize(
    ("mode", "api", "argv"),
    [
        ("passive_on", {}, []),
        ("semi_active", {"window_s": 2.0, "delay_s": 0.25}, ["--window", "2.0", "--delay", "0.25"]),
        ("semi_active", {"law": "device_10mm"}, ["--params", "LAW"]),
        ("no_tmd", {"device": {"m_p": 2.0}, "no_tmd_device": "own"}, ["--set", "m_p=2.0", "--no-tmd-device", "own"]),
        # A parameter file's [form] runs its law (as identify writes a play): the API's device with that form.
        ("passive_on", {"device": {"k_t": 2.0}, "form": ("backlash", 0.01)}, ["--params", "FORM"]),
    ],
)
def test_the_api_s_seismic_run_is_the_command_line_s(mode, api, argv, records_folder, capsys, tmp_path):
    if "LAW" in argv:
        law = tmp_path / "law.toml"
        law.write_text('[controller]\nlaw = "device_10mm"\n')
        argv = ["--params", str(law)]
    if "FORM" in argv:
        form = tmp_path / "form.toml"
        form.write_text('[device]\nk_t = 2.0\n[form]\nname = "backlash"\ngap_rad = 0.01\n')
        argv = ["--params", str(form)]
    if "device" in api:
        name, gap = api.pop("form", ("published", 0.0))
        api = {**api, "device": mrptmd.Device(api["device"], form=mrptmd.DeviceForm(name, gap_rad=gap))}
    run = mrptmd.seismic("elcentro", mode, records=records_folder, **api)
    assert main(["seismic", "--record", "elcentro", "--mode", mode, "--records", str(records_folder), *argv]) == 0
    ours = run.to_frame()[["peak_disp_mm", "rms_disp_mm", "peak_acc_g", "rms_acc_g"]].to_numpy()
    assert np.allclose(ours, _printed_floors(capsys), atol=5e-5, rtol=0)  # its four decimals
    assert run.histories["displacement_mm"].shape == (5, run.t.size)
    assert run.sources["building"].startswith("identified") and run.sources["mode"] == mode


def test_a_seismic_run_s_histories_are_labelled_read_only_and_drawn(records_folder):
    run = mrptmd.seismic("elcentro", "passive_off", records=records_folder)
    long = run.histories_frame()
    assert len(long) == 5 * run.t.size and {"t_s", "floor", "displacement_mm", "acceleration_g"} <= set(long)
    assert np.allclose(
        long.groupby("floor")["displacement_mm"].apply(lambda v: np.abs(v).max()), run.metrics["peak_disp_mm"]
    )
    with pytest.raises(ValueError, match="read-only"):
        run.histories["displacement_mm"][0, 0] = 1.0
    assert len(run.plot(floors=(1, 5)).lines) == 2 and len(run.plot(floors=5).lines) == 1
    with pytest.raises(InputError, match="floors = \\(0,\\): floors 1-5"):
        run.plot(floors=(0,))


def test_a_seismic_run_refuses_what_it_would_not_use_and_says_each_setting_s_source():
    motion = mrptmd.synthetic_record("firm", seed=3)
    assert motion.acceleration_g.size > 100 and motion.name == "firm_seed3"
    with pytest.raises(InputError, match="window_s: controller settings apply to mode 'semi_active' only"):
        mrptmd.seismic(motion, "passive_off", window_s=2.0)
    with pytest.raises(InputError, match="mode = 'active'"):
        mrptmd.seismic(motion, "active")
    with pytest.raises(InputError, match="site = 'rock'"):
        mrptmd.synthetic_record("rock")
    with pytest.raises(InputError, match="neither a published record"):
        mrptmd.seismic("no_such_record", "passive_off")
    with pytest.raises(InputError, match="delay_s = 0.02: shorter than one controller hop"):
        mrptmd.seismic(motion, "semi_active", delay_s=0.02)
    with pytest.raises(InputError, match="no_tmd_device='own'"):
        mrptmd.seismic(motion, "no_tmd", device=mrptmd.Device({"m_p": 2.0}))
    with pytest.raises(InputError, match="30 g, outside"):
        mrptmd.seismic(mrptmd.record_from_array(np.full(500, 30.0), 0.01), "passive_off")
    run = mrptmd.seismic(motion, "semi_active", window_s=2.0)
    assert run.sources["window_s"] == "2" and run.sources["delay_s"].endswith("(the default)")
    default = mrptmd.seismic(motion, "semi_active")
    assert not np.array_equal(run.current_a, default.current_a)  # the window was used, not only named


def test_a_building_runs_the_device_it_was_identified_with():
    heavy = mrptmd.Device({"m_p": 5.0})
    building = mrptmd.Building.identified(device=heavy)
    assert building.modal_frequencies_hz()[0] == pytest.approx(mrptmd.Building.identified().modal_frequencies_hz()[0])
    motion = mrptmd.synthetic_record("firm", seed=3)
    alone = mrptmd.seismic(motion, "passive_off", building)
    both = mrptmd.seismic(motion, "passive_off", building, heavy)
    assert alone.to_frame().equals(both.to_frame()) and "another device" not in alone.sources["building"]
    other = mrptmd.seismic(motion, "passive_off", building, mrptmd.Device())
    assert "another device" in other.sources["building"]


def test_a_building_is_checked_storey_by_storey_and_a_missing_calibration_names_the_command(tmp_path):
    identified = mrptmd.Building.identified()
    storeys = mrptmd.Building(identified.stiffness_n_per_m[0], identified.damping_ns_per_m[0])
    assert np.allclose(storeys.modal_frequencies_hz(), identified.modal_frequencies_hz())
    with pytest.raises(InputError, match="stiffness"):
        mrptmd.Building((1e5,) * 4, (10.0,) * 5)
    with pytest.raises(InputError, match="make validate"):
        mrptmd.Building.calibrated(tmp_path)
    with pytest.raises(InputError, match="amplitude_factor"):
        mrptmd.Building(1e5, 10.0, amplitude_factor=0.0)
    with pytest.raises(InputError, match="m_f = 0.0"):
        mrptmd.Building(1e5, 10.0, floor_mass_kg=0.0)  # a zero given is refused, never read as the paper's
    with pytest.raises(InputError, match="zeta_1 = 2: a damping ratio in \\(0, 1\\)"):
        mrptmd.Building.identified(zeta_1=2)


def test_a_finished_design_reads_back_as_its_front_and_draws_it(design_run):
    code, output = design_run["job"].result(timeout=600)
    assert code == 0, output[-2000:]
    found = mrptmd.DesignResult.read(design_run["out"])
    front = pd.read_csv(design_run["out"] / "pareto.csv")
    assert found.to_frame().equals(front) and found.front_size == len(front)
    assert set(found.objectives) == {"p50:rms_disp_top", "p90:peak_drift"}
    ax = found.plot("held_out")
    assert len(ax.collections) >= 1 and "held-out" in ax.get_title()
    with pytest.raises(InputError, match="no finished design search"):
        mrptmd.DesignResult.read(design_run["out"] / "nowhere")


def _modules_of_the_api_s_docstrings() -> list[str]:
    """Every module that defines one of the API's classes or functions (its constants carry no docstring of their
    own: the examples of the functions that take them show them)."""
    import inspect

    from mrptmd.validation import api

    objects = [getattr(api, name) for name in mrptmd.__all__]
    return sorted({obj.__module__ for obj in objects if inspect.isclass(obj) or inspect.isfunction(obj)})


@pytest.mark.parametrize("module", _modules_of_the_api_s_docstrings())
def test_the_examples_in_the_api_s_docstrings_run(module):
    import doctest
    import importlib

    tests = [test for test in doctest.DocTestFinder().find(importlib.import_module(module)) if test.examples]
    runner, report = doctest.DocTestRunner(), []
    for test in tests:
        runner.run(test, out=report.append)
    # Each failure's expected and actual output in the message, not only a count.
    assert tests and runner.failures == 0, "".join(report)


def test_the_readme_s_python_snippet_runs(records_folder, monkeypatch):
    """The README's "From Python" block as written, on the tests' records folder; its design search is the one
    ``test_a_finished_design_reads_back_as_its_front_and_draws_it`` runs, so it is left out here."""
    import re
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    block = re.search(r"From Python:.*?```python\n(.*?)```", (root / "README.md").read_text(), re.S).group(1)
    lines = [line for line in block.splitlines() if "mrptmd.design(" not in line and not line.startswith("found.")]
    assert len(lines) >= 8 and sum("mrptmd.design(" in line for line in block.splitlines()) == 1
    monkeypatch.chdir(root)
    scope = {}
    exec("\n".join(lines).replace('"../shared/records"', repr(str(records_folder))), scope)  # noqa: S102
    assert scope["run"].mode == "constant_current" and scope["sweep"].absolute.shape == (2, 5)


def test_calibrate_from_python_names_its_arguments_and_reads_back_as_a_typed_result(records_folder, tmp_path):
    with pytest.raises(InputError, match=r"steps = 0: allowed >= 1"):
        mrptmd.calibrate("published", tmp_path / "o", family="model_forms", sampler="emcee", walkers=6, steps=0)
    with pytest.raises(InputError, match=r"walkers and steps are emcee's: sampler = 'nested' runs"):
        mrptmd.calibrate("table_highpass", tmp_path / "o", walkers=8)
    with pytest.raises(InputError, match="unknown setting.*chains"):
        mrptmd.calibrate("table_highpass", tmp_path / "o", chains=4)
    with pytest.raises(InputError, match="effective = 500.0: a whole number"):
        mrptmd.calibrate("table_highpass", tmp_path / "o", effective=500.0)
    with pytest.raises(InputError, match="seed = 4294967295: allowed 0-4294967294"):
        mrptmd.calibrate("table_highpass", tmp_path / "o", seed=2**32 - 1)  # its second run takes seed + 1
    assert not (tmp_path / "o").exists()  # refused before any folder was made
    found = mrptmd.calibrate(
        "published", tmp_path / "post", family="model_forms", sampler="emcee", walkers=6, steps=2,
        records=str(records_folder), log=lambda *_: None,
    )  # fmt: skip
    assert found.model.startswith("published") and found.facts["converged"] is False  # two steps: it says so
    assert list(found.to_frame()["constant"]) == ["log f_factor", "log first_storey_ratio", "log gain"]
    assert len(found.bands) == 80 and "NOT converged" in found.plot().get_title()
    with pytest.raises(InputError, match="no finished posterior run"):
        mrptmd.PosteriorResult.read(tmp_path)


def test_a_design_in_this_process_takes_no_cluster_settings():
    from pathlib import Path

    config = Path(__file__).resolve().parents[2] / "examples" / "design.toml"
    with pytest.raises(InputError, match="in_process = True runs no cluster"):
        mrptmd.design(config, in_process=True, workers=2)
