"""``source: {select: repository}``: an experiment's source knowledge chosen from the knowledge repository.

Instead of learning a source task, each target hunter type asks the repository for knowledge of the target
task (:meth:`kcf.knowledge.Repository.select`): its own if the repository knows that environment, else another
type's whose spaces map onto it through OITM, best first with the reason. The best choice whose mapping has no
gaps (any, with ``allow_gaps: true``) is pulled (hash, layout and values checked like every pull), and its
mapping onto the target is resolved on the experiment's ontologies, as a source task's would be. The chosen
items, the reasons and the rankings go to the run directory (``selected_source.json``) and the report.

The repository is ``kcf run --repo`` when given, else the experiment's ``source.repo``; with neither, or when
nothing in the repository maps onto a target hunter, the run stops before anything is written.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from kcf.errors import ConfigError, KnowledgeError
from kcf.experiment.plan import DirectionPlan, ExperimentPlan, Pick, SelectedSource, mapping_gaps
from kcf.experiment.publish import RepositoryStore
from kcf.experiment.store import KnowledgeStore
from kcf.paths import ONTOLOGY_DIR

RANKING = 5
"""How many of the best choices the run directory keeps beside the chosen one."""


def selection_key(plan: ExperimentPlan) -> str:
    """The key under which :class:`~kcf.experiment.publish.RepositoryStore` finds the picks' item ids."""
    return f"selected:{plan.name}"


def targets_selecting(plan: ExperimentPlan) -> dict[int, float | None]:
    """Target position -> its τ (None: ``learning.tau``): the ``transfer`` targets; none listed: every
    hunter (a selected source with no hunter reusing it would make both arms alike)."""
    config = plan.config
    if not config.transfer:
        return dict.fromkeys(range(len(plan.team.hunters)))
    return {direction.target: direction.tau for direction in config.transfer}


def select_sources(plans: Sequence[ExperimentPlan], repository: Any = None) -> list[ExperimentPlan]:
    """The plans, each ``source: {select: repository}`` one with its knowledge chosen and pulled.

    Args:
        plans: resolved experiments (:func:`kcf.experiment.plan.load_plans`).
        repository: ``kcf run --repo`` (``Repository.open``); None: each experiment's ``source.repo``.

    Raises:
        ConfigError: a selecting experiment with no repository to select from.
        KnowledgeError: nothing in the repository maps onto a target hunter (without gaps, unless allowed).
    """
    from kcf.semantic.oitm import load_knowledge_base

    bases: dict[tuple[str, str], Any] = {}
    known = getattr(repository, "kb", None) or getattr(repository, "_kb", None)
    if known is not None:  # the repository's own knowledge base (kcf run --repo loads the first plan's)
        bases[(str(Path(known.directory).resolve()), known.reasoner)] = known
    chosen = []
    for plan in plans:
        config = plan.config
        if not config.selects or plan.selected is not None:
            chosen.append(plan)
            continue
        where = (str(Path(config.ontology or ONTOLOGY_DIR).resolve()), config.reasoner)
        if where not in bases:
            bases[where] = load_knowledge_base(config.ontology, reasoner=config.reasoner)
        chosen.append(_selected(plan, repository, bases[where]))
    return chosen


def _selected(plan: ExperimentPlan, repository: Any, kb: Any) -> ExperimentPlan:
    location = config_repository(plan) if repository is None else _location(repository)
    if repository is not None:
        return _choose(plan, repository, location, kb)
    from kcf.knowledge import Repository

    with Repository.open(location, kb=kb) as opened:
        return _choose(plan, opened, location, kb)


def config_repository(plan: ExperimentPlan) -> str:
    """The experiment's ``source.repo``; a ConfigError when it names none."""
    if plan.config.source.repo is None:
        raise ConfigError(
            f"experiment {plan.name} selects its source from the repository, but no repository is given",
            element="source.select",
            hint="pass `kcf run --repo PATH_OR_URL`, or name it in the experiment: source: {select: "
            "repository, repo: PATH_OR_URL}",
        )
    return plan.config.source.repo


def _location(repository: Any) -> str:
    return str(getattr(repository, "url", None) or getattr(repository, "root", ""))


def _choose(plan: ExperimentPlan, repo: Any, location: str, kb: Any) -> ExperimentPlan:
    """One pick per target hunter type, its table pulled, a direction per selecting target position."""
    taus = targets_selecting(plan)
    by_agent: dict[str, list[int]] = {}
    for position in sorted(taus):
        by_agent.setdefault(plan.team.hunters[position].name, []).append(position)
    picks, tables, directions = [], [], []
    for number, (agent, positions) in enumerate(by_agent.items()):
        choice, mapping, ranking = _best(plan, repo, kb, agent, location)
        tables.append(repo.load(choice.item.id))
        picks.append(Pick(agent, tuple(positions), choice.item.as_json(), choice.reason, ranking))
        directions += [DirectionPlan(position, number, mapping, taus[position]) for position in positions]
    selected = SelectedSource(location, tuple(picks), tuple(tables))
    return dataclasses.replace(plan, directions=tuple(directions), selected=selected)


def _best(plan: ExperimentPlan, repo: Any, kb: Any, agent: str, location: str) -> tuple[Any, Any, tuple]:
    """The best choice for ``agent`` in the target task whose mapping is usable, its mapping, the ranking."""
    task, grid = plan.team.task.name, plan.config.game.rules.grid_size
    choices = repo.select(agent, task, grid)
    gapped = 0
    for choice in choices:
        item = choice.item
        mapping = kb.resolve(item.agent, agent, item.task, task)
        if mapping_gaps(mapping) and not plan.config.allow_gaps:
            gapped += 1
            continue
        ranking = (choice.as_json(), *(other.as_json() for other in choices if other is not choice))
        return choice, mapping, ranking[: RANKING + 1]
    why = f" ({gapped} map with gaps: set allow_gaps: true to use them)" if gapped else ""
    raise KnowledgeError(
        f"experiment {plan.name}: the repository {location} has nothing that maps onto {agent} in {task} "
        f"on a {grid}x{grid} grid{why}",
        element="source.select",
        hint="push knowledge first (`kcf run --repo` of a source experiment, or `kcf knowledge push`)",
    )


def store_for(
    plans: Sequence[ExperimentPlan], repository: Any, root: Path
) -> KnowledgeStore | RepositoryStore:
    """The repository's store (knowing the items each selecting plan picked), or the folder's."""
    if repository is None:
        return KnowledgeStore(root)
    store = RepositoryStore(repository)
    for plan in plans:
        picks = plan.selected.picks if plan.selected else ()
        store.items[selection_key(plan)] = {number: pick.item["id"] for number, pick in enumerate(picks)}
    return store
