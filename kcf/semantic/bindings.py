"""``kcf query --bind NAME=VALUE``: turn the user's bindings into RDF terms and apply them so that a bound
variable always *restricts* the solutions.

rdflib's ``initBindings`` substitutes a value before evaluation. That is exact (and fast) for a variable
that every solution binds through a triple pattern outside any ``OPTIONAL`` (``?sourceAgent`` of
``action_mapping.rq``): those go in as initBindings. For a variable bound only inside an ``OPTIONAL`` (or
by an aggregate), substitution restricts nothing: the ``OPTIONAL`` just fails to match and every solution
comes back *showing* the bound value. Such bindings, and literal values (compared by value, so ``1``
matches ``"1"^^xsd:nonNegativeInteger``), are applied instead as a filter on the solutions, as
``FILTER (?NAME = VALUE)`` would: a solution is kept when the variable is bound to that value.

>>> from kcf.semantic.sparql import load_query
>>> sorted(required_variables(load_query("agent_types")))
['agent']
>>> plan = plan_bindings(load_query("agent_types"), {"agent": URIRef("urn:a"), "sightRadius": Literal(3)})
>>> sorted(plan.initial), sorted(plan.filters)
(['agent'], ['sightRadius'])
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from decimal import Decimal
from typing import TYPE_CHECKING

from rdflib import BNode, Literal, URIRef, Variable
from rdflib.plugins.sparql.parserutils import CompValue
from rdflib.term import Node

from kcf.errors import QueryError
from kcf.semantic.sparql import LoadedQuery, prefix_map

if TYPE_CHECKING:
    from kcf.semantic.oitm import KnowledgeBase

#: Query modifiers at the top of a query's algebra: their solutions bind what their pattern binds.
_MODIFIERS = ("SelectQuery", "AskQuery", "ConstructQuery", "DescribeQuery", "Slice", "Distinct", "Reduced")


def required_variables(query: LoadedQuery) -> frozenset[str]:
    """The variables every solution binds through a triple pattern outside any OPTIONAL (names, no ``?``).

    Conservative: a variable bound only by OPTIONAL, one side of a UNION, BIND, VALUES or an aggregate is left
    out, and so is a variable of a sub-query that the sub-query does not select.
    """
    return frozenset(_bound_by(query.prepared.algebra, top=True))


def _bound_by(node: object, top: bool) -> set[str]:
    """The variables ``node``'s solutions certainly bind (see :func:`required_variables`)."""
    if not isinstance(node, CompValue):
        return set()
    name = node.name
    if name == "BGP":
        return {str(term) for triple in node.triples for term in triple if isinstance(term, Variable)}
    if name == "Join":
        return _bound_by(node.p1, False) | _bound_by(node.p2, False)
    if name in ("LeftJoin", "Minus"):
        return _bound_by(node.p1, False)
    if name == "Union":
        return _bound_by(node.p1, False) & _bound_by(node.p2, False)
    if name in _MODIFIERS or name == "OrderBy":
        return _bound_by(node.p, top)
    if name == "Project":
        inner = _bound_by(node.p, False)
        return inner if top else inner & {str(variable) for variable in node.PV}
    if name in ("Filter", "Extend", "Graph", "ToMultiSet"):
        return _bound_by(node.p, False)
    return set()  # Group, AggregateJoin, values...: not known to bind anything


@dataclass(frozen=True)
class BindingPlan:
    """How to apply the bindings: ``initial`` as rdflib initBindings, ``filters`` on the solutions."""

    initial: dict[str, Node]
    filters: dict[str, Node]

    def keeps(self, solution: Mapping[str, Node | None]) -> bool:
        """Whether a solution has every filtered variable bound to its value (literals compared by value)."""
        for name, value in self.filters.items():
            found = solution.get(name)
            if found is None:
                return False
            if isinstance(value, Literal) and isinstance(found, Literal):
                if not (found.eq(value) if _comparable(found, value) else found == value):
                    return False
            elif found != value:
                return False
        return True


def _comparable(found: Literal, value: Literal) -> bool:
    """Both numbers, or both plain strings: compare their values, as SPARQL's ``=`` does."""
    return isinstance(found.value, int | float | Decimal) == isinstance(value.value, int | float | Decimal)


def plan_bindings(query: LoadedQuery, bindings: Mapping[str, Node]) -> BindingPlan:
    """Split ``bindings`` into initBindings (IRIs of required variables) and solution filters (the rest).

    Raises:
        QueryError: a variable that must be filtered is not selected by the query (or the query is not a
            SELECT), so no solution shows it.
    """
    required = required_variables(query)
    selected = {variable.lstrip("?") for variable in query.variables}
    initial: dict[str, Node] = {}
    filters: dict[str, Node] = {}
    for name, value in bindings.items():
        if name in required and (not isinstance(value, Literal) or name not in selected):
            initial[name] = value
        elif name in selected:
            filters[name] = value
        else:
            raise QueryError(
                f"--bind {name}: ?{name} is bound only inside OPTIONAL (or by BIND, VALUES, an aggregate) "
                "and the query does not select it, so binding it would restrict nothing; select it, or move "
                "it out of the OPTIONAL",
                file=str(query.path),
                element=name,
            )
    return BindingPlan(initial=initial, filters=filters)


def literal_for(text: str) -> Literal:
    """An unquoted ``--bind`` value that is no name or IRI: an integer or decimal literal, else a string.

    >>> literal_for("3").datatype, literal_for("-1.5").datatype, literal_for("chebyshev").datatype
    (rdflib.term.URIRef('http://www.w3.org/2001/XMLSchema#integer'), \
rdflib.term.URIRef('http://www.w3.org/2001/XMLSchema#decimal'), None)
    """
    if re.fullmatch(r"[+-]?\d+", text):
        return Literal(int(text))
    if re.fullmatch(r"[+-]?\d*\.\d+", text):
        return Literal(Decimal(text))
    return Literal(text)


def is_iri(text: str) -> bool:
    """Whether ``text`` can be an absolute IRI (a scheme, no spaces or angle brackets).

    >>> is_iri("https://w3id.org/kcf/agents#prey"), is_iri("not an iri"), is_iri("")
    (True, False, False)
    """
    return bool(re.fullmatch(r"[A-Za-z][A-Za-z0-9+.-]*:[^\s<>\"{}|\\^`]*", text))


def parse_bindings(texts: Sequence[str], query: LoadedQuery, kb: KnowledgeBase) -> dict[str, Node]:
    """Every ``--bind NAME=VALUE`` as a variable -> RDF term map (see :func:`parse_binding`).

    Raises:
        QueryError: a bad binding, or a variable bound twice.
    """
    bindings: dict[str, Node] = {}
    for text in texts:
        name, term = parse_binding(text, query, kb)
        if name in bindings:
            raise QueryError(
                f"--bind {text}: ?{name} is already bound to {show_term(bindings[name])}; "
                "bind each variable once",
                file=str(query.path),
                element=name,
            )
        bindings[name] = term
    return bindings


def query_variables(query: LoadedQuery) -> list[str]:
    """Every variable name the query text uses (comments and strings ignored), in order of appearance."""
    text = re.sub(r'"(?:[^"\\]|\\.)*"|#[^\n]*', " ", query.text)
    names: list[str] = []
    for name in re.findall(r"[?$]([A-Za-z_]\w*)", text):
        if name not in names:
            names.append(name)
    return names


def parse_binding(text: str, query: LoadedQuery, kb: KnowledgeBase) -> tuple[str, Node]:
    """``NAME=VALUE`` -> (variable, RDF term).

    NAME is a variable of the query or a unique prefix of one; ``source``/``target`` given an agent type
    (task), by name or by IRI (``hunter1``, ``agt:hunter1``), bind ``?sourceAgent``/``?targetAgent``
    (``?sourceTask``/``?targetTask``). VALUE is a CURIE with a known prefix, a full ``<IRI>``, an agent type
    or task name (its IRI), a ``"quoted"`` string literal, or else a plain literal.

    Raises:
        QueryError: no ``=``, or NAME is no variable of the query and the start of none or of several (the
            message names the near match and lists the query's variables).
    """
    name, separator, value = text.partition("=")
    name = name.strip().lstrip("?$")
    if not separator or not name:
        raise QueryError(f"--bind expects NAME=VALUE, got {text!r}", file=str(query.path))
    term, kind = _term(value.strip(), kb)
    variables = query_variables(query)
    if name in variables:
        return name, term
    candidates = [variable for variable in variables if variable.startswith(name)]
    if len(candidates) > 1 and kind is not None:
        candidates = [variable for variable in candidates if variable == name + kind] or candidates
    if len(candidates) == 1:
        return candidates[0], term
    message = unknown_variable(name, value.strip(), candidates, query)
    raise QueryError(message, file=str(query.path), element=name)


def unknown_variable(name: str, value: str, candidates: list[str], query: LoadedQuery) -> str:
    """The message for ``--bind NAME=...`` when NAME names no single variable: the ambiguity or the near
    match, and the query's variables (those it selects first)."""
    variables = query_variables(query)
    selected = [variable.lstrip("?") for variable in query.variables]
    inner = [variable for variable in variables if variable not in selected]
    listed = "it selects " + (", ".join("?" + variable for variable in selected) or "no variable")
    if inner:
        listed += "; its other variables: " + ", ".join("?" + variable for variable in inner)
    if candidates:
        choices = " or ".join("?" + variable for variable in candidates)
        return (
            f"--bind {name}: the query has no variable ?{name}, and {choices} all start with it: name one in "
            f"full (--bind {candidates[0]}={value}); {listed}"
        )
    near = near_variable(name, variables)
    guess = f" (did you mean ?{near}: --bind {near}={value}?)" if near else ""
    return f"--bind {name}: the query has no variable ?{name} and none starts with it{guess}; {listed}"


def near_variable(name: str, variables: Sequence[str]) -> str | None:
    """The variable ``name`` most likely means: a close spelling of the variable or of its start (``sorce``
    -> ``sourceAgent``), case ignored; None if none is close.

    >>> near_variable("sorce", ["sourceAgent", "targetAgent"]), near_variable("TargetAgent", ["targetAgent"])
    ('sourceAgent', 'targetAgent')
    >>> near_variable("xyz", ["sourceAgent"]) is None
    True
    """
    lowered = name.lower()
    scored = []
    for variable in variables:
        whole = difflib.SequenceMatcher(None, lowered, variable.lower()).ratio()
        start = difflib.SequenceMatcher(None, lowered, variable.lower()[: len(name) + 1]).ratio()
        scored.append((max(whole, start), variable))
    best = max(scored, default=(0.0, None))
    return best[1] if best[0] >= 0.75 else None


def _term(value: str, kb: KnowledgeBase) -> tuple[Node, str | None]:
    """The RDF term for a --bind value and, for an agent/task name, ``"Agent"``/``"Task"``.

    Raises:
        QueryError: ``<...>`` holds no valid IRI.
    """
    if value.startswith("<") and value.endswith(">"):
        if not is_iri(value[1:-1]):
            raise QueryError(
                f"{value} is not an absolute IRI (write <https://...>, or a CURIE like agt:prey)"
            )
        return URIRef(value[1:-1]), _kind_of(value[1:-1], kb)
    if len(value) >= 2 and value[0] == value[-1] == '"':
        return Literal(value[1:-1]), None
    prefix, colon, rest = value.partition(":")
    prefixes = prefix_map()
    if colon and prefix in prefixes and not rest.startswith("//"):
        return URIRef(prefixes[prefix] + rest), _kind_of(prefixes[prefix] + rest, kb)
    if value in kb.agent_types:
        return URIRef(kb.agent_types[value].iri), "Agent"
    if value in kb.tasks:
        return URIRef(kb.tasks[value].iri), "Task"
    return literal_for(value), None


def _kind_of(iri: str, kb: KnowledgeBase) -> str | None:
    """``"Agent"`` for an agent type's IRI, ``"Task"`` for a task's, else None (``source=agt:hunter1``
    binds ``?sourceAgent`` as ``source=hunter1`` does)."""
    if any(agent.iri == iri for agent in kb.agent_types.values()):
        return "Agent"
    if any(task.iri == iri for task in kb.tasks.values()):
        return "Task"
    return None


def show_term(term: Node | None) -> str:
    """A term for a table: CURIE for a known namespace, the lexical form of a literal."""
    if isinstance(term, URIRef):
        for prefix, namespace in prefix_map().items():
            if str(term).startswith(namespace):
                return f"{prefix}:{str(term)[len(namespace) :]}"
        return f"<{term}>"
    if isinstance(term, BNode):
        return f"_:{term}"
    return str(term)
