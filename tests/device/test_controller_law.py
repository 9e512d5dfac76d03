"""A parameter file's current law ([controller] law, ceiling_a): dumped and read back, checked, and run by seismic
with the law mapped for the run's own device."""

import dataclasses
import re

import pytest

from mrptmd.cli import main
from mrptmd.validation.building import controllers
from mrptmd.validation.building.controllers import LawController, StftController, controller_for_law
from mrptmd.validation.studies import parameter_files

RESONANCES = re.compile(r"10 mm resonance ([\d.]+) Hz at 0 A, ([\d.]+) Hz at 3 A")


def _seismic(records_folder, capsys, *arguments) -> str:
    assert main(["seismic", "--record", "elcentro", "--records", str(records_folder), *arguments]) == 0
    return capsys.readouterr().out


def _rows(out: str) -> list[str]:
    rows = [row for row in out.splitlines() if re.match(r"  [1-5] ", row)]
    assert len(rows) == 5, out
    return rows


def _law_line(out: str) -> str:
    (line,) = [line for line in out.splitlines() if line.startswith("controller: ")]
    return line


def test_the_law_keys_are_dumped_with_their_allowed_values_and_read_back(tmp_path):
    assert parameter_files.CONTROLLER_ROWS["law"][1] == controllers.LAWS  # the file allows what the CLI can build
    text = parameter_files.nominal_file()
    lines = text.splitlines()
    law, ceiling = lines.index('law = "eq24"'), lines.index("ceiling_a = 3.0")
    assert "allowed one of eq24, device_10mm, amplitude_aware;" in lines[law - 1], lines[law - 1]
    assert "[A], allowed [0, 3], at least initial_current_a;" in lines[ceiling - 1], lines[ceiling - 1]
    path = tmp_path / "nominal.toml"
    path.write_text(text)
    nominal = {**dataclasses.asdict(StftController()), "law": "eq24", "ceiling_a": 3.0}
    assert parameter_files.load_settings(path)["controller"] == nominal
    design = (
        text.replace('law = "eq24"', 'law = "device_10mm"')
        .replace("ceiling_a = 3.0", "ceiling_a = 1.5")
        .replace("initial_current_a = 1.8", "initial_current_a = 1.2")
    )
    path.write_text(design)
    read = parameter_files.load_settings(path)["controller"]
    assert read == {**nominal, "law": "device_10mm", "ceiling_a": 1.5, "initial_current_a": 1.2}


@pytest.mark.parametrize(
    ("lines", "message"),
    [
        ('law = "eq25"', "law = 'eq25': one of 'eq24', 'device_10mm', 'amplitude_aware'"),
        ("law = 24", "law = 24: one of 'eq24', 'device_10mm', 'amplitude_aware'"),
        ("ceiling_a = 4.0", "ceiling_a = 4.0: must be a number in [0, 3] A (the driver's largest current)"),
        ("ceiling_a = -1", "ceiling_a = -1: must be a number in [0, 3] A"),
        ('ceiling_a = "max"', "ceiling_a = 'max': a number in A, allowed [0, 3], at least initial_current_a"),
        (
            "ceiling_a = 1.0",
            "initial_current_a = 1.8 A (the default): above ceiling_a = 1.0 A, the driver's largest current; "
            "must be in [0, 1.0] A",
        ),
        ("ceiling_a = 1.0\ninitial_current_a = 2.0", "initial_current_a = 2.0 A: above ceiling_a = 1.0 A"),
    ],
)
def test_a_bad_law_or_ceiling_is_refused_naming_what_is_allowed(tmp_path, capsys, lines, message):
    path = tmp_path / "mine.toml"
    path.write_text(f"[controller]\n{lines}\n")
    assert main(["params", "--check", str(path)]) == 2
    err = capsys.readouterr().err
    assert f"{path}: [controller] {message}" in err and len(err.strip().splitlines()) == 2, err  # heading + one


def test_each_law_builds_its_controller_for_the_device_given(monkeypatch):
    from mrptmd.validation.device import current_law

    asked = []

    def law_for_device(p_device=None, device=None):
        asked.append(p_device)
        return "the device's law", "its map"

    monkeypatch.setattr(current_law, "law_for_device", law_for_device)
    paper, no_map = controller_for_law("eq24", 3.0, "a device", window_s=2.0)
    assert type(paper) is StftController and paper == StftController(window_s=2.0) and no_map is None
    capped, _ = controller_for_law("eq24", 2.0, "a device")
    assert isinstance(capped, controllers.CeiledEq24Controller) and capped.ceiling_a == 2.0 and asked == []
    held, table = controller_for_law("device_10mm", 2.5, "a device", hop_s=0.1)
    aware, _ = controller_for_law("amplitude_aware", 3.0, "another device")
    assert asked == ["a device", "another device"] and table == "its map"
    assert type(held) is LawController and (held.law, held.amplitude_mm, held.ceiling_a, held.hop_s) == (
        "the device's law",
        10.0,
        2.5,
        0.1,
    )
    assert type(aware) is LawController and aware.amplitude_mm is None and aware.ceiling_a == 3.0
    with pytest.raises(ValueError, match="law = 'eq25': must be one of 'eq24', 'device_10mm', 'amplitude_aware'"):
        controller_for_law("eq25")


def test_eq24_with_the_default_ceiling_is_the_run_without_the_keys(tmp_path, records_folder, capsys):
    without = _seismic(records_folder, capsys)
    path = tmp_path / "eq24.toml"
    path.write_text('[controller]\nlaw = "eq24"\nceiling_a = 3.0\n')
    given = _seismic(records_folder, capsys, "--params", str(path))
    assert _rows(given) == _rows(without)
    assert given.replace(f" (from {path})", "") == without  # the same run, said the same way but for the file
    assert 'law "eq24", the paper\'s Eq. 24 with its saturation (0 A below 2.3 Hz, 3 A above 4.6 Hz)' in _law_line(
        without
    )


def test_seismic_runs_the_devices_own_law_mapped_for_the_runs_device(tmp_path, records_folder, capsys):
    paper = _seismic(records_folder, capsys)
    path = tmp_path / "design.toml"
    path.write_text('[controller]\nlaw = "device_10mm"\n')
    own = _seismic(records_folder, capsys, "--params", str(path))
    assert _rows(own) != _rows(paper)
    line = _law_line(own)
    assert line.startswith(f'controller: law "device_10mm" (from {path}), the device\'s own I(f) at a held 10 mm')
    assert "mapped for this device" in line and "capped" not in line, line
    low, high = map(float, RESONANCES.search(line).groups())
    assert 1.5 < low < high < 6.0, line
    # The device the run simulates is the file's [device] with --set on top: the law is mapped for that one.
    path.write_text('[device]\nk_t = 2.5\n[controller]\nlaw = "device_10mm"\nceiling_a = 2.5\n')
    heavier = _law_line(_seismic(records_folder, capsys, "--params", str(path), "--set", "m_p=2.0"))
    assert heavier.endswith("; capped at 2.5 A (ceiling_a)"), heavier
    assert tuple(map(float, RESONANCES.search(heavier).groups())) != (low, high), (line, heavier)


def test_a_passive_mode_leaves_the_law_waiting_unused(tmp_path, records_folder, capsys):
    path = tmp_path / "design.toml"
    path.write_text('[controller]\nlaw = "amplitude_aware"\nceiling_a = 2.0\n')
    without = _seismic(records_folder, capsys, "--mode", "passive_on")
    assert _seismic(records_folder, capsys, "--mode", "passive_on", "--params", str(path)) == without
    assert "controller: " not in without


@pytest.mark.parametrize("law", ["eq24", "device_10mm"])
def test_a_ceiling_caps_every_current_of_the_run(some_records, building_p, law):
    from mrptmd.validation.building import simulation

    capped, _ = controller_for_law(law, 1.0, initial_current_a=1.0)
    uncapped = dataclasses.replace(capped, ceiling_a=3.0) if law != "eq24" else StftController(initial_current_a=1.0)
    run = simulation.simulate(some_records["elcentro"], "semi_active", building_p, controller=capped)
    free = simulation.simulate(some_records["elcentro"], "semi_active", building_p, controller=uncapped)
    assert free.current.max() > 1.5  # without the ceiling the controller asks for more: the cap has work to do
    assert run.current.max() == 1.0 and run.current.min() >= 0.0
