"""Domain checks for hierarchical transfer learning, in Python where they need more than a pattern:
complete action sets (KCF-AGENT-ACTIONS), complete task slots (KCF-SLOTS), no subclass cycle (KCF-CYCLE).

The pattern checks (an action without class, without displacement, an element without label) are SPARQL files
in ``queries/checks/`` (see :mod:`kcf.validate.queries`).
"""

from __future__ import annotations

from collections.abc import Iterable

from rdflib import Graph, Literal, Namespace, URIRef
from rdflib.namespace import RDF, RDFS

from kcf import vocabulary
from kcf.model import numbering_problem, slot_layout_problem
from kcf.validate.findings import Finding
from kcf.validate.sources import Locator, display_path
from kcf.vocabulary import SIGHT_METRICS, SLOT_KINDS

KCF = Namespace(vocabulary.KCF)


class Reporter:
    """Builds findings of one check, locating each element."""

    def __init__(self, check: str, locator: Locator) -> None:
        self.check = check
        self.locator = locator
        self.findings: list[Finding] = []

    def error(
        self, node: object, message: str, severity: str = "error", explanation: Iterable[str] = ()
    ) -> None:
        """Record a finding about ``node``, located in its file and line."""
        iri = str(node)
        path, line = self.locator.locate(iri)
        self.findings.append(
            Finding(
                self.check,
                severity,
                message,
                element=self.locator.compact(iri),
                iri=iri,  # type: ignore[arg-type]
                file=display_path(path) if path else None,
                line=line,
                explanation=tuple(explanation),
            )
        )

    def name(self, node: object) -> str:
        """``node`` written compactly (``act:hunter1_front``)."""
        return self.locator.compact(str(node))


def subclasses_of(graph: Graph, top: URIRef) -> set[URIRef]:
    """``top`` and every class below it through asserted rdfs:subClassOf."""
    found = {top}
    stack = [top]
    while stack:
        for child in graph.subjects(RDFS.subClassOf, stack.pop()):
            if isinstance(child, URIRef) and child not in found:
                found.add(child)
                stack.append(child)
    return found


def integers(graph: Graph, node: object, prop: URIRef) -> list[int | None]:
    """The values of ``prop`` on ``node`` as ints (None for a value that is not an integer)."""
    values: list[int | None] = []
    for value in graph.objects(node, prop):  # type: ignore[arg-type]
        python = value.toPython() if isinstance(value, Literal) else None
        values.append(python if isinstance(python, int) and not isinstance(python, bool) else None)
    return values


def single_int(report: Reporter, graph: Graph, node: object, prop: URIRef, what: str) -> int | None:
    """The one integer value of ``prop`` on ``node``; a missing value is reported here, several values or a
    non-integer by the SHACL shapes (KCF-SHACL), so one fault gives one finding."""
    values = integers(graph, node, prop)
    if not values:
        report.error(node, f"{report.name(node)} has no {report.name(prop)} ({what})")
        return None
    if len(values) > 1 or values[0] is None or values[0] < 0:
        return None
    return values[0]


def check_numbering(report: Reporter, owner: object, numbers: dict[object, int], what: str) -> None:
    """``numbers`` (element -> index) must be 0..n-1, each once (:func:`kcf.model.numbering_problem`)."""
    problem = numbering_problem({report.name(element): index for element, index in numbers.items()})
    if problem:
        count = len(numbers) - 1
        report.error(owner, f"{report.name(owner)}: {what} must be numbered 0..{count}, each once: {problem}")


def agent_types(graph: Graph) -> set[URIRef]:
    """Everything that looks like an agent type: typed by kcf:AgentType (or below), or having actions or a
    name, so that an agent type that lost its type is still checked."""
    classes = subclasses_of(graph, KCF.AgentType)
    agents = {s for c in classes for s in graph.subjects(RDF.type, c)}
    agents |= set(graph.subjects(KCF.hasAction, None)) | set(graph.subjects(KCF.agentName, None))
    return {a for a in agents if isinstance(a, URIRef)}


def check_agent_actions(graph: Graph, locator: Locator) -> list[Finding]:
    """KCF-AGENT-ACTIONS: name, role, sight, complete numbered action set per agent type."""
    report = Reporter("KCF-AGENT-ACTIONS", locator)
    names: dict[str, list[str]] = {}
    for agent in sorted(agent_types(graph)):
        agent_names = [str(n) for n in graph.objects(agent, KCF.agentName)]
        if not agent_names:
            report.error(
                agent, f"{report.name(agent)} has no kcf:agentName (its name in YAML and on the CLI)"
            )
        for name in agent_names:
            names.setdefault(name, []).append(report.name(agent))
        if not any(c in (KCF.HunterType, KCF.PreyType) for c in graph.objects(agent, RDF.type)):
            # typed by both is a clash of disjoint classes: the reasoner reports it (KCF-INCONSISTENT)
            report.error(agent, f"{report.name(agent)} is typed by neither kcf:HunterType nor kcf:PreyType")
        if not list(graph.objects(agent, KCF.sightMetric)):
            report.error(agent, f"{report.name(agent)} has no kcf:sightMetric ({', '.join(SIGHT_METRICS)})")
        single_int(report, graph, agent, KCF.sightRadius, "sight radius in cells")
        actions = sorted(graph.objects(agent, KCF.hasAction))
        if not actions:
            report.error(agent, f"{report.name(agent)} has no action (kcf:hasAction)")
            continue
        numbers = {}
        for action in actions:
            index = single_int(report, graph, action, KCF.actionIndex, "its Q-table column")
            if index is not None:
                numbers[action] = index
        if len(numbers) == len(actions):
            check_numbering(report, agent, numbers, "its actions' kcf:actionIndex")
    for name, agents in sorted(names.items()):
        if len(agents) > 1:
            report.findings.append(
                Finding(
                    report.check,
                    "error",
                    f"agent name {name!r} is used by {', '.join(agents)}; names must be unique",
                    element=agents[0],
                )
            )
    return report.findings


def tasks(graph: Graph) -> set[URIRef]:
    """Everything typed kcf:Task or having slots."""
    found = set(graph.subjects(RDF.type, KCF.Task)) | set(graph.subjects(KCF.hasSlot, None))
    return {t for t in found if isinstance(t, URIRef)}


def check_slots(graph: Graph, locator: Locator) -> list[Finding]:
    """KCF-SLOTS: every task observes itself (slot 0), each other hunter and each prey, numbered 0..n-1: the
    readers' rule (:func:`kcf.model.slot_layout_problem`), once every slot has its values."""
    report = Reporter("KCF-SLOTS", locator)
    for task in sorted(tasks(graph)):
        if not list(graph.objects(task, KCF.taskName)):
            report.error(task, f"{report.name(task)} has no kcf:taskName (its name in YAML)")
        hunters = single_int(report, graph, task, KCF.hunterCount, "number of hunters")
        prey = single_int(report, graph, task, KCF.preyCount, "number of prey")
        slots = sorted(graph.objects(task, KCF.hasSlot))
        if not slots:
            report.error(task, f"{report.name(task)} has no state slot (kcf:hasSlot)")
            continue
        indexes, layout = {}, {}
        for slot in slots:
            index = single_int(report, graph, slot, KCF.slotIndex, "its position in the observation")
            ordinal = single_int(report, graph, slot, KCF.slotOrdinal, "its rank among slots of its kind")
            kind = [str(k) for k in graph.objects(slot, KCF.slotKind)]
            if not kind:
                report.error(slot, f"{report.name(slot)} has no kcf:slotKind ({', '.join(SLOT_KINDS)})")
            elif len(kind) == 1 and kind[0] in SLOT_KINDS and ordinal is not None:
                layout[slot] = (kind[0], ordinal)
            if index is not None:
                indexes[slot] = index
        if len(indexes) == len(slots):
            check_numbering(report, task, indexes, "its slots' kcf:slotIndex")
        if len(indexes) == len(layout) == len(slots) and hunters is not None and prey is not None:
            in_order = [layout[slot] for slot in sorted(slots, key=indexes.__getitem__)]
            problem = slot_layout_problem(in_order, hunters, prey)
            if problem:
                where = "(kcf:slotKind, kcf:slotOrdinal; kcf:hunterCount, kcf:preyCount)"
                report.error(task, f"{report.name(task)} {problem} {where}")
    return report.findings


def check_cycles(graph: Graph, locator: Locator) -> list[Finding]:
    """KCF-CYCLE: a finding per class on an rdfs:subClassOf cycle (Tarjan's components)."""
    report = Reporter("KCF-CYCLE", locator)
    edges: dict[URIRef, list[URIRef]] = {}
    for child, parent in graph.subject_objects(RDFS.subClassOf):
        if isinstance(child, URIRef) and isinstance(parent, URIRef):
            edges.setdefault(child, []).append(parent)
    for component in strongly_connected(edges):
        if len(component) == 1 and component[0] not in edges.get(component[0], []):
            continue
        members = sorted(component)
        cycle = (
            " ⊑ ".join(report.name(c) for c in [*members, members[0]])
            if len(members) > 1
            else f"{report.name(members[0])} ⊑ {report.name(members[0])}"
        )
        for cls in members:
            report.error(cls, f"{report.name(cls)} is on a subclass cycle: {cycle}", explanation=(cycle,))
    return report.findings


def strongly_connected(edges: dict[URIRef, list[URIRef]]) -> list[list[URIRef]]:
    """Tarjan's algorithm, iterative (no recursion limit on deep hierarchies)."""
    index: dict[URIRef, int] = {}
    low: dict[URIRef, int] = {}
    on_stack: set[URIRef] = set()
    stack: list[URIRef] = []
    components: list[list[URIRef]] = []
    for root in sorted(edges):
        if root in index:
            continue
        work = [(root, 0)]
        while work:
            node, child_position = work.pop()
            if child_position == 0:
                index[node] = low[node] = len(index)
                stack.append(node)
                on_stack.add(node)
            children = edges.get(node, [])
            if child_position < len(children):
                work.append((node, child_position + 1))
                child = children[child_position]
                if child not in index:
                    work.append((child, 0))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            if low[node] == index[node]:
                component = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.append(member)
                    if member == node:
                        break
                components.append(component)
            if work:
                parent = work[-1][0]
                low[parent] = min(low[parent], low[node])
    return components
