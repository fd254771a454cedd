"""An item's RDF description, in its own named graph, with standard vocabularies (and back).

The graph named by the item's IRI (:data:`~kcf.vocabulary.ITEM_PREFIX` + blob SHA-256) holds:

- **kcf**: ``kcf:KnowledgeItem``; ``kcf:agentType`` and ``kcf:task`` (the ontology's IRIs), ``kcf:gridSize``,
  and the ordered spaces that fix the table layout, ``kcf:actionSpace`` and ``kcf:stateSpace``, each an
  ``rdf:Seq`` of IRIs (``rdf:_1`` is column or slot 0);
- **PROV-O**: ``prov:wasAttributedTo`` the agent type, ``prov:wasGeneratedBy`` the learning run (a
  ``prov:Activity`` with ``kcf:seed``, ``kcf:episodes``, ``kcf:gameRules`` and ``kcf:learningParameters`` as
  ``rdf:JSON``, ``kcf:codeFingerprint``, ``kcf:ontologyFingerprint``) and, for knowledge learned by transfer,
  ``prov:wasDerivedFrom`` each source item with a ``prov:qualifiedDerivation`` whose ``prov:hadPlan`` is the
  resolved mapping: a ``prov:Plan`` named by the hash of its index tables;
- **DCAT**: ``dcat:distribution``, a ``dcat:Distribution`` with ``dcat:byteSize``, ``dcat:mediaType`` and an
  ``spdx:checksum`` (SHA-256);
- **ML-Schema**: the run is also an ``mls:Run`` that ``mls:executes`` ``kcf:QLearning``, has one
  ``mls:HyperParameterSetting`` input per learning parameter and outputs the item (an ``mls:Model``) and two
  ``mls:ModelEvaluation`` s: ``kcf:meanStepsLast100`` and ``kcf:episodesLearned``.

:func:`item_quads` writes an :class:`~kcf.knowledge.item.Item`; :func:`item_from_triples` reads it back from
the triples of its graph (a stored graph is untrusted too: a missing or malformed value is a KnowledgeError).
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from typing import Any

from pyoxigraph import BlankNode, Literal, NamedNode, Quad

from kcf.knowledge.item import Derivation, Item, ItemDescription
from kcf.vocabulary import (
    DCAT,
    ITEM_PREFIX,
    KCF,
    KNOWLEDGE_TERMS,
    MLS,
    PLAN_PREFIX,
    PROV,
    Q_TABLE_MEDIA_TYPE,
    RDF,
    SPDX,
    XSD,
)

TERMS = {name: NamedNode(KCF + name) for name in KNOWLEDGE_TERMS}
TYPE = NamedNode(RDF + "type")
JSON_TYPE = NamedNode(RDF + "JSON")
INTEGER, DOUBLE = NamedNode(XSD + "integer"), NamedNode(XSD + "double")


def item_iri(item_id: str) -> NamedNode:
    """The IRI of an item, which also names the graph describing it."""
    return NamedNode(ITEM_PREFIX + item_id)


def _prov(name: str) -> NamedNode:
    return NamedNode(PROV + name)


def _mls(name: str) -> NamedNode:
    return NamedNode(MLS + name)


def _dcat(name: str) -> NamedNode:
    return NamedNode(DCAT + name)


def _number(value: int | float) -> Literal:
    return Literal(repr(value), datatype=INTEGER if isinstance(value, int) else DOUBLE)


def _json(value: Any) -> Literal:
    return Literal(json.dumps(value, sort_keys=True, separators=(",", ":")), datatype=JSON_TYPE)


def item_quads(item: Item, agent_iri: str, task_iri: str) -> list[Quad]:
    """The quads describing ``item`` in its own graph.

    Args:
        item: the item.
        agent_iri, task_iri: the IRIs of its agent type and task, read from the repository's ontologies.
    """
    description = item.description
    subject, run = item_iri(item.id), BlankNode()
    agent = NamedNode(agent_iri)
    triples: list[tuple[Any, NamedNode, Any]] = [
        (subject, TYPE, TERMS["KnowledgeItem"]),
        (subject, TYPE, _prov("Entity")),
        (subject, TYPE, _mls("Model")),
        (subject, TERMS["agentType"], agent),
        (subject, TERMS["task"], NamedNode(task_iri)),
        (subject, TERMS["gridSize"], _number(description.grid_size)),
        (subject, TERMS["itemLabel"], Literal(description.label)),
        (subject, TERMS["teamPosition"], _number(description.position)),
        (subject, _prov("wasAttributedTo"), agent),
        (agent, TYPE, _prov("Agent")),
        (subject, _prov("wasGeneratedBy"), run),
    ]
    triples += _sequence(subject, TERMS["actionSpace"], item.actions)
    triples += _sequence(subject, TERMS["stateSpace"], item.slots)
    triples += _run_triples(run, subject, description)
    triples += _distribution_triples(subject, item)
    for source in description.derived_from:
        triples += _derivation_triples(subject, source)
    return [Quad(s, p, o, subject) for s, p, o in triples]


def _sequence(subject: NamedNode, predicate: NamedNode, iris: Iterable[str]) -> list[tuple[Any, ...]]:
    sequence = BlankNode()
    triples: list[tuple[Any, ...]] = [
        (subject, predicate, sequence),
        (sequence, TYPE, NamedNode(RDF + "Seq")),
    ]
    triples += [(sequence, NamedNode(f"{RDF}_{n + 1}"), NamedNode(iri)) for n, iri in enumerate(iris)]
    return triples


def _run_triples(run: BlankNode, subject: NamedNode, description: ItemDescription) -> list[tuple[Any, ...]]:
    triples: list[tuple[Any, ...]] = [
        (run, TYPE, _prov("Activity")),
        (run, TYPE, _mls("Run")),
        (run, _mls("executes"), TERMS["QLearning"]),
        (run, _mls("hasOutput"), subject),
        (run, TERMS["seed"], _number(description.seed)),
        (run, TERMS["runKey"], Literal(description.run_key)),
        (run, TERMS["episodes"], _number(description.episodes)),
        (run, TERMS["gameRules"], _json(description.game)),
        (run, TERMS["learningParameters"], _json(description.learning)),
        (run, TERMS["codeFingerprint"], Literal(description.code_fingerprint)),
        (run, TERMS["ontologyFingerprint"], Literal(description.ontology_fingerprint)),
    ]
    for name, value in sorted(description.learning.items()):
        setting = BlankNode()
        shown = (
            _number(value) if isinstance(value, int | float) and not isinstance(value, bool) else _json(value)
        )
        triples += [
            (run, _mls("hasInput"), setting),
            (setting, TYPE, _mls("HyperParameterSetting")),
            (setting, _mls("specifiedBy"), NamedNode(f"{KCF}learning/{name}")),
            (setting, _mls("hasValue"), shown),
        ]
    for measure, value in (
        ("meanStepsLast100", float(description.mean_steps_last_100)),
        ("episodesLearned", int(description.episodes_learned)),
    ):
        evaluation = BlankNode()
        triples += [
            (run, _mls("hasOutput"), evaluation),
            (evaluation, TYPE, _mls("ModelEvaluation")),
            (evaluation, _mls("specifiedBy"), TERMS[measure]),
            (evaluation, _mls("hasValue"), _number(value)),
        ]
    return triples


def _distribution_triples(subject: NamedNode, item: Item) -> list[tuple[Any, ...]]:
    distribution, checksum = BlankNode(), BlankNode()
    return [
        (subject, _dcat("distribution"), distribution),
        (distribution, TYPE, _dcat("Distribution")),
        (distribution, _dcat("byteSize"), _number(item.byte_size)),
        (distribution, _dcat("mediaType"), Literal(Q_TABLE_MEDIA_TYPE)),
        (distribution, NamedNode(SPDX + "checksum"), checksum),
        (checksum, TYPE, NamedNode(SPDX + "Checksum")),
        (checksum, NamedNode(SPDX + "algorithm"), NamedNode(SPDX + "checksumAlgorithm_sha256")),
        (checksum, NamedNode(SPDX + "checksumValue"), Literal(item.id)),
    ]


def _derivation_triples(subject: NamedNode, source: Derivation) -> list[tuple[Any, ...]]:
    derivation, plan = BlankNode(), NamedNode(PLAN_PREFIX + source.mapping)
    return [
        (subject, _prov("wasDerivedFrom"), item_iri(source.item)),
        (subject, _prov("qualifiedDerivation"), derivation),
        (derivation, TYPE, _prov("Derivation")),
        (derivation, _prov("entity"), item_iri(source.item)),
        (derivation, _prov("hadPlan"), plan),
        (plan, TYPE, _prov("Plan")),
        (plan, TERMS["mappingHash"], Literal(source.mapping)),
        (plan, TERMS["sourceAgent"], Literal(source.source_agent)),
        (plan, TERMS["targetAgent"], Literal(source.target_agent)),
        (plan, TERMS["sourceTask"], Literal(source.source_task)),
        (plan, TERMS["targetTask"], Literal(source.target_task)),
    ]
