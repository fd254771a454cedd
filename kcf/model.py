"""Plain data read from the ontologies: agent types, their actions, tasks and their state slots, and the
resolved inter-task :class:`Mapping`.

This module is the contract between the semantic layer (``kcf.semantic.ontology``, ``kcf.semantic.oitm``) and
the numeric layer (``kcf.sim.game``, ``kcf.sim.kernel``, ``kcf.experiment.plan``): nothing from rdflib crosses
it, only these frozen dataclasses and numpy arrays.

Coordinates: ``x`` is the column (0 = left, grows "right"), ``y`` the row (0 = bottom, grows "front").
A cell is encoded as ``x * grid_size + y``; "not seen" is encoded as ``grid_size ** 2``.

>>> right = ActionSpec(iri="urn:x#h1_right", name="h1_right", label="move right", index=2, dx=1, dy=0)
>>> right.path_steps
1
>>> ActionSpec(iri="urn:x#h3_long_front", name="h3_long_front", label="", index=0, dx=0, dy=2).unit_step
(0, 1)
"""

from __future__ import annotations

from collections.abc import Mapping as MappingType
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from math import gcd
from typing import TYPE_CHECKING, Protocol

from kcf.vocabulary import Role, SightMetric, SlotKind

if TYPE_CHECKING:  # numpy is imported where an array is made: reading agent types needs none
    import numpy as np
    from numpy.typing import NDArray

__all__ = ["ActionSpec", "AgentCatalog", "AgentType", "Mapping", "Match", "Role", "SightMetric", "SlotKind",
           "StateSlot", "TaskSpec"]


@dataclass(frozen=True)
class ActionSpec:
    """One concrete action (an OWL individual) of an agent type.

    Attributes:
        iri: the individual's IRI.
        name: its local name, e.g. ``hunter3_long_right``.
        label: its ``rdfs:label``.
        index: position in the agent's action space (``kcf:actionIndex``); Q-table column.
        dx: grid displacement along x (right positive).
        dy: grid displacement along y (front positive).
        classes: IRIs of the abstract action classes that type it (asserted and inferred), most specific
            first.
    """

    iri: str
    name: str
    label: str
    index: int
    dx: int
    dy: int
    classes: tuple[str, ...] = ()

    @cached_property  # read at every move of the readable game: worked out once an action
    def path_steps(self) -> int:
        """Number of unit cells the move passes through when it is a straight line (1 for a 1-cell move).

        A move whose displacement is not a multiple of a unit step (a knight's move) is a jump: 1 step.
        """
        g = gcd(abs(self.dx), abs(self.dy))
        if g == 0:
            return 0
        ux, uy = self.dx // g, self.dy // g
        return g if max(abs(ux), abs(uy)) == 1 else 1

    @cached_property
    def unit_step(self) -> tuple[int, int]:
        """The displacement of one step of :attr:`path_steps` (the whole move for a jump)."""
        steps = self.path_steps
        if steps == 0:
            return (0, 0)
        return (self.dx // steps, self.dy // steps)


@dataclass(frozen=True)
class AgentType:
    """An agent type (hunter 1, hunter 2, ..., prey) with its action space and sight, as in the ontology.

    Attributes:
        iri: the agent type individual's IRI.
        name: short name used in YAML and on the command line, e.g. ``hunter1`` (``kcf:agentName``).
        label: ``rdfs:label``.
        role: ``hunter`` (learns) or ``prey`` (fixed policy).
        actions: the action space, ordered by :attr:`ActionSpec.index` (0..n-1, no gaps).
        sight_metric: shape of the sight range (Fig. 6).
        sight_radius: a cell at distance <= radius (in ``sight_metric``) from the agent is seen.
    """

    iri: str
    name: str
    label: str
    role: Role
    actions: tuple[ActionSpec, ...]
    sight_metric: SightMetric
    sight_radius: int

    @property
    def n_actions(self) -> int:
        return len(self.actions)

    def displacements(self) -> NDArray[np.int64]:
        """``(n_actions, 2)`` array of ``(dx, dy)`` in action-index order."""
        import numpy as np

        return np.array([(a.dx, a.dy) for a in self.actions], dtype=np.int64).reshape(-1, 2)

    def action(self, name: str) -> ActionSpec:
        """The action with that local name (or label); raises KeyError listing the known ones."""
        for a in self.actions:
            if a.name == name or a.label == name:
                return a
        raise KeyError(f"{self.name} has no action {name!r}; known: {[a.name for a in self.actions]}")


@dataclass(frozen=True)
class StateSlot:
    """One observed state variable of a task (eq. 9/10): the (x, y) coordinates of one agent.

    Attributes:
        iri: the slot individual's IRI.
        name: local name, e.g. ``s3v1_second_hunter``.
        label: ``rdfs:label``.
        index: position in the observation (``kcf:slotIndex``), 0 = self.
        kind: what it observes: ``self``, another ``hunter`` or a ``prey``.
        ordinal: among slots of the same kind, 0-based (second hunter = 0, third hunter = 1).
        classes: IRIs of the state classes that type it, most specific first.
    """

    iri: str
    name: str
    label: str
    index: int
    kind: SlotKind
    ordinal: int
    classes: tuple[str, ...] = ()


@dataclass(frozen=True)
class TaskSpec:
    """A task (``2v1``, ``3v1``...) and the observation of a hunter in it, as in the state ontology.

    Attributes:
        iri: the task individual's IRI.
        name: short name (``kcf:taskName``), e.g. ``2v1``.
        label: ``rdfs:label``.
        n_hunters: number of hunters.
        n_prey: number of prey.
        slots: a hunter's observation slots ordered by index: self, other hunters, prey.
    """

    iri: str
    name: str
    label: str
    n_hunters: int
    n_prey: int
    slots: tuple[StateSlot, ...]

    def n_states(self, grid_size: int) -> int:
        """Number of distinct observations: self is always seen (N² values), every other slot has N²+1."""
        cells = grid_size * grid_size
        return cells * (cells + 1) ** (len(self.slots) - 1)


def numbering_problem(numbers: MappingType[str, int]) -> str | None:
    """Why the indexes of ``numbers`` (element name -> index) are not 0..n-1, each once; None when they are.

    The one rule for action indexes (Q-table columns), slot indexes and slot ordinals: the readers, ``kcf
    validate`` and the game rules call it.

    >>> numbering_problem({"front": 0, "back": 1}) is None
    True
    >>> numbering_problem({"front": 0, "back": 2, "right": 2})
    'index 2 used by back, right; missing index 1'
    """
    by_index: dict[int, list[str]] = {}
    for name, index in numbers.items():
        by_index.setdefault(index, []).append(name)
    expected = range(len(numbers))
    parts = [
        f"index {index} used by {', '.join(sorted(names))}"
        for index, names in sorted(by_index.items())
        if len(names) > 1
    ]
    missing = [str(index) for index in expected if index not in by_index]
    if missing:
        parts.append(f"missing index {', '.join(missing)}")
    return "; ".join(parts) or None


def slot_layout_problem(slots: Sequence[tuple[str, int]], n_hunters: int, n_prey: int) -> str | None:
    """Why a task's slots, ``(kind, ordinal)`` in index order, are not what a hunter observes: itself first,
    then ``n_hunters - 1`` hunter slots and ``n_prey`` prey slots, each kind's ordinals 0..k-1; None when
    they are. The one rule the readers, ``kcf validate`` and the game rules call.

    >>> slot_layout_problem([("self", 0), ("hunter", 0), ("prey", 0)], 2, 1) is None
    True
    >>> slot_layout_problem([("self", 0), ("prey", 0)], 3, 1)
    'expects 2 hunter slot(s) with ordinals 0..1 (3 hunters, 1 prey), found ordinals []'
    """
    expected = {"self": 1, "hunter": n_hunters - 1, "prey": n_prey}
    for kind, count in expected.items():
        ordinals = sorted(ordinal for slot_kind, ordinal in slots if slot_kind == kind)
        if ordinals != list(range(count)):
            return (
                f"expects {count} {kind} slot(s) with ordinals 0..{count - 1} ({n_hunters} hunters, "
                f"{n_prey} prey), found ordinals {ordinals}"
            )
    if slots and slots[0][0] != "self":
        return "slot 0 must be the self location (kind 'self')"
    return None


@dataclass(frozen=True)
class Match:
    """One row of a mapping table: a target element and the source element(s) it maps to.

    Attributes:
        target: local name of the target action or slot.
        sources: local names of the matched source elements (empty: no common class below owl:Thing).
        meet_classes: the most specific class(es) where they met (local names).
        level: depth of the meeting class in the hierarchy (1 = the top class), None when unmatched.
        weights: the weight of each source in ``sources`` (uniform by default; they sum to 1).
    """

    target: str
    sources: tuple[str, ...]
    meet_classes: tuple[str, ...]
    level: int | None
    weights: tuple[float, ...] = ()


@dataclass(frozen=True)
class Mapping:
    """A resolved inter-task mapping χ_S, χ_A (eq. 6-8) from a source agent/task to a target agent/task.

    The explanation (``action_matches``, ``slot_matches``) is for people; the compiled arrays are what the
    simulator uses, directly:

    - ``action_sources[a, k]``: k-th source action index for target action ``a``, ``-1`` padding;
      ``action_weights[a, k]`` its weight (0 for padding). A row of only ``-1`` means "no transfer for a":
      the learner uses ``Q_j = Q_t`` for that action.
    - ``state_combos[c, j]``: for the c-th way of building a source observation from a target observation, the
      target slot index whose value fills source slot ``j``, or ``-1`` for "not seen";
      ``state_weights[c]`` its weight. Several combos arise when several target slots map to one source slot
      (a 3-vs-1 target with two other hunters onto a 2-vs-1 source with one).

    The aggregation rule (mean with these weights, or max) is applied by the learner.
    """

    source_agent: str
    target_agent: str
    source_task: str
    target_task: str
    action_matches: tuple[Match, ...]
    slot_matches: tuple[Match, ...]
    action_sources: NDArray[np.int32]
    action_weights: NDArray[np.float64]
    state_combos: NDArray[np.int32]
    state_weights: NDArray[np.float64]
    warnings: tuple[str, ...] = field(default=())

    @property
    def n_target_actions(self) -> int:
        return int(self.action_sources.shape[0])

    @property
    def n_source_slots(self) -> int:
        return int(self.state_combos.shape[1])


class AgentCatalog(Protocol):
    """Agent types and tasks looked up by name, as a :class:`kcf.semantic.KnowledgeBase` does.

    Lets :mod:`kcf.sim` take a knowledge base without importing the semantic layer.
    """

    def agent(self, name: str) -> AgentType: ...

    def task(self, name: str) -> TaskSpec: ...
