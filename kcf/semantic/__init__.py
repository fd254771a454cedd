"""Stage 2, semantic: ontologies loaded through the Protégé catalog, closed under reasoning, queried with
SPARQL.

The readers turn the closed graph into agent types and tasks (:mod:`kcf.model`), and :mod:`kcf.semantic.oitm`
resolves the inter-task mappings χ_S, χ_A into integer index arrays. Nothing from rdflib leaves this stage.
"""

from kcf.semantic.oitm import KnowledgeBase, load_knowledge_base, mapping_as_dict
from kcf.semantic.ontology import OntologySet, load_ontologies, read_catalog
from kcf.semantic.sparql import load_query, run_query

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
