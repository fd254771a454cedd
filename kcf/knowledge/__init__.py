"""Stage 4, knowledge: the repository where robots push what they learn and select what others learned.

Between the simulator and the experiments in the data flow: it reads Q-tables with :mod:`kcf.sim.qtable`
and resolves mappings with :mod:`kcf.semantic`, and the experiment stage publishes to it and pulls from it.
``Repository.open(PATH_OR_URL)`` opens a folder (embedded: blobs and an on-disk pyoxigraph store) or a
``kcf serve`` URL, with one API: ``put``, ``get``, ``list``, ``query``, ``select``, ``lineage``, ``verify``.
The names below are imported on first use (:func:`kcf.lazy_export`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from kcf import lazy_export

if TYPE_CHECKING:
    from kcf.knowledge.item import Derivation, Item, ItemDescription, mapping_hash
    from kcf.knowledge.lineage import Lineage
    from kcf.knowledge.repository import Repository
    from kcf.knowledge.select import Choice, Summary

EXPORTS: dict[str, str] = {
    "Repository": "kcf.knowledge.repository",
    "Lineage": "kcf.knowledge.lineage",
    "Item": "kcf.knowledge.item",
    "ItemDescription": "kcf.knowledge.item",
    "Derivation": "kcf.knowledge.item",
    "mapping_hash": "kcf.knowledge.item",
    "Choice": "kcf.knowledge.select",
    "Summary": "kcf.knowledge.select",
}
"""Public name -> the module defining it."""

__all__ = [
    "Choice",
    "Derivation",
    "Item",
    "ItemDescription",
    "Lineage",
    "Repository",
    "Summary",
    "mapping_hash",
]


def __getattr__(name: str) -> Any:
    return lazy_export(__name__, EXPORTS, name)
