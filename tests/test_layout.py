"""The package layout: one package per stage, imports that follow the data flow, small modules and functions.

Read from the source with ``ast`` (nothing is imported), so a wrong import fails here even when it is never
executed. The stage order is the data flow of README "How it works"::

    base (errors, model, vocabulary, fileio, paths) -> config -> semantic -> sim -> knowledge -> results
    -> experiment -> validate -> commands -> cli

A module may import its own stage and the stages allowed below; the exceptions to plain order are the
point of the layout: the simulator never reads an ontology, and the results never reach back into the
experiment stage (run data is loaded first and handed to the report).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from kcf.experiment.fingerprint import module_imports

PACKAGE = Path(__file__).resolve().parent.parent / "kcf"
BASE = {"kcf", "kcf.errors", "kcf.model", "kcf.vocabulary", "kcf.fileio", "kcf.paths"}

ALLOWED: dict[str, set[str]] = {
    "base": {"base"},
    "config": {"base", "config"},
    "semantic": {"base", "config", "semantic"},
    "sim": {"base", "config", "sim"},  # never semantic
    "knowledge": {"base", "config", "semantic", "sim", "knowledge"},  # the repository: Q-tables + mappings
    "results": {"base", "config", "results"},  # never experiment, sim or semantic
    "experiment": {"base", "config", "semantic", "sim", "knowledge", "results", "experiment"},
    "validate": {"base", "config", "semantic", "validate"},
    "commands": {"base", "config", "semantic", "sim", "knowledge", "results", "experiment", "validate",
                 "commands"},
    "cli": {"base", "commands", "cli"},
    "main": {"base", "cli"},
}
STAGE_PACKAGES = ("config", "semantic", "sim", "knowledge", "experiment", "results", "validate", "commands")


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def stage_of(module: str) -> str:
    if module in BASE:
        return "base"
    if module == "kcf.cli":
        return "cli"
    if module == "kcf.__main__":
        return "main"
    second = module.split(".")[1]
    assert second in STAGE_PACKAGES, f"{module} is in no stage package"
    return second


def kcf_imports(path: Path) -> set[str]:
    """Every kcf module ``path`` imports, at the top or inside a function (the code fingerprint's reader)."""
    return module_imports(path, module_name(path))


def _is_package(name: str) -> bool:
    return (PACKAGE.parent.joinpath(*name.split(".")) / "__init__.py").is_file()


MODULES = sorted(PACKAGE.rglob("*.py"))
GRAPH = {module_name(path): kcf_imports(path) - {module_name(path)} for path in MODULES}


def test_every_module_sits_in_a_stage_package_or_the_base():
    top_level = sorted(p.name for p in PACKAGE.glob("*.py"))
    assert top_level == ["__init__.py", "__main__.py", "cli.py", "errors.py", "fileio.py", "model.py",
                         "paths.py", "vocabulary.py"]
    for stage in STAGE_PACKAGES:
        assert (PACKAGE / stage / "__init__.py").is_file(), stage


@pytest.mark.parametrize("module", sorted(GRAPH))
def test_imports_follow_the_data_flow(module):
    wrong = violations(module)
    assert not wrong, f"{module} ({stage_of(module)}) may not import {wrong}"


def test_there_is_no_import_cycle():
    # Package __init__ files re-export their modules; an edge into a package stands for its __init__ only.
    state: dict[str, int] = {}
    cycle: list[str] = []

    def visit(node: str, trail: list[str]) -> bool:
        state[node] = 1
        for nxt in sorted(GRAPH.get(node, ())):
            if nxt.startswith(node + ".") and _is_package(node):
                continue  # a package importing its own submodules (re-exports)
            if state.get(nxt) == 1:
                cycle.extend([*trail, node, nxt])
                return True
            if state.get(nxt) is None and visit(nxt, [*trail, node]):
                return True
        state[node] = 2
        return False

    for module in sorted(GRAPH):
        if state.get(module) is None and visit(module, []):
            break
    assert not cycle, " -> ".join(cycle)


@pytest.mark.parametrize("path", MODULES, ids=lambda p: module_name(p))
def test_modules_and_functions_are_small(path):
    text = path.read_text(encoding="utf-8")
    assert len(text.splitlines()) <= 400, f"{path.name}: {len(text.splitlines())} lines (> 400)"
    long = [
        f"{node.name} ({node.end_lineno - node.lineno + 1} lines)"
        for node in ast.walk(ast.parse(text))
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef) and node.end_lineno - node.lineno + 1 > 50
    ]
    assert not long, f"{path.name}: functions over 50 lines: {long}"


def violations(module: str) -> list[str]:
    allowed = ALLOWED[stage_of(module)]
    return sorted(imported for imported in GRAPH[module] if stage_of(imported) not in allowed)


def test_the_checker_sees_imports_inside_functions_and_from_package_imports(tmp_path, monkeypatch):
    text = "from kcf.sim import kernel\ndef f():\n    from kcf.semantic import oitm\n"
    text += "    import kcf.results.report\n"
    fake = tmp_path / "probe.py"
    fake.write_text(text, encoding="utf-8")
    found = module_imports(fake, "kcf.sim.game")
    assert found == {"kcf.sim.kernel", "kcf.semantic.oitm", "kcf.results.report"}
    monkeypatch.setitem(GRAPH, "kcf.sim.game", found)
    assert violations("kcf.sim.game") == ["kcf.results.report", "kcf.semantic.oitm"]
