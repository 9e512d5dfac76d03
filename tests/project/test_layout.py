"""The house rules that import-linter cannot state: the rooms of validation/, no study reaching into another
study's private names, no package path from ``__file__``, and bad input told apart from our own bugs."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from mrptmd.base.errors import DivergedError, InputError, MissingInputError
from mrptmd.cli import main

ROOT = Path(__file__).resolve().parents[2]
ROOMS = {"api", "building", "design", "device", "ensemble", "numerics", "published", "studies"}


def test_validation_is_rooms_and_at_most_three_top_level_modules():
    validation = ROOT / "validation"
    rooms = {p.name for p in validation.iterdir() if p.is_dir() and (p / "__init__.py").exists()}
    modules = {p.name for p in validation.glob("*.py")} - {"__init__.py"}
    assert rooms == ROOMS
    assert len(modules) <= 3, sorted(modules)


def _imports(path: Path):
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module:
            for alias in node.names:
                yield node.module, alias.name


PACKAGE_FOLDERS = ("base", "cli", "derivation", "validation", "reports", "bench")


def _private_imports(path: Path) -> list[str]:
    """Another module's underscore names that the module at ``path`` uses: imported by name (absolute or relative),
    or reached as an attribute of a module it imports."""
    tree = ast.parse(path.read_text())
    offences, modules = [], set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):  # the project's own modules (an outside package's privates are its own)
            other = (node.module or "").rsplit(".", 1)[-1]
            for alias in node.names:
                if alias.name.startswith("_") and not alias.name.startswith("__") and other != path.stem:
                    offences.append(f"{path.name}: {node.module}.{alias.name}")
                elif not alias.name.startswith("_") and (node.level or (node.module or "").startswith("mrptmd")):
                    modules.add(alias.asname or alias.name)  # perhaps a module: `from x import simulation`
    for node in ast.walk(tree):
        if (
            isinstance(node, ast.Attribute)
            and isinstance(node.value, ast.Name)
            and node.value.id in modules
            and node.attr.startswith("_")
            and not node.attr.startswith("__")
        ):
            offences.append(f"{path.name}: {node.value.id}.{node.attr}")
    return offences


def test_no_module_uses_another_modules_private_names():
    """An underscore name is its module's own: what another module needs is public, so ``_`` means something."""
    offences = [
        o for folder in PACKAGE_FOLDERS for path in (ROOT / folder).rglob("*.py") for o in _private_imports(path)
    ]
    assert not offences


def test_the_check_above_finds_a_private_use_and_passes_a_public_or_own_one(tmp_path):
    planted = tmp_path / "a_study.py"
    planted.write_text(
        "from mrptmd.validation.studies.seismic_study import _tables, run_seismic_study\n"
        "from mrptmd.validation.studies.a_study import _own\n"
        "from mrptmd.validation.building import simulation\n"
        "from .figures import _save\n"
        "simulation._unrolled(1, 2)\nsimulation.MODES\nrun_seismic_study.__name__\n"
    )
    assert _private_imports(planted) == [
        "a_study.py: mrptmd.validation.studies.seismic_study._tables",
        "a_study.py: figures._save",
        "a_study.py: simulation._unrolled",
    ]


@pytest.mark.parametrize("package", ["validation", "derivation", "reports", "cli", "base"])
def test_no_package_code_finds_its_folders_from_its_own_file(package):
    """In an installed wheel ``__file__`` lies in site-packages: folders come from ``mrptmd.base.paths``."""
    users = [p.name for p in (ROOT / package).rglob("*.py") if "__file__" in p.read_text()]
    assert users == []


def test_every_bad_input_kind_is_an_input_error_and_its_builtin_kind():
    assert issubclass(MissingInputError, FileNotFoundError) and issubclass(MissingInputError, InputError)
    assert issubclass(DivergedError, FloatingPointError) and issubclass(DivergedError, InputError)
    assert issubclass(InputError, ValueError)


def test_a_bug_of_ours_exits_1_and_bad_input_exits_2(monkeypatch, capsys):
    from mrptmd.validation.studies import parameter_files

    def buggy(*_args, **_kwargs):
        raise ValueError("an internal slip, not the user's input")

    monkeypatch.setattr(parameter_files, "load_settings", buggy)
    assert main(["params", "--check", "whatever.toml"]) == 1
    assert "internal error (ValueError" in capsys.readouterr().err
    monkeypatch.undo()
    assert main(["params", "--check", "no-such-file.toml"]) == 2
    assert "no-such-file.toml" in capsys.readouterr().err
