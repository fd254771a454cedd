"""The content of a knowledge-base cache entry (:mod:`kcf.semantic.cache`) and its JSON form, read as
untrusted input: every field is checked against the dataclass it fills, and anything else is
:class:`CorruptEntry`.

The closed graph is a JSON list of triples of terms (``["i", IRI]``, ``["b", blank node id]``,
``["l", lexical form, datatype IRI, language]``) rather than N-Triples: owlrl's closure holds generalised
triples (a literal as subject, ``"..."@en owl:sameAs "..."@en``) that N-Triples cannot write, and rdflib's N3
parser, which reads them, is slow and warns once per triple.

>>> rows, graph = {"action_mapping": [], "state_mapping": []}, {"namespaces": [], "triples": []}
>>> entry = CacheEntry("none", {}, {}, ClassHierarchy("T", {"T": 1}), ClassHierarchy("S", {}), rows, graph)
>>> decode(encode(entry)) == entry
True
>>> decode({"reasoner": 3})
Traceback (most recent call last):
kcf.semantic.cache_entry.CorruptEntry: hierarchies
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from typing import TYPE_CHECKING, Any

from kcf.model import ActionSpec, AgentType, StateSlot, TaskSpec
from kcf.semantic.hierarchy import ClassHierarchy
from kcf.vocabulary import ROLES, SIGHT_METRICS, SLOT_KINDS

if TYPE_CHECKING:
    from rdflib import Graph

MAPPING_QUERIES: dict[str, tuple[str, str]] = {
    "action_mapping": ("sourceAgent", "targetAgent"),
    "state_mapping": ("sourceTask", "targetTask"),
}
"""The mapping queries whose rows an entry holds, with their source and target variables."""
Row = dict[str, str | None]
"""A solution of a mapping query: variable name -> the term as a plain string (None: unbound)."""


class CorruptEntry(ValueError):
    """An entry that is not what this version of kcf writes (read as a cache miss)."""


@dataclass(frozen=True)
class CacheEntry:
    """What a knowledge base is rebuilt from without reasoning or SPARQL.

    Attributes:
        reasoner: the reasoner that closed the graph.
        agent_types: as :attr:`kcf.semantic.oitm.KnowledgeBase.agent_types`.
        tasks: as :attr:`kcf.semantic.oitm.KnowledgeBase.tasks`.
        action_hierarchy: levels below kcf:Action.
        state_hierarchy: levels below kcf:StateVariable.
        mapping_rows: query name (:data:`MAPPING_QUERIES`) -> its unbound rows, terms as plain strings.
        graph_data: the closed graph, ``{"namespaces": [[prefix, IRI], ...], "triples": [[s, p, o], ...]}``
            with terms as in the module docstring (:func:`graph_record`).
    """

    reasoner: str
    agent_types: dict[str, AgentType]
    tasks: dict[str, TaskSpec]
    action_hierarchy: ClassHierarchy
    state_hierarchy: ClassHierarchy
    mapping_rows: dict[str, list[Row]]
    graph_data: dict[str, list[list[Any]]]

    def graph(self) -> Graph:
        """The closed graph, made from :attr:`graph_data`."""
        from rdflib import BNode, Graph, Literal, URIRef

        def node(term: list[Any]) -> Any:
            if term[0] == "l":
                return Literal(term[1], datatype=term[2], lang=term[3])
            return URIRef(term[1]) if term[0] == "i" else BNode(term[1])

        graph = Graph()
        for prefix, namespace in self.graph_data["namespaces"]:
            graph.bind(prefix, namespace, override=False)
        graph.addN((node(s), node(p), node(o), graph) for s, p, o in self.graph_data["triples"])
        return graph


def graph_record(graph: Graph) -> dict[str, list[list[Any]]]:
    """A graph's prefixes and triples as JSON-ready lists (see :attr:`CacheEntry.graph_data`)."""
    from rdflib import BNode, Literal

    def term(node: Any) -> list[Any]:
        if isinstance(node, Literal):
            return ["l", str(node), None if node.datatype is None else str(node.datatype), node.language]
        return ["b" if isinstance(node, BNode) else "i", str(node)]

    return {
        "namespaces": [[prefix, str(namespace)] for prefix, namespace in graph.namespaces()],
        "triples": [[term(s), term(p), term(o)] for s, p, o in graph],
    }


def encode(entry: CacheEntry) -> dict[str, Any]:
    """The JSON-ready body of an entry."""
    return {
        "reasoner": entry.reasoner,
        "agent_types": [asdict(agent) for agent in entry.agent_types.values()],
        "tasks": [asdict(task) for task in entry.tasks.values()],
        "hierarchies": {
            "action": asdict(entry.action_hierarchy),
            "state": asdict(entry.state_hierarchy),
        },
        "mapping_rows": entry.mapping_rows,
        "graph": entry.graph_data,
    }


def decode(body: Any) -> CacheEntry:
    """An entry from its JSON body, every field checked against the dataclass it fills.

    Raises:
        CorruptEntry: a field is missing, unknown or of the wrong type, or a name occurs twice.
    """
    hierarchies, rows = _field(body, "hierarchies", dict), _field(body, "mapping_rows", dict)
    if sorted(rows) != sorted(MAPPING_QUERIES):
        raise CorruptEntry("mapping_rows")
    return CacheEntry(
        reasoner=_field(body, "reasoner", str),
        agent_types=_by_name([_value("AgentType", item) for item in _field(body, "agent_types", list)]),
        tasks=_by_name([_value("TaskSpec", item) for item in _field(body, "tasks", list)]),
        action_hierarchy=_value("ClassHierarchy", _field(hierarchies, "action", dict)),
        state_hierarchy=_value("ClassHierarchy", _field(hierarchies, "state", dict)),
        mapping_rows={query: [_value("Row", row) for row in _field(rows, query, list)] for query in rows},
        graph_data=_graph(_field(body, "graph", dict)),
    )


RECORDS: dict[str, type] = {
    "AgentType": AgentType,
    "ActionSpec": ActionSpec,
    "TaskSpec": TaskSpec,
    "StateSlot": StateSlot,
    "ClassHierarchy": ClassHierarchy,
}
"""The dataclasses an entry holds, by the name their fields' annotations use."""
CHOICES: dict[str, tuple[str, ...]] = {"Role": ROLES, "SightMetric": SIGHT_METRICS, "SlotKind": SLOT_KINDS}


def _value(annotation: str, data: Any) -> Any:
    """``data`` (decoded JSON) as the type a field's annotation names (``str``, ``tuple[ActionSpec, ...]``,
    ``dict[str, int]``, ``Role``...); CorruptEntry when it is not one."""
    if annotation in RECORDS:
        record = RECORDS[annotation]
        names = [field.name for field in fields(record)]
        if not isinstance(data, dict) or sorted(data) != sorted(names):
            raise CorruptEntry(annotation)
        return record(**{field.name: _value(str(field.type), data[field.name]) for field in fields(record)})
    if annotation.startswith("tuple[") and annotation.endswith(", ...]") and isinstance(data, list):
        return tuple(_value(annotation[6:-6], item) for item in data)
    if annotation == "dict[str, int]" and isinstance(data, dict):
        return {_value("str", key): _value("int", value) for key, value in data.items()}
    if annotation == "Row" and isinstance(data, dict):
        return {_value("str", key): _value("str | None", value) for key, value in data.items()}
    if annotation in CHOICES and data in CHOICES[annotation]:
        return data
    kinds = {"str": str, "int": int, "str | None": (str, type(None))}
    if annotation in kinds and isinstance(data, kinds[annotation]) and not isinstance(data, bool):
        return data
    raise CorruptEntry(f"not a {annotation}: {str(data)[:40]!r}")


def _graph(data: Any) -> dict[str, list[list[Any]]]:
    """A checked :attr:`CacheEntry.graph_data`."""
    namespaces, triples = _field(data, "namespaces", list), _field(data, "triples", list)
    for pair in namespaces:
        if not (isinstance(pair, list) and len(pair) == 2 and all(isinstance(x, str) for x in pair)):
            raise CorruptEntry("namespaces")
    for triple in triples:
        if not (isinstance(triple, list) and len(triple) == 3 and all(map(_is_term, triple))):
            raise CorruptEntry(f"not a triple: {str(triple)[:60]!r}")
    return {"namespaces": namespaces, "triples": triples}


def _is_term(term: Any) -> bool:
    """``["i", IRI]``, ``["b", id]`` or ``["l", lexical form, datatype or null, language or null]``."""
    if not isinstance(term, list) or not term or not all(isinstance(x, str | None) for x in term):
        return False
    if term[0] == "l":
        return len(term) == 4 and isinstance(term[1], str)
    return term[0] in ("i", "b") and len(term) == 2 and isinstance(term[1], str)


def _field(data: Any, key: str, kind: type) -> Any:
    """``data[key]``, which must be a ``kind``."""
    value = data.get(key) if isinstance(data, dict) else None
    if not isinstance(value, kind):
        raise CorruptEntry(key)
    return value


def _by_name(items: list[Any]) -> dict[str, Any]:
    table = {item.name: item for item in items}
    if len(table) != len(items):
        raise CorruptEntry("a name occurs twice")
    return table
