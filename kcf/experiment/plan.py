"""An experiment resolved against the knowledge base: the plan that the runner executes.

:func:`build_plan` checks every agent and task name of a loaded experiment against the ontologies and
resolves each transfer direction into a :class:`~kcf.model.Mapping` once (never per seed). Errors name the
YAML file, the key path and the line. :func:`format_plan` renders the plan with its mapping tables
(``kcf run --dry-run``).

Seeds: every learning run's seed is derived from the experiment seed and labels naming the run
(:func:`derive_seed`), never from the order in which workers pick runs up, so results do not depend on the
backend or the number of jobs.

>>> derive_seed(0, "self_transfer", "with_transfer") == derive_seed(0, "self_transfer", "with_transfer")
True
>>> derive_seed(0, "self_transfer", "with_transfer") != derive_seed(0, "self_transfer", "without_transfer")
True
"""

from __future__ import annotations

import zlib
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

from kcf import __version__
from kcf.config.rules import GameConfig, LearningConfig, check_names
from kcf.config.schema import ExperimentConfig, ExperimentFile
from kcf.errors import KcfError
from kcf.model import AgentType, Mapping, TaskSpec

Arm = Literal["with_transfer", "without_transfer"]
ARMS: tuple[Arm, ...] = ("with_transfer", "without_transfer")


def derive_seed(experiment_seed: int, *labels: str) -> int:
    """A 63-bit run seed from an experiment seed and the run's labels (numpy ``SeedSequence``)."""
    entropy = [int(experiment_seed), *(zlib.crc32(label.encode("utf-8")) for label in labels)]
    state = np.random.SeedSequence(entropy).generate_state(1, dtype=np.uint64)[0]
    return int(state >> np.uint64(1))


@dataclass(frozen=True)
class Team:
    """A task with the agent types that play it (hunters in order, then the prey)."""

    task: TaskSpec
    hunters: tuple[AgentType, ...]
    prey: AgentType

    def describe(self) -> str:
        return f"{self.task.name} [{', '.join(agent.name for agent in self.hunters)}] vs {self.prey.name}"


@dataclass(frozen=True)
class SourcePlan:
    """The source task of an experiment, learned once per seed and shared by every experiment naming it."""

    name: str
    team: Team
    game: GameConfig
    learning: LearningConfig
    episodes: int

    def description(self, run_seed: int) -> dict[str, Any]:
        """Everything the learned knowledge depends on (the knowledge store's key is its hash).

        τ and the aggregation weigh transferred knowledge, which a source run has none of: they are left out,
        so that experiments (or sweep points) differing only in them share their sources."""
        from kcf.experiment.fingerprint import code_fingerprint

        return {
            "kind": "source",
            "kcf": __version__,
            "code": code_fingerprint(),
            "task": asdict(self.team.task),
            "hunters": [asdict(agent) for agent in self.team.hunters],
            "prey": asdict(self.team.prey),
            "game": self.game.model_dump(mode="json"),
            "learning": self.learning.model_dump(mode="json", exclude={"tau", "aggregation"}),
            "episodes": self.episodes,
            "seed": run_seed,
        }


@dataclass(frozen=True)
class DirectionPlan:
    """Target hunter ``target_position`` reuses source hunter ``source_position`` through ``mapping``."""

    target_position: int
    source_position: int
    mapping: Mapping
    tau: float | None


@dataclass(frozen=True)
class Pick:
    """The repository item chosen for the target hunters of one agent type, and why (plain data)."""

    agent: str
    """The target hunters' agent type."""
    positions: tuple[int, ...]
    """The target positions of that type that reuse the item."""
    item: dict[str, Any]
    """The chosen item's summary (``Summary.as_json``: id, agent, task, mean steps...)."""
    reason: str
    ranking: tuple[dict[str, Any], ...]
    """The best choices (``Choice.as_json``), the chosen one first."""


@dataclass(frozen=True)
class SelectedSource:
    """The source knowledge chosen from the repository: one pick and its pulled Q-table per agent type."""

    repository: str
    picks: tuple[Pick, ...]
    tables: tuple[Any, ...]
    """Per pick, its Q-table (decoded and checked as every pull); a direction's source position indexes it."""

    def as_json(self) -> dict[str, Any]:
        """``selected_source.json``: the repository and, per agent type, the item, the reason, the ranking."""
        return {"repository": self.repository, "picks": [pick.__dict__ for pick in self.picks]}


@dataclass(frozen=True)
class ExperimentPlan:
    """A resolved experiment: teams, mappings, seeds. Holds only plain data and numpy arrays.

    With ``source: {select: repository}`` there is no source task (``source`` is None): the runner selects
    the knowledge (:func:`kcf.experiment.selection.select_sources`), which sets ``selected`` and the
    directions (each direction's source position is a pick of ``selected``).
    """

    config: ExperimentConfig
    source: SourcePlan | None
    team: Team
    directions: tuple[DirectionPlan, ...]
    selected: SelectedSource | None = None

    @property
    def name(self) -> str:
        return self.config.name

    @property
    def seeds(self) -> tuple[int, ...]:
        return self.config.seed_values

    def source_seed(self, seed: int) -> int:
        """The source run's seed: the same in every experiment, so sources are shared."""
        return derive_seed(seed, "source")

    def target_seed(self, seed: int, arm: Arm) -> int:
        return derive_seed(seed, self.name, arm)


def _kb_name(loaded: ExperimentFile, kb: Any, kind: str, name: str, key_path: str) -> Any:
    """``kb.agent(name)`` / ``kb.task(name)``, an unknown name becoming an error at ``key_path``."""
    try:
        return kb.agent(name) if kind == "agent" else kb.task(name)
    except KcfError as err:
        raise loaded.error(key_path, err.message, hint=err.hint) from None


def _team(loaded: ExperimentFile, kb: Any, prefix: str, task: str, hunters: list[str], prey: str) -> Team:
    task_spec = _kb_name(loaded, kb, "task", task, f"{prefix}.task")
    agents = tuple(
        _kb_name(loaded, kb, "agent", name, f"{prefix}.hunters.{i}") for i, name in enumerate(hunters)
    )
    prey_type = _kb_name(loaded, kb, "agent", prey, f"{prefix}.prey")
    for position, agent in enumerate(agents):
        if agent.role != "hunter":
            raise loaded.error(f"{prefix}.hunters.{position}", f"{agent.name} is not a hunter type")
    if prey_type.role != "prey":
        raise loaded.error(f"{prefix}.prey", f"{prey_type.name} is not a prey type")
    if len(agents) != task_spec.n_hunters or task_spec.n_prey != 1:
        raise loaded.error(
            f"{prefix}.hunters",
            f"task {task_spec.name} has {task_spec.n_hunters} hunters and {task_spec.n_prey} prey; "
            f"{len(agents)} hunters given",
        )
    return Team(task_spec, agents, prey_type)


def mapping_gaps(mapping: Mapping) -> list[str]:
    """Target actions and slots that the mapping leaves without a source element."""
    return [f"action {m.target}" for m in mapping.action_matches if not m.sources] + [
        f"slot {m.target}" for m in mapping.slot_matches if not m.sources
    ]


def _direction(
    loaded: ExperimentFile,
    kb: Any,
    number: int,
    target_position: int,
    source_position: int,
    tau: float | None,
    source: Team,
    team: Team,
) -> DirectionPlan:
    source_agent, target_agent = source.hunters[source_position], team.hunters[target_position]
    key_path = f"transfer.{number}"
    try:
        mapping = kb.resolve(source_agent.name, target_agent.name, source.task.name, team.task.name)
    except KcfError as err:
        raise loaded.error(
            key_path, f"cannot resolve {target_agent.name} <- {source_agent.name}: {err}", hint=err.hint
        ) from None
    gaps = mapping_gaps(mapping)
    if gaps and not loaded.config.allow_gaps:
        raise loaded.error(
            key_path,
            f"the mapping {target_agent.name} <- {source_agent.name} has gaps: {', '.join(gaps)}",
            hint="fix the ontology, drop the direction, or set allow_gaps: true",
        )
    return DirectionPlan(target_position, source_position, mapping, tau)


def build_plan(loaded: ExperimentFile, kb: Any) -> ExperimentPlan:
    """Check the experiment's names against the knowledge base ``kb`` and resolve its mappings.

    Args:
        loaded: a structurally valid experiment (:func:`kcf.config.schema.load_experiment`).
        kb: a :class:`kcf.semantic.oitm.KnowledgeBase` (``agent``, ``task``, ``resolve``).
    """
    config = loaded.config
    src = config.source
    team = _team(loaded, kb, "target", config.target.task, config.target.hunters, config.target.prey)
    if config.selects:
        try:
            check_names(config.game.rules, kb.agent_types, kb.tasks)
        except KcfError as err:
            raise loaded.error(str(err.element), err.message) from None
        return ExperimentPlan(config, None, team, ())
    source_team = _team(loaded, kb, "source", src.task, src.hunters, src.prey)
    for prefix, game in (("", config.game.rules), ("source.", config.source_game.rules)):
        try:
            check_names(game, kb.agent_types, kb.tasks)
        except KcfError as err:
            raise loaded.error(prefix + str(err.element), err.message) from None
    directions = tuple(
        _direction(loaded, kb, number, direction.target, source_position, direction.tau, source_team, team)
        for number, direction in enumerate(config.transfer)
        for source_position in direction.sources
    )
    source = SourcePlan(
        src.name or "source",
        source_team,
        config.source_game.rules,
        config.source_learning,
        config.source_episodes,
    )
    return ExperimentPlan(config, source, team, directions)


def mapping_table(mapping: Mapping) -> dict[str, Any]:
    """A mapping as JSON-ready tables: rows of target -> sources with the meeting class and level."""
    from kcf.semantic.oitm import match_rows as rows

    return {
        "source_agent": mapping.source_agent,
        "target_agent": mapping.target_agent,
        "source_task": mapping.source_task,
        "target_task": mapping.target_task,
        "actions": rows(mapping.action_matches),
        "slots": rows(mapping.slot_matches),
        "state_combos": np.asarray(mapping.state_combos).tolist(),
        "state_weights": np.asarray(mapping.state_weights).tolist(),
        "warnings": list(mapping.warnings),
    }


def plan_summary(plan: ExperimentPlan) -> dict[str, Any]:
    """The resolved plan as JSON-ready data (written to the run directory as ``plan.json``)."""
    source: dict[str, Any] = (
        {"name": plan.source.name, "team": plan.source.team.describe(), "episodes": plan.source.episodes}
        if plan.source is not None
        else {"select": "repository", **({"selected": selected_items(plan)} if plan.selected else {})}
    )
    return {
        "name": plan.name,
        "source": source,
        "target": plan.team.describe(),
        "episodes": plan.config.episodes,
        "seeds": [
            {
                "seed": seed,
                "source": plan.source_seed(seed),
                **{arm: plan.target_seed(seed, arm) for arm in ARMS},
            }
            for seed in plan.seeds
        ],
        "directions": [
            {
                "target_position": d.target_position,
                "source_position": d.source_position,
                "tau": d.tau,
                "mapping": mapping_table(d.mapping),
            }
            for d in plan.directions
        ],
    }


def selected_items(plan: ExperimentPlan) -> list[dict[str, Any]]:
    """Per pick of a selected source: the agent type, its target positions, the chosen item's id."""
    picks = plan.selected.picks if plan.selected else ()
    return [{"agent": p.agent, "positions": list(p.positions), "item": p.item["id"]} for p in picks]


def source_line(plan: ExperimentPlan) -> str:
    """The plan's source in one line (``kcf run --dry-run``)."""
    if plan.source is not None:
        source = plan.source
        return f"  source  {source.name}: {source.team.describe()}, {source.episodes} episodes"
    picks = plan.selected.picks if plan.selected else ()
    chosen = "; ".join(
        f"{p.agent} <- item {p.item['id'][:12]} ({p.item['agent']}, {p.item['task']})" for p in picks
    )
    return "  source  selected from the repository" + (f": {chosen}" if chosen else " when the run starts")


def _format_matches(title: str, matches: list[dict[str, Any]]) -> list[str]:
    lines = [f"      {title}:"]
    width = max((len(m["target"]) for m in matches), default=0)
    for m in matches:
        meet = ", ".join(m["meet_classes"]) or "-"
        level = m["level"] if m["level"] is not None else "-"
        sources = ", ".join(m["sources"]) or "(none: no transfer)"
        lines.append(f"        {m['target']:<{width}} <- {sources}   [meet {meet}, level {level}]")
    return lines


def format_plan(plan: ExperimentPlan) -> str:
    """The plan as text: teams, seeds, game rules and every direction's mapping tables."""
    config = plan.config
    lines = [
        f"experiment {plan.name}: {config.description}".rstrip(": "),
        source_line(plan),
        f"  target  {plan.team.describe()}, {config.episodes} episodes per arm",
        f"  seeds   {list(plan.seeds)} (runs: {len(plan.seeds) if plan.source else 0} source, "
        f"{2 * len(plan.seeds)} target)",
        f"  window  {config.window}; reasoner {config.reasoner}; "
        f"game preset {config.game_preset or '(none)'}",
        f"  game    {config.game.rules.model_dump(mode='json')}",
        f"  learning {config.learning.model_dump(mode='json')}",
        "  transfer:",
    ]
    for direction in plan.directions:
        table = mapping_table(direction.mapping)
        lines.append(
            f"    target #{direction.target_position} {table['target_agent']} ({table['target_task']}) <- "
            f"source #{direction.source_position} {table['source_agent']} ({table['source_task']})"
            + (f", tau {direction.tau}" if direction.tau is not None else "")
        )
        lines += _format_matches("actions", table["actions"]) + _format_matches("state slots", table["slots"])
        lines.append(f"      state combos {table['state_combos']} weights {table['state_weights']}")
        lines += [f"      warning: {warning}" for warning in table["warnings"]]
    if not plan.directions:
        lines.append("    (none: both arms learn from scratch)")
    return "\n".join(lines)


def load_plans(
    loaded: list[ExperimentFile],
    on_load: Callable[[Any], None] | None = None,
    cache_dir: Path | None = None,
) -> list[ExperimentPlan]:
    """Plans for several experiments, loading each (ontology dir, reasoner) knowledge base once (through
    the cache in ``cache_dir``, if given: :func:`kcf.semantic.oitm.load_knowledge_base`) and handing each to
    ``on_load`` as it is loaded (the CLI prints the loader's notes)."""
    from kcf.semantic.oitm import load_knowledge_base

    bases: dict[tuple[str, str], Any] = {}
    plans = []
    for experiment in loaded:
        config = experiment.config
        where = (str(config.ontology or ""), config.reasoner)
        if where not in bases:
            bases[where] = load_knowledge_base(config.ontology, config.reasoner, cache_dir=cache_dir)
            if on_load is not None:
                on_load(bases[where])
        plans.append(build_plan(experiment, bases[where]))
    return plans


def condition_keys(plans: Sequence[ExperimentPlan]) -> list[str]:
    """What names each plan's target jobs and run directory in one :func:`kcf.experiment.runner.run_plans`
    call: its name, or, when plans share a name (the points of a sweep: the name gives the seeds), the name
    and the plan's number."""
    names = [plan.name for plan in plans]
    unique = len(set(names)) == len(names)
    return names if unique else [f"{name} [{number}]" for number, name in enumerate(names)]
