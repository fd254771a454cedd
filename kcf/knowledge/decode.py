"""An item read back from the triples of its graph (:mod:`kcf.knowledge.description` writes them).

A stored graph is untrusted input like any other: a value missing, repeated where one is expected, or of the
wrong kind is a :class:`~kcf.errors.KnowledgeError` naming the item and the property.
"""

from __future__ import annotations

import json
from collections import defaultdict
from collections.abc import Iterable, Mapping
from typing import Any

from pyoxigraph import Literal, NamedNode

from kcf.errors import KnowledgeError
from kcf.knowledge.description import TERMS, TYPE, item_iri
from kcf.knowledge.item import Derivation, Item, ItemDescription, ItemNotFound
from kcf.vocabulary import DCAT, MLS, PROV, RDF, SPDX


class _Graph:
    """The triples of one item's graph, indexed by subject and predicate."""

    def __init__(self, item_id: str, triples: Iterable[Any]) -> None:
        self.item_id = item_id
        self.index: dict[Any, dict[str, list[Any]]] = defaultdict(lambda: defaultdict(list))
        for triple in triples:
            self.index[triple.subject][triple.predicate.value].append(triple.object)

    def values(self, subject: Any, predicate: str) -> list[Any]:
        return self.index.get(subject, {}).get(predicate, [])

    def one(self, subject: Any, predicate: str) -> Any:
        found = self.values(subject, predicate)
        if len(found) != 1:
            raise KnowledgeError(
                f"the description has {len(found)} value(s) of <{predicate}>, expected one",
                file=f"item {self.item_id}",
                element=predicate,
            )
        return found[0]

    def literal(self, subject: Any, predicate: str) -> str:
        value = self.one(subject, predicate)
        if not isinstance(value, Literal):
            raise KnowledgeError("expected a literal", file=f"item {self.item_id}", element=predicate)
        return value.value

    def integer(self, subject: Any, predicate: str) -> int:
        text = self.literal(subject, predicate)
        try:
            return int(text)
        except ValueError:
            raise KnowledgeError(
                f"not an integer: {text[:40]!r}", file=f"item {self.item_id}", element=predicate
            ) from None

    def json(self, subject: Any, predicate: str) -> Any:
        try:
            return json.loads(self.literal(subject, predicate))
        except (ValueError, RecursionError):
            raise KnowledgeError("not JSON", file=f"item {self.item_id}", element=predicate) from None

    def sequence(self, subject: Any, predicate: str) -> tuple[str, ...]:
        members = self.index.get(self.one(subject, predicate), {})
        numbered = {
            int(key[len(RDF) + 1 :]): value
            for key, value in members.items()
            if key.startswith(RDF + "_") and key[len(RDF) + 1 :].isdigit()
        }
        if sorted(numbered) != list(range(1, len(numbered) + 1)) or any(
            len(v) != 1 for v in numbered.values()
        ):
            raise KnowledgeError("not a whole rdf:Seq", file=f"item {self.item_id}", element=predicate)
        return tuple(numbered[n][0].value for n in sorted(numbered))


def item_from_triples(
    item_id: str, triples: Iterable[Any], agent_names: Mapping[str, str], task_names: Mapping[str, str]
) -> Item:
    """The :class:`Item` described by ``triples`` (the item's graph).

    Args:
        item_id: the item's id (the SHA-256 of its blob).
        triples: the triples (or quads) of its graph.
        agent_names, task_names: IRI -> name, from the repository's ontologies.

    Raises:
        KnowledgeError: the description lacks a value, or holds a malformed one.
    """
    graph = _Graph(item_id, triples)
    subject = item_iri(item_id)
    if TERMS["KnowledgeItem"] not in graph.values(subject, TYPE.value):
        raise ItemNotFound("no such item in the repository", element=item_id)
    description = _description(graph, subject, agent_names, task_names)
    distribution = graph.one(subject, DCAT + "distribution")
    checksum = graph.literal(graph.one(distribution, SPDX + "checksum"), SPDX + "checksumValue")
    if checksum != item_id:
        raise KnowledgeError(
            f"the description's checksum {checksum[:64]} is not the item's id",
            file=f"item {item_id}",
            element="spdx:checksumValue",
        )
    return Item(
        item_id,
        description,
        graph.integer(distribution, DCAT + "byteSize"),
        graph.sequence(subject, TERMS["actionSpace"].value),
        graph.sequence(subject, TERMS["stateSpace"].value),
    )


def _description(
    graph: _Graph, subject: Any, agent_names: Mapping[str, str], task_names: Mapping[str, str]
) -> ItemDescription:
    run = graph.one(subject, PROV + "wasGeneratedBy")
    agent_iri, task_iri = (graph.one(subject, TERMS[name].value).value for name in ("agentType", "task"))
    evaluations = {
        graph.one(node, MLS + "specifiedBy").value: graph.literal(node, MLS + "hasValue")
        for node in graph.values(run, MLS + "hasOutput")
        if NamedNode(MLS + "ModelEvaluation") in graph.values(node, TYPE.value)
    }
    return ItemDescription(
        agent=agent_names.get(agent_iri, agent_iri),
        task=task_names.get(task_iri, task_iri),
        grid_size=graph.integer(subject, TERMS["gridSize"].value),
        seed=graph.integer(run, TERMS["seed"].value),
        episodes=graph.integer(run, TERMS["episodes"].value),
        game=graph.json(run, TERMS["gameRules"].value),
        learning=graph.json(run, TERMS["learningParameters"].value),
        code_fingerprint=graph.literal(run, TERMS["codeFingerprint"].value),
        ontology_fingerprint=graph.literal(run, TERMS["ontologyFingerprint"].value),
        mean_steps_last_100=float(evaluations.get(TERMS["meanStepsLast100"].value, "nan")),
        episodes_learned=int(float(evaluations.get(TERMS["episodesLearned"].value, "0"))),
        derived_from=tuple(
            sorted(
                (_derivation(graph, node) for node in graph.values(subject, PROV + "qualifiedDerivation")),
                key=lambda derivation: (derivation.item, derivation.mapping),
            )
        ),
        label=graph.literal(subject, TERMS["itemLabel"].value),
        run_key=graph.literal(run, TERMS["runKey"].value),
        position=graph.integer(subject, TERMS["teamPosition"].value),
    )


def _derivation(graph: _Graph, node: Any) -> Derivation:
    source = graph.one(node, PROV + "entity").value
    plan = graph.one(node, PROV + "hadPlan")
    ends = [
        graph.literal(plan, TERMS[name].value)
        for name in ("sourceAgent", "targetAgent", "sourceTask", "targetTask")
    ]
    return Derivation(source.rpartition(":")[2], graph.literal(plan, TERMS["mappingHash"].value), *ends)
