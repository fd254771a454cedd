"""A snappy command line: ``kcf --version`` and ``kcf --help`` load none of the heavy libraries, and the stage
packages re-export their names lazily (importing one light module does not load the whole stage).

The import checks run in a fresh interpreter: this test process has long imported everything.
"""

from __future__ import annotations

import ast
import importlib
import json
import subprocess
import sys
from pathlib import Path

import pytest

from kcf.cli import main

HEAVY = ("rdflib", "owlrl", "owlready2", "pyshacl", "pyoxigraph", "numba", "numpy", "pydantic", "yaml",
         "matplotlib", "rich")
STAGES = ("config", "semantic", "sim", "knowledge", "experiment", "results", "validate")
PACKAGE = Path(__file__).resolve().parents[2] / "kcf"


def loaded_after(code: str) -> list[str]:
    """The heavy libraries a fresh interpreter has imported after running ``code``."""
    probe = f"{code}\nimport json, sys\nprint(json.dumps(sorted(m for m in {HEAVY!r} if m in sys.modules)))"
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.splitlines()[-1])


def test_importing_the_cli_and_printing_help_and_version_loads_no_heavy_library():
    code = 'from kcf.cli import main\nassert main(["--help"]) == 0\nassert main(["--version"]) == 0'
    assert loaded_after(code) == []


@pytest.mark.parametrize(
    "module",
    ["kcf.config.presets", "kcf.validate.findings", "kcf.semantic", "kcf.sim", "kcf.knowledge",
     "kcf.experiment"],
)
def test_a_light_module_or_a_package_alone_loads_nothing_heavy(module):
    assert loaded_after(f"import {module}") == []


def test_help_lists_every_command(capsys):
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    commands = ("agents", "resolve", "query", "simulate", "bench", "run", "report", "reproduce", "validate")
    for command in (*commands, "roundtrip", "knowledge", "serve", "cocreate"):
        assert command in out


def test_preset_choices_come_from_the_presets_table(capsys):
    assert main(["simulate", "--preset", "no-such-preset"]) == 2
    assert "closest-levels" in capsys.readouterr().err


def type_checking_imports(package: str) -> dict[str, str]:
    """Name -> module of the ``from ... import`` lines in the package's ``if TYPE_CHECKING:`` block."""
    tree = ast.parse((PACKAGE / package / "__init__.py").read_text(encoding="utf-8"))
    found: dict[str, str] = {}
    for node in tree.body:
        if isinstance(node, ast.If) and isinstance(node.test, ast.Name) and node.test.id == "TYPE_CHECKING":
            for line in node.body:
                assert isinstance(line, ast.ImportFrom) and line.module
                found |= {alias.name: line.module for alias in line.names}
    return found


@pytest.mark.parametrize("stage", STAGES)
def test_a_stage_package_exports_what_it_declares(stage):
    package = importlib.import_module(f"kcf.{stage}")
    # __all__, the lazy table and the type checkers' imports name the same things
    assert sorted(package.__all__) == sorted(package.EXPORTS) == sorted(type_checking_imports(stage))
    assert package.EXPORTS == type_checking_imports(stage)
    for name, module in package.EXPORTS.items():
        assert getattr(package, name) is getattr(importlib.import_module(module), name)
    with pytest.raises(AttributeError, match="no attribute 'no_such_name'"):
        package.no_such_name  # noqa: B018


def test_a_submodule_is_still_importable_from_its_package():
    from kcf.sim import kernel

    assert kernel.__name__ == "kcf.sim.kernel"


@pytest.mark.slow  # a fresh interpreter importing numba
def test_simulate_stays_the_function_when_its_module_is_imported_first():
    code = (
        "import types\nimport kcf.experiment.simulate\nfrom kcf.experiment import simulate\n"
        "assert not isinstance(simulate, types.ModuleType) and simulate.__name__ == 'simulate'"
    )
    assert "numpy" in loaded_after(code)  # it ran (and imported the stage)
