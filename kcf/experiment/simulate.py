"""Learning from names: agent types and tasks read from the ontologies, then :func:`kcf.sim.learn`.

These convenience entry points need both the semantic layer and the simulator, so they live here, one
level above both (:mod:`kcf.sim` never imports :mod:`kcf.semantic`).

>>> from kcf.config import GameConfig
>>> result = simulate(task="2v1", hunters=("hunter1", "hunter2"), episodes=20, seed=1,
...                   game=GameConfig.preset("calibrated"))  # doctest: +SKIP
>>> result.steps.shape  # doctest: +SKIP
(20,)
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from kcf.config import GameConfig, LearningConfig, check_names
from kcf.errors import ConfigError
from kcf.semantic import KnowledgeBase, load_knowledge_base
from kcf.sim import HunterSetup, LearningResult, learn

if TYPE_CHECKING:
    from kcf.sim.pettingzoo_env import PursuitParallelEnv


def simulate(
    task: str = "2v1",
    hunters: Sequence[str] = ("hunter1", "hunter2"),
    episodes: int = 1000,
    seed: int = 0,
    game: GameConfig | None = None,
    learning: LearningConfig | None = None,
    kb: KnowledgeBase | None = None,
    prey: str = "prey",
) -> LearningResult:
    """Learn from names: agent types and the task are read from the knowledge base (the ontologies).

    Args:
        task: task name (``kcf:taskName``).
        hunters: hunter agent-type names in acting order.
        episodes: number of episodes.
        seed: RNG seed.
        game: game rules (default :class:`GameConfig`).
        learning: learning parameters (default :class:`LearningConfig`).
        kb: a :class:`kcf.semantic.KnowledgeBase`; loaded from the shipped ontologies when None.
        prey: the prey's agent-type name.

    Raises:
        UnknownNameError: an agent type or task the ontology does not define.
        ConfigError: ``hunters`` given as one string, or what :func:`learn` refuses.
    """
    if isinstance(hunters, str):
        raise ConfigError(f"hunters must be a list of names, not the string {hunters!r}", element="hunters")
    if kb is None:
        kb = load_knowledge_base()
    check_names(game or GameConfig(), kb.agent_types, kb.tasks)
    setups = [HunterSetup(kb.agent(name)) for name in hunters]
    return learn(
        kb.task(task),
        setups,
        kb.agent(prey),
        game or GameConfig(),
        learning or LearningConfig(),
        episodes,
        seed,
    )


def make_env(
    task: str = "2v1",
    hunters: Sequence[str] = ("hunter1", "hunter2"),
    prey: str = "prey",
    kb: KnowledgeBase | None = None,
    **kwargs: Any,
) -> PursuitParallelEnv:
    """The PettingZoo environment from names; ``kb`` defaults to the shipped ontologies.

    Needs the extra ``kcf[pettingzoo]``.

    Keyword arguments go to :class:`kcf.sim.pettingzoo_env.PursuitParallelEnv` (``game``, ``render_mode``...).
    """
    from kcf.sim.pettingzoo_env import PursuitParallelEnv

    return PursuitParallelEnv.from_names(kb or load_knowledge_base(), task, hunters, prey, **kwargs)
