"""Why a mapping is what it is: the classes, the axiom chains and the meeting class of one target element.

:func:`explain_action` and :func:`explain_slot` take the mapping that :meth:`KnowledgeBase.resolve` gives (so
the explanation never disagrees with ``kcf resolve``) and add, for the target element and for every candidate
source element, its classes, asserted or inferred, each with the chain of asserted axioms that places it there
(an ``rdf:type``, ``rdfs:subClassOf`` steps, an ``owl:equivalentClass`` intersection definition: a diagonal
move is a frontward and a rightward move); the meeting classes, the most specific classes the target shares
with a source; and the target's more specific classes that no source has, which is why the meeting is not
lower.

>>> kb = load_knowledge_base()
>>> why = explain_action(kb, "hunter1", "hunter3", "lower_right")
>>> why.meet_classes, why.sources, [reason.name for reason in why.unshared]
(('MoveBack', 'MoveRight'), ('hunter1_back', 'hunter1_right'), ['MoveBackRight'])
"""

from __future__ import annotations

import difflib
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any

from kcf.errors import MappingError, UnknownNameError
from kcf.model import AgentType
from kcf.semantic.hierarchy import ClassHierarchy, local_name

if TYPE_CHECKING:
    from rdflib import Graph

    from kcf.model import Match, TaskSpec
    from kcf.semantic.oitm import KnowledgeBase


@dataclass(frozen=True)
class ClassReason:
    """One class of an element and why the element has it.

    Attributes:
        name: the class's local name.
        level: its level (the top class = 1).
        asserted: the element is typed with it in the ontology files.
        chain: the axioms, from an asserted type up to this class (empty for an asserted type).
    """

    name: str
    level: int
    asserted: bool
    chain: tuple[str, ...]


@dataclass(frozen=True)
class ElementReasons:
    """An action or slot and all its classes (most specific first)."""

    name: str
    classes: tuple[ClassReason, ...]


@dataclass(frozen=True)
class Candidate:
    """A source element and what it shares with the target.

    Attributes:
        element: the source element and its classes.
        best_common: its most specific classes in common with the target (the instance for self-transfer).
        level: their level (None: nothing in common below the top).
        chosen: it is one of the mapping's sources.
    """

    element: ElementReasons
    best_common: tuple[str, ...]
    level: int | None
    chosen: bool


@dataclass(frozen=True)
class Explanation:
    """Why one target element maps to its sources (see the module docstring).

    Attributes:
        kind: ``action`` or ``slot``.
        source, target: the agent types (actions) or tasks (slots).
        target_element: the target element and its classes.
        sources: the mapping's source elements.
        meet_classes: the meeting classes (the target element's own name for self-transfer).
        level: the meeting level.
        candidates: every source element, chosen or not.
        unshared: the target's classes more specific than the meeting that no source element has.
    """

    kind: str
    source: str
    target: str
    target_element: ElementReasons
    sources: tuple[str, ...]
    meet_classes: tuple[str, ...]
    level: int | None
    candidates: tuple[Candidate, ...]
    unshared: tuple[ClassReason, ...]

    def as_dict(self) -> dict:
        """The explanation as plain data (``--format json``)."""
        return asdict(self)


def explain_action(kb: KnowledgeBase, source: str, target: str, action: str) -> Explanation:
    """Explain χ_A for one action of ``target`` (``long_right`` or ``hunter3_long_right``).

    Raises:
        UnknownNameError: an unknown agent type.
        MappingError: the target has no such action (the message names the near ones).
    """
    source_type, target_type = (_named(kb.agent, kb.agent_types, name) for name in (source, target))
    mapping = kb.resolve(source_type.name, target_type.name)
    return _explain(kb, source_type, target_type, action, mapping.action_matches, kb.action_hierarchy)


def explain_slot(kb: KnowledgeBase, source_task: str, target_task: str, slot: str) -> Explanation:
    """Explain χ_S for one state slot of ``target_task`` (``third_hunter`` or ``s3v1_third_hunter``).

    Raises:
        UnknownNameError: an unknown task.
        MappingError: the task has no such slot (the message names the near ones).
    """
    source_spec, target_spec = (_named(kb.task, kb.tasks, name) for name in (source_task, target_task))
    any_agent = next(iter(kb.agent_types))  # the slot mapping does not depend on the agent types
    mapping = kb.resolve(any_agent, any_agent, source_spec.name, target_spec.name)
    return _explain(kb, source_spec, target_spec, slot, mapping.slot_matches, kb.state_hierarchy)


Element = tuple[str, str, tuple[str, ...]]  # iri, name, classes (most specific first)


def _named(lookup: Callable[[str], Any], known: dict[str, Any], name: str) -> Any:
    """``kb.agent(name)`` or ``kb.task(name)``; else a one-line UnknownNameError naming the near ones."""
    try:
        return lookup(name)
    except UnknownNameError as err:
        near = difflib.get_close_matches(name, list(known), n=3, cutoff=0.5)
        if near:
            err.message += f"; did you mean {' or '.join(near)}?"
        err.hint = None
        raise


def _find(elements: Sequence[Element], name: str, owner: str, kind: str) -> Element:
    """The element called ``name`` or ``OWNER_name``; a MappingError naming the near ones otherwise."""
    for element in elements:
        if element[1] in (name, f"{owner}_{name}", f"s{owner}_{name}"):
            return element
    names = [element[1] for element in elements]
    near = difflib.get_close_matches(name, names, n=3, cutoff=0.5) or difflib.get_close_matches(
        name, [item.split("_", 1)[-1] for item in names], n=3, cutoff=0.5
    )
    hint = f"; did you mean {' or '.join(near)}?" if near else f"; its {kind}s are {', '.join(names)}"
    raise MappingError(f"{owner} has no {kind} {name!r}{hint}", element=name)


def _explain(
    kb: KnowledgeBase,
    source: AgentType | TaskSpec,
    target: AgentType | TaskSpec,
    wanted: str,
    matches: Sequence[Match],
    hierarchy: ClassHierarchy,
) -> Explanation:
    """Build the explanation of the target's element ``wanted`` from its match in the resolved mapping."""
    kind = "action" if isinstance(target, AgentType) else "slot"

    def members(owner: AgentType | TaskSpec) -> list[Element]:
        items = owner.actions if isinstance(owner, AgentType) else owner.slots
        return [(item.iri, item.name, item.classes) for item in items]

    element, candidates = _find(members(target), wanted, target.name, kind), members(source)
    match = next(item for item in matches if item.target == element[1])
    reasons = _Reasons(kb.ontologies.merged, hierarchy)
    target_reasons = reasons.of(element)
    self_transfer = element[1] in match.meet_classes
    found = []
    for candidate in candidates:
        if self_transfer and candidate[0] == element[0]:
            best, level = (element[1],), match.level
        else:
            common = set(element[2]) & set(candidate[2])
            level = max((hierarchy.level(c) or 0 for c in common), default=None) or None
            best = tuple(sorted(local_name(c) for c in common if hierarchy.level(c) == level))
        found.append(Candidate(reasons.of(candidate), best, level, candidate[1] in match.sources))
    shared = {c for candidate in candidates for c in candidate[2]}
    unshared = tuple(
        reason
        for iri, reason in zip(element[2], target_reasons.classes, strict=True)
        if not self_transfer and iri not in shared and reason.level > (match.level or 0)
    )
    return Explanation(
        kind=kind,
        source=source.name,
        target=target.name,
        target_element=target_reasons,
        sources=match.sources,
        meet_classes=match.meet_classes,
        level=match.level,
        candidates=tuple(found),
        unshared=unshared,
    )


class _Reasons:
    """The asserted axioms of the ontology files that place an element in each of its classes."""

    def __init__(self, asserted: Graph, hierarchy: ClassHierarchy) -> None:
        from rdflib import RDF, RDFS, URIRef
        from rdflib.collection import Collection
        from rdflib.namespace import OWL

        self.graph, self.hierarchy = asserted, hierarchy
        self.supers: dict[str, list[tuple[str, str]]] = {}  # class -> (superclass, the axiom)
        self.definitions: dict[str, tuple[str, ...]] = {}  # class -> the members of its intersection
        for sub, sup in asserted.subject_objects(RDFS.subClassOf):
            if isinstance(sub, URIRef) and isinstance(sup, URIRef):
                self._add(str(sub), str(sup), f"{local_name(sub)} ⊑ {local_name(sup)} (subClassOf)")
        for defined, other in asserted.subject_objects(OWL.equivalentClass):
            if not isinstance(defined, URIRef):
                continue
            if isinstance(other, URIRef):
                for one, two in ((defined, other), (other, defined)):
                    self._add(str(one), str(two), f"{local_name(one)} ≡ {local_name(two)} (equivalentClass)")
            for members in asserted.objects(other, OWL.intersectionOf):
                named = tuple(str(m) for m in Collection(asserted, members) if isinstance(m, URIRef))
                self.definitions[str(defined)] = named
                shown = " ⊓ ".join(local_name(m) for m in named)
                for member in named:
                    axiom = f"{local_name(defined)} ≡ {shown} (definition), so {local_name(defined)} ⊑ "
                    axiom += local_name(member)
                    self._add(str(defined), member, axiom)
        self.type_predicate = RDF.type

    def _add(self, sub: str, sup: str, axiom: str) -> None:
        self.supers.setdefault(sub, []).append((sup, axiom))

    def of(self, element: Element) -> ElementReasons:
        """The element's classes, each with its chain of axioms."""
        from rdflib import URIRef

        iri, name, classes = element
        typed = {str(c) for c in self.graph.objects(URIRef(iri), self.type_predicate)}
        derived = self._derive(name, typed, set(classes))
        return ElementReasons(
            name=name,
            classes=tuple(
                ClassReason(
                    name=local_name(c),
                    level=self.hierarchy.level(c) or 0,
                    asserted=c in typed,
                    chain=derived.get(
                        c,
                        (
                            f"inferred by the reasoner from axioms outside this chain: {name} a "
                            f"{local_name(c)}",
                        ),
                    ),
                )
                for c in classes
            ),
        )

    def _derive(self, name: str, typed: set[str], classes: set[str]) -> dict[str, tuple[str, ...]]:
        """Class -> the chain placing the element in it: up the subclass axioms from the asserted types, and
        into a defined class once the element is in every member of its intersection (to a fixed point)."""
        chains: dict[str, tuple[str, ...]] = {c: (f"{name} a {local_name(c)} (asserted)",) for c in typed}
        changed = True
        while changed:
            changed = False
            for known in list(chains):
                for sup, axiom in self.supers.get(known, ()):
                    if sup in classes and sup not in chains:
                        chains[sup], changed = _joined(chains[known], (axiom,)), True
            for defined, members in self.definitions.items():
                if defined in classes and defined not in chains and all(m in chains for m in members):
                    steps = tuple(step for m in members for step in chains[m])
                    shown = " ⊓ ".join(local_name(m) for m in members)
                    chains[defined] = _joined(
                        steps,
                        (
                            f"{local_name(defined)} ≡ {shown} (definition): {name} "
                            f"is in each, so it is a {local_name(defined)}",
                        ),
                    )
                    changed = True
        return chains


def _joined(first: tuple[str, ...], second: tuple[str, ...]) -> tuple[str, ...]:
    """Two chains of steps, each step once, in order."""
    return tuple(dict.fromkeys(first + second))
