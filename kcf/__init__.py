"""kcf: the knowledge co-creation framework (KCF) and hierarchical transfer learning (HTL).

Stages (one package each): config -> semantic (mappings from OWL + SPARQL) -> sim (compiled pursuit game +
Q-learning + eq. 8 transfer) -> results (metrics, report), run by experiment. See README.md.

A stage package re-exports its public names lazily: ``from kcf.semantic import load_knowledge_base`` imports
:mod:`kcf.semantic.oitm` when the name is first asked for, so importing one light module of a stage (such as
:mod:`kcf.config.presets`) does not load the whole stage, and ``kcf --help`` loads no rdflib or numba.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Mapping
from typing import Any

__version__ = "0.1.0"


def lazy_export(package: str, exports: Mapping[str, str], name: str) -> Any:
    """The body of a stage package's module ``__getattr__`` (PEP 562): ``name`` from the submodule
    ``exports`` names for it, imported now and kept on the package, so the next lookup is a plain attribute.

    >>> import kcf.results
    >>> lazy_export("kcf.results", {"jumpstart": "kcf.results.metrics"}, "jumpstart").__module__
    'kcf.results.metrics'

    Raises:
        AttributeError: ``name`` is not exported (``from package import submodule`` then imports the
            submodule, as for any package).
    """
    module = exports.get(name)
    if module is None:
        raise AttributeError(f"module {package!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    setattr(sys.modules[package], name, value)
    return value
