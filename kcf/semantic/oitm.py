"""Ontology-based inter-task mapping (OITM): resolve χ_A and χ_S between agent types and tasks.

:func:`load_knowledge_base` loads the ontologies (offline, through the catalog), closes them under a reasoner,
and reads the agent types and tasks through the queries in ``queries/``. :meth:`KnowledgeBase.resolve` runs
``action_mapping.rq`` and ``state_mapping.rq`` for a (source, target) pair and compiles the answer into a
:class:`~kcf.model.Mapping`: the explanation (which source elements each target element maps to, at which
class and level) and the integer index arrays the simulator uses directly.

>>> kb = load_knowledge_base()
>>> mapping = kb.resolve("hunter1", "hunter3", "2v1", "3v1")
>>> [(match.target, match.sources, match.meet_classes) for match in mapping.action_matches][1]
('hunter3_long_right', ('hunter1_right',), ('MoveRight',))
>>> mapping.state_combos.tolist(), mapping.state_weights.tolist()
([[0, 1, 3], [0, 2, 3]], [0.5, 0.5])
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterable, Sequence
from itertools import product
from pathlib import Path
from typing import TYPE_CHECKING, Any

from kcf.errors import MappingError, UnknownNameError
from kcf.model import AgentType, Mapping, Match, TaskSpec
from kcf.paths import ONTOLOGY_DIR
from kcf.semantic.hierarchy import ClassHierarchy, local_name
from kcf.semantic.tables import mapping_as_dict, match_rows  # noqa: F401 (re-exported: the public names)
from kcf.vocabulary import ACTION_TOP, CATALOG_NAME, DEFAULT_REASONER, STATE_TOP, Reasoner

if TYPE_CHECKING:  # rdflib, numpy, the loaders: imported where they run (from the cache: no rdflib at all)
    import numpy as np
    from numpy.typing import NDArray
    from rdflib import Graph

    from kcf.semantic.ontology import OntologySet

#: Above this many ways of filling the source slots, resolution stops (a badly designed state ontology).
MAX_STATE_COMBOS = 10_000


class KnowledgeBase:
    """The ontologies closed under reasoning, the agent types and tasks read from them, and mapping
    resolution.

    Build it with :func:`load_knowledge_base`. Resolved mappings are cached in the object. ``ontologies`` and
    ``graph`` may be given as functions that make them, called on first use: a base read from the cache
    (:mod:`kcf.semantic.cache`) parses neither unless asked for.

    Attributes:
        ontologies: the loaded files (one graph per file, and their union).
        graph: the union closed under :attr:`reasoner`; the queries run on it.
        directory: the ontology folder.
        reasoner: ``owlrl``, ``hermit`` or ``none``.
        agent_types: agent type name (``kcf:agentName``) -> :class:`~kcf.model.AgentType`.
        tasks: task name (``kcf:taskName``) -> :class:`~kcf.model.TaskSpec`.
        action_hierarchy: levels of the abstract action classes (kcf:Action = 1).
        state_hierarchy: levels of the state classes (kcf:StateVariable = 1).
        notes: for the user: a file whose content is not in the syntax its name suggests (parsed by its
            content, :mod:`kcf.semantic.syntax`).
    """

    def __init__(
        self,
        ontologies: OntologySet | Callable[[], OntologySet],
        graph: Graph | Callable[[], Graph],
        reasoner: str,
        agent_types: dict[str, AgentType],
        tasks: dict[str, TaskSpec],
        action_hierarchy: ClassHierarchy,
        state_hierarchy: ClassHierarchy,
        directory: Path | None = None,
    ) -> None:
        self._ontologies, self._graph = ontologies, graph
        self.directory = directory if directory is not None else ontologies.directory  # type: ignore[union-attr]
        self.reasoner = reasoner
        self.agent_types = agent_types
        self.tasks = tasks
        self.action_hierarchy = action_hierarchy
        self.state_hierarchy = state_hierarchy
        self.notes: tuple[str, ...] = ()
        self._mappings: dict[tuple[str, str, str, str], Mapping] = {}
        self._rows: dict[tuple[str, str, str], list[dict]] = {}
        self._unbound: set[str] = set()  # the mapping queries whose rows of every pair are in _rows

    @functools.cached_property
    def ontologies(self) -> OntologySet:
        return self._ontologies() if callable(self._ontologies) else self._ontologies

    @functools.cached_property
    def graph(self) -> Graph:
        return self._graph() if callable(self._graph) else self._graph

    def agent(self, name: str) -> AgentType:
        """The agent type called ``name``; UnknownNameError listing the known names otherwise."""
        return self._named(self.agent_types, "agent type", name, "kcf:agentName")

    def task(self, name: str) -> TaskSpec:
        """The task called ``name``; UnknownNameError listing the known names otherwise."""
        return self._named(self.tasks, "task", name, "kcf:taskName")

    def _named(self, table: dict[str, Any], kind: str, name: str, prop: str) -> Any:
        try:
            return table[name]
        except KeyError:
            hint = f"{kind}s are the {prop} values in {self.directory}"
            raise UnknownNameError(kind, name, list(table), hint=hint) from None

    def resolve(
        self, source_agent: str, target_agent: str, source_task: str = "2v1", target_task: str | None = None
    ) -> Mapping:
        """Resolve χ_A (source agent -> target agent actions) and χ_S (source task -> target task slots).

        Args:
            source_agent: name of the agent type whose knowledge is reused.
            target_agent: name of the agent type that reuses it.
            source_task: name of the task the knowledge was learned in.
            target_task: name of the task it is reused in (default: ``source_task``).

        Raises:
            UnknownNameError: an agent type or task name is not in the ontology.
        """
        target_task = source_task if target_task is None else target_task
        key = (source_agent, target_agent, source_task, target_task)
        if key not in self._mappings:
            self._mappings[key] = self._resolve(*key)
        return self._mappings[key]

    def resolve_all(self) -> dict[tuple[str, str, str, str], Mapping]:
        """Every mapping: all (source agent, target agent, source task, target task) combinations.

        Each mapping query runs once, unbound, for all pairs (:meth:`_query_rows`), so later
        :meth:`resolve` calls are free.
        """
        return {
            (source, target, source_task, target_task): self.resolve(source, target, source_task, target_task)
            for source in self.agent_types
            for target in self.agent_types
            for source_task in self.tasks
            for target_task in self.tasks
        }

    def use_mapping_rows(self, found: dict[str, Iterable[dict]]) -> None:
        """Use the unbound rows of both mapping queries (query name -> rows) as the answers for every pair."""
        for query, source_key, target_key, named in (
            ("action_mapping", "sourceAgent", "targetAgent", self.agent_types),
            ("state_mapping", "sourceTask", "targetTask", self.tasks),
        ):
            iris = [item.iri for item in named.values()]
            grouped: dict[tuple[str, str, str], list[dict]] = {
                (query, source, target): [] for source in iris for target in iris
            }
            for row in found[query]:
                grouped.setdefault((query, str(row[source_key]), str(row[target_key])), []).append(row)
            self._rows.update(grouped)
            self._unbound.add(query)

    def _query_rows(
        self, query: str, source_key: str, target_key: str, source: str, target: str
    ) -> list[dict]:
        """The rows of a mapping query for one (source, target) pair, cached.

        A base read from the cache has every pair's rows. Otherwise the first pair asked for runs both queries
        once, unbound, for every pair on Oxigraph (:func:`kcf.semantic.cache.mapping_rows`: tens of
        milliseconds where rdflib takes about 3 s, the same rows: tested); a pair still missing then (no
        agent type or task of this base) is asked of rdflib, bound with initBindings."""
        key = (query, source, target)
        if key not in self._rows and query not in self._unbound:
            from kcf.semantic.cache import mapping_rows

            self.use_mapping_rows(mapping_rows(self.graph))
        if key not in self._rows:
            from rdflib import URIRef

            from kcf.semantic.sparql import rows

            bindings = {source_key: URIRef(source), target_key: URIRef(target)}
            self._rows[key] = rows(self.graph, query, bindings)
        return self._rows[key]

    def _resolve(self, source_agent: str, target_agent: str, source_task: str, target_task: str) -> Mapping:
        """Run both mapping queries for the pair and compile their rows into a Mapping (uncached)."""
        source, target = self.agent(source_agent), self.agent(target_agent)
        source_spec, target_spec = self.task(source_task), self.task(target_task)
        found = self._query_rows("action_mapping", "sourceAgent", "targetAgent", source.iri, target.iri)
        source_index = {action.iri: action.index for action in source.actions}
        action_matches, action_warnings = _matches(
            [(action.iri, action.name, action.classes) for action in target.actions],
            source_index,
            found,
            "targetAction",
            "sourceAction",
            self.action_hierarchy,
            f"{target.name} action",
            f"any action of {source.name}",
        )
        found = self._query_rows(
            "state_mapping", "sourceTask", "targetTask", source_spec.iri, target_spec.iri
        )
        slot_index = {slot.iri: slot.index for slot in source_spec.slots}
        slot_matches, slot_warnings = _matches(
            [(slot.iri, slot.name, slot.classes) for slot in target_spec.slots],
            slot_index,
            found,
            "targetSlot",
            "sourceSlot",
            self.state_hierarchy,
            f"{target_spec.name} slot",
            f"any slot of {source_spec.name}",
        )
        action_sources, action_weights = compile_actions(action_matches, source)
        state_combos, state_weights = compile_states(slot_matches, target_spec, source_spec)
        return Mapping(
            source_agent=source.name,
            target_agent=target.name,
            source_task=source_spec.name,
            target_task=target_spec.name,
            action_matches=action_matches,
            slot_matches=slot_matches,
            action_sources=action_sources,
            action_weights=action_weights,
            state_combos=state_combos,
            state_weights=state_weights,
            warnings=tuple(action_warnings + slot_warnings),
        )


def _matches(
    targets: Sequence[tuple[str, str, tuple[str, ...]]],
    source_index: dict[str, int],
    found: list[dict],
    target_key: str,
    source_key: str,
    hierarchy: ClassHierarchy,
    target_what: str,
    source_what: str,
) -> tuple[tuple[Match, ...], list[str]]:
    """One :class:`Match` per target element (iri, name, classes; in index order) from a mapping query's rows.

    An element that meets itself (self-transfer) is at the instance level: one below its most specific class.
    """
    matches: list[Match] = []
    warnings: list[str] = []
    top = f"kcf:{local_name(hierarchy.top)}"
    for iri, name, classes in targets:
        instance_level = 1 + max((hierarchy.level(c) or 0 for c in classes), default=0)

        def level_of(node: str, iri: str = iri, instance_level: int = instance_level) -> int | None:
            return instance_level if node == iri else hierarchy.level(node)

        mine = [row for row in found if str(row[target_key]) == iri and str(row[source_key]) in source_index]
        sources = sorted({str(row[source_key]) for row in mine}, key=lambda source: source_index[source])
        meets = sorted({str(row["meetClass"]) for row in mine}, key=lambda c: (-(level_of(c) or 0), c))
        if not sources:
            warnings.append(
                f"{target_what} {name} shares no class below {top} with {source_what}: "
                "no knowledge is transferred for it"
            )
            matches.append(Match(target=name, sources=(), meet_classes=(), level=None, weights=()))
            continue
        level = max((lvl for lvl in map(level_of, meets) if lvl is not None), default=None)
        if level == 1:
            warnings.append(
                f"{target_what} {name} meets {source_what} only at the top class {top}: it receives the "
                f"mean of {len(sources)} source values; give it a more specific class"
            )
        matches.append(
            Match(
                target=name,
                sources=tuple(local_name(source) for source in sources),
                meet_classes=tuple(local_name(c) for c in meets),
                level=level,
                weights=tuple(1.0 / len(sources) for _ in sources),
            )
        )
    return tuple(matches), warnings


def compile_actions(
    matches: Sequence[Match], source: AgentType
) -> tuple[NDArray[np.int32], NDArray[np.float64]]:
    """``action_sources`` (target actions x max sources, -1 padded) and ``action_weights`` (0 padded)."""
    import numpy as np
    width = max([len(match.sources) for match in matches] + [1])
    action_sources = np.full((len(matches), width), -1, dtype=np.int32)
    action_weights = np.zeros((len(matches), width), dtype=np.float64)
    index = {action.name: action.index for action in source.actions}
    for row, match in enumerate(matches):
        for column, (name, weight) in enumerate(zip(match.sources, match.weights, strict=True)):
            action_sources[row, column] = index[name]
            action_weights[row, column] = weight
    return action_sources, action_weights


def compile_states(
    matches: Sequence[Match],
    target: TaskSpec,
    source: TaskSpec,
) -> tuple[NDArray[np.int32], NDArray[np.float64]]:
    """The ways of filling the source observation's slots from the target's, and their (uniform) weights.

    Each combo gives, for every source slot, the target slot whose value fills it (-1: "not seen"). A target
    slot fills at most one source slot in a combo, and a combo fills as many source slots as possible. Several
    target slots matched to one source slot (two other hunters in 3 vs. 1 onto the one of 2 vs. 1) give one
    combo each; one target slot matched to several source slots (2 vs. 1 onto 3 vs. 1) fills each in turn, the
    others left unseen.

    Raises:
        MappingError: more than :data:`MAX_STATE_COMBOS` combos.
    """
    import numpy as np
    source_index = {slot.name: slot.index for slot in source.slots}
    target_index = {slot.name: slot.index for slot in target.slots}
    candidates: list[list[int]] = [[] for _ in source.slots]
    for match in matches:
        for name in match.sources:
            candidates[source_index[name]].append(target_index[match.target])
    options = [sorted(set(found)) + [-1] for found in candidates]
    total = int(np.prod([len(option) for option in options]))
    if total > MAX_STATE_COMBOS:
        raise MappingError(
            f"{target.name} -> {source.name}: {total} candidate slot assignments; "
            f"the state ontology matches too many slots to each other",
            element=target.name,
        )
    valid = [
        combo
        for combo in product(*options)
        if len([t for t in combo if t >= 0]) == len({t for t in combo if t >= 0})
    ]
    best = max(sum(t >= 0 for t in combo) for combo in valid)
    combos = [combo for combo in valid if sum(t >= 0 for t in combo) == best]
    state_combos = np.array(combos, dtype=np.int32).reshape(len(combos), len(source.slots))
    return state_combos, np.full(len(combos), 1.0 / len(combos), dtype=np.float64)


def load_knowledge_base(
    ontology_dir: Path | None = None,
    reasoner: Reasoner = DEFAULT_REASONER,
    cache_dir: Path | None = None,
    root: str | None = None,
) -> KnowledgeBase:
    """Load, reason over and read the ontologies of ``ontology_dir`` (default: the shipped ``ontologies/``).

    Args:
        ontology_dir: folder with the ontologies and ``catalog-v001.xml``.
        reasoner: ``"owlrl"`` (default, pure Python), ``"hermit"`` (OWL 2 DL, needs Java) or ``"none"``.
        cache_dir: where to keep the closed graph and what was read from it (:mod:`kcf.semantic.cache`): the
            next load of the same files with the same reasoner skips reasoning and SPARQL. None (default):
            no cache, everything is loaded and reasoned afresh.
        root: the root ontology file in ``ontology_dir`` (default: the one the catalog's other ontologies
            do not import; see :func:`kcf.semantic.ontology.find_root`).

    Raises:
        OntologyError: unreadable or inconsistent ontologies, or an element the simulator cannot use.
    """
    directory = Path(ontology_dir) if ontology_dir is not None else ONTOLOGY_DIR
    if cache_dir is None:
        return build_knowledge_base(directory, reasoner, root)
    from kcf.semantic.cache import load_cached
    from kcf.semantic.catalog import read_catalog
    from kcf.semantic.syntax import syntax_notes

    kb = load_cached(
        directory, reasoner, cache_dir, build=build_knowledge_base, restore=KnowledgeBase, root=root
    )
    if not kb.notes:  # read from the cache: nothing was parsed, the first bytes of the files tell
        kb.notes = syntax_notes(sorted(set(read_catalog(directory / CATALOG_NAME).values())))
    return kb


def build_knowledge_base(directory: Path, reasoner: Reasoner, root: str | None = None) -> KnowledgeBase:
    """Load, check, reason and read, without a cache (see :func:`load_knowledge_base`)."""
    from kcf.semantic.answers import QueryAnswers
    from kcf.semantic.ontology import load_ontologies
    from kcf.semantic.readers import read_agent_types, read_tasks
    from kcf.semantic.reasoning import close_graph, read_hierarchy
    from kcf.semantic.rules import check_meaning

    ontologies = load_ontologies(directory, root)
    check_meaning(ontologies)  # the rules of queries/checks/ marked `# enforce: load`, as validate runs
    graph = close_graph(ontologies.merged, reasoner)
    answers = QueryAnswers(graph)  # the readers' queries on Oxigraph: milliseconds, where rdflib takes ~0.3 s
    action_hierarchy = read_hierarchy(answers, ACTION_TOP)
    state_hierarchy = read_hierarchy(answers, STATE_TOP)
    kb = KnowledgeBase(
        ontologies=ontologies,
        graph=graph,
        reasoner=reasoner,
        agent_types=read_agent_types(ontologies, answers, action_hierarchy),
        tasks=read_tasks(ontologies, answers, state_hierarchy),
        action_hierarchy=action_hierarchy,
        state_hierarchy=state_hierarchy,
    )
    kb.notes = ontologies.notes
    return kb
