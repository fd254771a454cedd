"""The code fingerprint that ties stored knowledge to the code that learned it.

:func:`code_fingerprint` hashes the source text of the simulator's whole **import closure**: every kcf
module that :mod:`kcf.sim.learner` imports, directly or through others, read statically (``ast``, nothing
is imported). That covers the game rules and the kernel, the transfer checks and the array packing, the
config defaults (:mod:`kcf.config.rules`: start positions, presets), the model (:mod:`kcf.model`:
``ActionSpec.path_steps``) and the vocabulary. Editing any of them gives a new knowledge key, so stale
Q-tables are never reused; editing a report or a command does not.

>>> "kcf.model" in import_closure(["kcf.sim.learner"]) and "kcf.config.rules" in import_closure(["kcf.sim"])
True
>>> "kcf.semantic.oitm" in import_closure(["kcf.sim.learner"])
False
"""

from __future__ import annotations

import ast
import functools
import hashlib
import os
from collections.abc import Iterable
from pathlib import Path

PACKAGE_ROOT = Path(__file__).resolve().parent.parent
"""The folder of the ``kcf`` package."""
LEARNING_ROOTS = ("kcf.sim.learner",)
"""The modules whose import closure decides what is learned."""


def package_modules(root: Path | None = None) -> dict[str, Path]:
    """Every kcf module on disk under ``root`` (by default :data:`PACKAGE_ROOT`) by name (``kcf.sim.game``),
    read in one walk of the folder: a package is its ``__init__.py``, and a module ``a/b.py`` wins over a
    package ``a/b/``. A fingerprint takes one walk, not two ``stat`` calls per
    imported name."""
    modules: dict[str, Path] = {}
    top = str(PACKAGE_ROOT if root is None else root)
    for folder, subfolders, files in os.walk(top):
        subfolders[:] = sorted(name for name in subfolders if name != "__pycache__")
        relative = os.path.relpath(folder, top)
        parts = () if relative == os.curdir else tuple(relative.split(os.sep))
        for name in sorted(files):
            if name.endswith(".py"):
                stem = parts if name == "__init__.py" else (*parts, name[:-3])
                module = ".".join(("kcf", *stem))
                if name != "__init__.py" or module not in modules:
                    modules[module] = Path(folder, name)
    return modules


def module_imports(path: Path, module: str, modules: dict[str, Path] | None = None) -> set[str]:
    """Every kcf module the file ``path`` (the module named ``module``) imports, anywhere in its body.

    ``from kcf.sim import kernel`` counts as the module ``kcf.sim.kernel`` when that is a module (of
    ``modules``, by default :func:`package_modules`), else as the package ``kcf.sim``; relative imports are
    resolved against ``module``.
    """
    modules = package_modules() if modules is None else modules
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found: set[str] = set()
    for base, names in _import_statements(path.read_text(encoding="utf-8"), package):
        if names is None:
            found.add(base)
            continue
        for name in names:
            candidate = f"{base}.{name}"
            found.add(candidate if candidate in modules else base)
    found.discard(module)
    return found


@functools.lru_cache(maxsize=1024)
def _import_statements(text: str, package: str) -> tuple[tuple[str, tuple[str, ...] | None], ...]:
    """The kcf imports of the source ``text`` (of a module in ``package``): ``(module, None)`` for
    ``import module``, ``(base, names)`` for ``from base import names``. Keyed by the text itself, so an
    edited file is parsed again and an unchanged one once a process (the fingerprint is taken per run)."""
    found: list[tuple[str, tuple[str, ...] | None]] = []
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, ast.Import):
            found += [(alias.name, None) for alias in node.names if alias.name.split(".")[0] == "kcf"]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")
                base = ".".join(parts[: len(parts) - node.level + 1] + ([node.module] if node.module else []))
            if base.split(".")[0] == "kcf":
                found.append((base, tuple(alias.name for alias in node.names)))
    return tuple(found)


def import_closure(roots: Iterable[str]) -> list[str]:
    """The kcf modules ``roots`` import, transitively (with the roots and the packages on the way), sorted."""
    modules = package_modules()
    seen: set[str] = set()
    todo = list(roots)
    while todo:
        module = todo.pop()
        if module in seen:
            continue
        path = modules.get(module)
        if path is None:
            continue
        seen.add(module)
        parents = [".".join(module.split(".")[:i]) for i in range(1, module.count(".") + 1)]
        todo += [*module_imports(path, module, modules), *parents]  # importing a.b.c runs a and a.b first
    return sorted(seen)


def code_fingerprint(roots: tuple[str, ...] = LEARNING_ROOTS) -> str:
    """SHA-256 over the names and source texts of the import closure of ``roots``."""
    digest = hashlib.sha256()
    modules = package_modules()
    for module in import_closure(roots):
        path = modules[module]
        digest.update(module.encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()
