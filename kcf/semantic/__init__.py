"""Stage 2, semantic: ontologies loaded through the Protégé catalog, closed under reasoning, queried with
SPARQL.

The readers turn the closed graph into agent types and tasks (:mod:`kcf.model`), and :mod:`kcf.semantic.oitm`
resolves the inter-task mappings χ_S, χ_A into integer index arrays. Nothing from rdflib leaves this stage.
The names below are imported on first use (:func:`kcf.lazy_export`): importing this package loads no rdflib.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from kcf import lazy_export

if TYPE_CHECKING:
    from kcf.semantic.catalog import read_catalog
    from kcf.semantic.oitm import KnowledgeBase, load_knowledge_base, mapping_as_dict
    from kcf.semantic.ontology import OntologySet, load_ontologies
    from kcf.semantic.sparql import load_query, run_query

EXPORTS: dict[str, str] = {
    "KnowledgeBase": "kcf.semantic.oitm",
    "load_knowledge_base": "kcf.semantic.oitm",
    "mapping_as_dict": "kcf.semantic.oitm",
    "OntologySet": "kcf.semantic.ontology",
    "load_ontologies": "kcf.semantic.ontology",
    "read_catalog": "kcf.semantic.catalog",
    "load_query": "kcf.semantic.sparql",
    "run_query": "kcf.semantic.sparql",
}
"""Public name -> the module defining it."""

__all__ = [
    "KnowledgeBase",
    "OntologySet",
    "load_knowledge_base",
    "load_ontologies",
    "load_query",
    "mapping_as_dict",
    "read_catalog",
    "run_query",
]


def __getattr__(name: str) -> Any:
    return lazy_export(__name__, EXPORTS, name)
