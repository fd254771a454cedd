"""Read the agent types and tasks (:mod:`kcf.model` dataclasses) out of a closed ontology graph.

Everything goes through the queries in ``queries/`` (``agent_types``, ``agent_actions``, ``task_slots``,
``element_classes``). The rules of meaning (an action typed against its displacement, a slot against its kind,
an undeclared type) are graph patterns in ``queries/checks/`` (:mod:`kcf.semantic.rules`). The readers check
what the simulator needs and raise an :class:`~kcf.errors.OntologyError` naming the element and the file it is
described in: a missing or non-integer value, two values for a single-valued property, action or slot indices
that are not 0..n-1, an unknown sight metric or slot kind, a task whose slots do not match its hunter and prey
counts.

>>> from kcf.semantic.oitm import load_knowledge_base
>>> base = load_knowledge_base()  # the shipped folder, closed under owlrl: its files, graph and hierarchies
>>> agents = read_agent_types(base.ontologies, base.graph, base.action_hierarchy)
>>> [(action.name, action.dx, action.dy) for action in agents["hunter3"].actions][:2]
[('hunter3_long_front', 0, 2), ('hunter3_long_right', 2, 0)]
"""

from __future__ import annotations

from typing import Any

from rdflib import Graph, Literal, URIRef

from kcf.errors import OntologyError
from kcf.model import ActionSpec, AgentType, StateSlot, TaskSpec, numbering_problem, slot_layout_problem
from kcf.semantic.answers import QueryAnswers, select_rows
from kcf.semantic.hierarchy import ClassHierarchy, local_name
from kcf.semantic.ontology import OntologySet
from kcf.vocabulary import SIGHT_METRICS, SLOT_KINDS


def _where(ontologies: OntologySet, iri: str) -> str | None:
    """The file describing ``iri``, as a string for an error message (None if no file describes it)."""
    path = ontologies.source_of(iri)
    return str(path) if path else None


def _value(row: dict, key: str, kind: type, ontologies: OntologySet, element: str, what: str) -> Any:
    """``row[key]`` converted to ``kind``; an OntologyError naming the element, its file and the property."""
    term = row.get(key)
    if term is None:
        raise OntologyError(f"missing {what}", file=_where(ontologies, element), element=local_name(element))
    value = term.toPython() if isinstance(term, Literal) else str(term)
    if kind is int and (isinstance(value, bool) or not isinstance(value, int)):
        try:
            value = int(str(term))
        except ValueError:
            raise OntologyError(
                f"{what} must be an integer, not {str(term)!r}",
                file=_where(ontologies, element),
                element=local_name(element),
            ) from None
    return kind(value)


def _first_per(
    results: list[dict], keys: tuple[str, ...], ontologies: OntologySet, single: tuple[str, ...]
) -> dict[tuple[str, ...], dict]:
    """The first solution per value of ``keys`` (labels in several languages give several rows).

    Raises:
        OntologyError: a ``single``-valued property (``kcf:dx``, ``kcf:agentName``...) has two values.
    """
    groups: dict[tuple[str, ...], list[dict]] = {}
    for row in results:
        groups.setdefault(tuple(str(row[key]) for key in keys), []).append(row)
    for group_key, group in groups.items():
        for column in single:
            values = sorted({str(row[column]) for row in group if row.get(column) is not None})
            if len(values) > 1:
                element = group_key[-1]
                raise OntologyError(
                    f"kcf:{column} must have one value, found {values}",
                    file=_where(ontologies, element),
                    element=local_name(element),
                )
    return {group_key: group[0] for group_key, group in groups.items()}


def element_classes(graph: Graph | QueryAnswers, hierarchy: ClassHierarchy) -> dict[str, tuple[str, ...]]:
    """IRI of each action/slot -> the classes below the hierarchy's top typing it, most specific first."""
    found: dict[str, set[str]] = {}
    for row in select_rows(graph, "element_classes", {"top": URIRef(hierarchy.top)}):
        if hierarchy.level(str(row["class"])) is not None:
            found.setdefault(str(row["element"]), set()).add(str(row["class"]))
    return {
        element: tuple(sorted(classes, key=lambda c: (-(hierarchy.level(c) or 0), c)))
        for element, classes in found.items()
    }


def read_agent_types(
    ontologies: OntologySet, graph: Graph | QueryAnswers, hierarchy: ClassHierarchy
) -> dict[str, AgentType]:
    """The agent types of the closed ``graph``, keyed by ``kcf:agentName``, validated for the simulator.

    Raises:
        OntologyError: a missing name/role/sight/action value, an unknown sight metric, duplicate names, or
            action indices that are not exactly 0..n-1 — naming the element and its file.
    """
    actions_by_agent = _read_actions(ontologies, graph, hierarchy)
    agent_types: dict[str, AgentType] = {}
    single = ("agentName", "sightMetric", "sightRadius")
    for (iri,), row in _first_per(select_rows(graph, "agent_types"), ("agent",), ontologies, single).items():
        agent = _agent_type(ontologies, iri, row, actions_by_agent.get(iri, []))
        if agent.name in agent_types:
            raise OntologyError(
                f"kcf:agentName {agent.name!r} is used by two agent types ({agent_types[agent.name].iri})",
                file=_where(ontologies, iri),
                element=local_name(iri),
            )
        agent_types[agent.name] = agent
    return agent_types


def _read_actions(
    ontologies: OntologySet, graph: Graph | QueryAnswers, hierarchy: ClassHierarchy
) -> dict[str, list[ActionSpec]]:
    """Agent type IRI -> its actions (``queries/agent_actions.rq``), unsorted."""
    classes = element_classes(graph, hierarchy)
    actions_by_agent: dict[str, list[ActionSpec]] = {}
    found = select_rows(graph, "agent_actions")
    for (agent, iri), row in _first_per(
        found, ("agent", "action"), ontologies, ("actionIndex", "dx", "dy")
    ).items():
        actions_by_agent.setdefault(agent, []).append(
            ActionSpec(
                iri=iri,
                name=local_name(iri),
                label=str(row["label"] or local_name(iri)),
                index=_value(row, "actionIndex", int, ontologies, iri, "kcf:actionIndex"),
                dx=_value(row, "dx", int, ontologies, iri, "kcf:dx"),
                dy=_value(row, "dy", int, ontologies, iri, "kcf:dy"),
                classes=classes.get(iri, ()),
            )
        )
    return actions_by_agent


def _agent_type(ontologies: OntologySet, iri: str, row: dict, actions: list[ActionSpec]) -> AgentType:
    """One agent type from its ``agent_types.rq`` row and its actions, checked for the simulator."""
    where = {"file": _where(ontologies, iri), "element": local_name(iri)}
    name = _value(row, "agentName", str, ontologies, iri, "kcf:agentName")
    roles = [role for role in (row["hunterRole"], row["preyRole"]) if role is not None]
    if len(roles) != 1:
        raise OntologyError("must be typed kcf:HunterType or kcf:PreyType (exactly one)", **where)  # type: ignore[arg-type]
    metric = _value(row, "sightMetric", str, ontologies, iri, "kcf:sightMetric")
    if metric not in SIGHT_METRICS:
        raise OntologyError(
            f"unknown kcf:sightMetric {metric!r}; use one of {', '.join(SIGHT_METRICS)}",
            **where,  # type: ignore[arg-type]
        )
    radius = _value(row, "sightRadius", int, ontologies, iri, "kcf:sightRadius")
    if radius < 0:
        raise OntologyError(f"kcf:sightRadius must be >= 0, not {radius}", **where)  # type: ignore[arg-type]
    ordered = tuple(sorted(actions, key=lambda action: action.index))
    numbers = {action.name: action.index for action in ordered}
    _check_indices(ontologies, iri, numbers, "actions", "kcf:hasAction", "kcf:actionIndex")
    return AgentType(
        iri=iri,
        name=name,
        label=str(row["label"] or name),
        role=str(roles[0]),  # type: ignore[arg-type]  # checked against the two role classes above
        actions=ordered,
        sight_metric=metric,  # type: ignore[arg-type]  # checked against SIGHT_METRICS above
        sight_radius=radius,
    )


def _check_indices(
    ontologies: OntologySet, iri: str, numbers: dict[str, int], items: str, link: str, index: str
) -> None:
    """``numbers`` (name -> index) of the ``items`` linked by ``link`` must be exactly 0..n-1
    (:func:`kcf.model.numbering_problem`), and not empty."""
    where = {"file": _where(ontologies, iri), "element": local_name(iri)}
    if not numbers:
        raise OntologyError(f"has no {items} ({link})", **where)  # type: ignore[arg-type]
    problem = numbering_problem(numbers)
    if problem:
        raise OntologyError(
            f"{index} of its {items} must be 0..{len(numbers) - 1} without duplicates or gaps: {problem} "
            f"(found {sorted(numbers.values())})",
            **where,  # type: ignore[arg-type]
        )


def read_tasks(
    ontologies: OntologySet, graph: Graph | QueryAnswers, hierarchy: ClassHierarchy
) -> dict[str, TaskSpec]:
    """The tasks of the closed ``graph``, keyed by ``kcf:taskName``, validated for the simulator.

    Raises:
        OntologyError: a missing value, an unknown slot kind, slot indices that are not 0..n-1 with self at 0,
            or slots that do not match the task's hunter and prey counts — naming the element and its file.
    """
    classes = element_classes(graph, hierarchy)
    results = select_rows(graph, "task_slots")
    tasks: dict[str, TaskSpec] = {}
    task_rows = _first_per(results, ("task",), ontologies, ("taskName", "hunterCount", "preyCount"))
    slot_rows = _first_per(
        [row for row in results if row["slot"] is not None],
        ("task", "slot"),
        ontologies,
        ("slotIndex", "slotKind", "slotOrdinal"),
    )
    for (iri,), row in task_rows.items():
        name = _value(row, "taskName", str, ontologies, iri, "kcf:taskName")
        slots = [
            _slot(ontologies, slot_iri, slot_row, classes.get(slot_iri, ()))
            for (task, slot_iri), slot_row in slot_rows.items()
            if task == iri
        ]
        if name in tasks:
            raise OntologyError(
                f"kcf:taskName {name!r} is used by two tasks ({tasks[name].iri})",
                file=_where(ontologies, iri),
                element=local_name(iri),
            )
        task = TaskSpec(
            iri=iri,
            name=name,
            label=str(row["label"] or name),
            n_hunters=_value(row, "hunterCount", int, ontologies, iri, "kcf:hunterCount"),
            n_prey=_value(row, "preyCount", int, ontologies, iri, "kcf:preyCount"),
            slots=tuple(sorted(slots, key=lambda slot: slot.index)),
        )
        _check_slots(ontologies, task)
        tasks[name] = task
    return tasks


def _slot(ontologies: OntologySet, iri: str, row: dict, classes: tuple[str, ...]) -> StateSlot:
    """One state slot from its ``task_slots.rq`` row; OntologyError on a missing value or an unknown kind."""
    kind = _value(row, "slotKind", str, ontologies, iri, "kcf:slotKind")
    if kind not in SLOT_KINDS:
        raise OntologyError(
            f"unknown kcf:slotKind {kind!r}; use one of {', '.join(SLOT_KINDS)}",
            file=_where(ontologies, iri),
            element=local_name(iri),
        )
    return StateSlot(
        iri=iri,
        name=local_name(iri),
        label=str(row["slotLabel"] or local_name(iri)),
        index=_value(row, "slotIndex", int, ontologies, iri, "kcf:slotIndex"),
        kind=kind,  # type: ignore[arg-type]  # checked against SLOT_KINDS above
        ordinal=_value(row, "slotOrdinal", int, ontologies, iri, "kcf:slotOrdinal"),
        classes=classes,
    )


def _check_slots(ontologies: OntologySet, task: TaskSpec) -> None:
    """Slots 0..n-1, self at 0, then n_hunters - 1 hunter slots and n_prey prey slots with ordinals 0..k-1."""
    numbers = {slot.name: slot.index for slot in task.slots}
    _check_indices(ontologies, task.iri, numbers, "slots", "kcf:hasSlot", "kcf:slotIndex")
    layout = [(slot.kind, slot.ordinal) for slot in task.slots]
    problem = slot_layout_problem(layout, task.n_hunters, task.n_prey)
    if problem:
        raise OntologyError(
            f"{problem} (kcf:slotKind, kcf:slotOrdinal; kcf:hunterCount, kcf:preyCount)",
            file=_where(ontologies, task.iri),
            element=local_name(task.iri),
        )
