"""The pursuit game as a PettingZoo ``ParallelEnv``, so that other learners can play it.

Optional: needs the extra ``kcf[pettingzoo]`` (``pettingzoo`` and ``gymnasium``). The rules are those of
:class:`kcf.sim.game.PursuitGame` (the same module the compiled kernel is tested against); the agents are the
hunters, the prey moves by its fixed policy (``GameConfig.prey_policy``).

>>> from kcf.experiment import make_env
>>> env = make_env("2v1", ("hunter1", "hunter2"), render_mode="ansi")  # doctest: +SKIP
>>> observations, infos = env.reset(seed=0)  # doctest: +SKIP
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from kcf.config.rules import GameConfig
from kcf.errors import KcfError
from kcf.model import AgentCatalog, AgentType, TaskSpec
from kcf.sim.game import PursuitGame, build_rules

try:
    from gymnasium import spaces
    from gymnasium.utils import seeding
    from pettingzoo import ParallelEnv
except ModuleNotFoundError as err:  # pragma: no cover - depends on the installation
    raise KcfError(
        f"kcf.sim.pettingzoo_env needs the optional dependency {err.name!r}",
        hint="pip install 'kcf[pettingzoo]'",
    ) from None


class PursuitParallelEnv(ParallelEnv):
    """The pursuit game of Sec. IV for any learners, one agent per hunter.

    ## Description
    Hunters chase one prey on an N x N grid (see :class:`kcf.sim.game.PursuitGame` for the rules). Each step,
    every hunter's action is applied in agent order, then the prey moves by its fixed policy.

    ## Action Space
    Per hunter, ``Discrete(n_actions)`` of its agent type (the action ontology's ``kcf:actionIndex``).

    ## Observation Space
    Per hunter, ``MultiDiscrete`` over the task's slots: its own cell (N² values), then each other hunter
    and the prey (N² + 1 values, the last = "not seen"); ``infos[agent]["state"]`` is the packed state code.

    ## Starting State
    The start cells of ``GameConfig.start_positions`` (default:
    :func:`kcf.config.rules.default_start_positions`).

    ## Reward
    ``reward`` to every hunter on capture, 0 otherwise.

    ## Episode End
    Termination on capture (every hunter adjacent to the prey); truncation at ``GameConfig.step_cap``.
    Agents whose episode ended are removed from :attr:`agents`, as PettingZoo expects.
    """

    metadata = {"render_modes": ["ansi"], "name": "kcf_pursuit_v0"}

    def __init__(
        self,
        task: TaskSpec,
        hunters: Sequence[AgentType],
        prey: AgentType,
        game: GameConfig | None = None,
        reward: float = 1.0,
        render_mode: str | None = None,
    ) -> None:
        if render_mode not in (None, "ansi"):
            raise KcfError(
                f"render_mode {render_mode!r} is not supported; use 'ansi' or None", element="render_mode"
            )
        self.game = PursuitGame(build_rules(task, list(hunters), prey, game or GameConfig()))
        self.reward = float(reward)
        self.render_mode = render_mode
        self.possible_agents = [f"{agent.name}_{i}" for i, agent in enumerate(hunters)]
        self.agents: list[str] = []
        cells = self.game.rules.n_cells
        nvec = np.array([cells] + [cells + 1] * (len(task.slots) - 1), dtype=np.int64)
        self._observation_spaces = {name: spaces.MultiDiscrete(nvec) for name in self.possible_agents}
        self._action_spaces = {
            name: spaces.Discrete(h.n_actions) for name, h in zip(self.possible_agents, hunters, strict=True)
        }
        self._np_random, _ = seeding.np_random(None)
        self._steps = 0

    @classmethod
    def from_names(
        cls,
        kb: AgentCatalog,
        task: str = "2v1",
        hunters: Sequence[str] = ("hunter1", "hunter2"),
        prey: str = "prey",
        **kwargs: Any,
    ) -> PursuitParallelEnv:
        """Build the environment from agent-type and task names looked up in ``kb``.

        ``kb`` is a :class:`kcf.semantic.KnowledgeBase` (anything with ``agent(name)`` and ``task(name)``);
        :func:`kcf.experiment.make_env` loads the shipped ontologies when you have none.
        """
        return cls(kb.task(task), [kb.agent(name) for name in hunters], kb.agent(prey), **kwargs)

    def observation_space(self, agent: str) -> spaces.MultiDiscrete:
        return self._observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Discrete:
        return self._action_spaces[agent]

    def _observe(self) -> tuple[dict[str, np.ndarray], dict[str, dict[str, Any]]]:
        observations, infos = {}, {}
        for index, name in enumerate(self.possible_agents):
            if name in self.agents:
                observations[name] = np.array(self.game.observation(index), dtype=np.int64)
                infos[name] = {"state": self.game.state_code(index)}
        return observations, infos

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, dict[str, Any]]]:
        """Start a new episode from the start cells; ``seed`` seeds the prey's random choices."""
        if seed is not None:
            self._np_random, _ = seeding.np_random(seed)
        self.game.reset()
        self.agents = list(self.possible_agents)
        self._steps = 0
        return self._observe()

    def step(self, actions: dict[str, int]) -> tuple[dict, dict, dict, dict, dict]:
        """Apply every live hunter's action; each must be given (no default such as "stop" is assumed).

        Raises:
            KcfError: a missing action, an action for an unknown agent, or one outside its ``Discrete`` space.
        """
        if not self.agents:
            return {}, {}, {}, {}, {}
        missing = [name for name in self.agents if name not in actions]
        if missing:
            raise KcfError(f"no action for {', '.join(missing)}", element="actions")
        unknown = sorted(set(actions) - set(self.possible_agents))
        if unknown:
            raise KcfError(
                f"actions for unknown agents {', '.join(map(str, unknown))}; the agents are "
                f"{', '.join(self.possible_agents)}",
                element="actions",
            )
        ordered = [self._action(name, actions[name]) for name in self.possible_agents]
        captured = self.game.play_round(ordered, lambda: float(self._np_random.random()))
        self._steps += 1
        truncated = not captured and self._steps >= self.game.rules.step_cap
        observations, infos = self._observe()
        rewards = {name: self.reward if captured else 0.0 for name in self.agents}
        terminations = {name: captured for name in self.agents}
        truncations = {name: truncated for name in self.agents}
        if captured or truncated:
            self.agents = []
        return observations, rewards, terminations, truncations, infos

    def _action(self, name: str, action: Any) -> int:
        """The action as an int in ``range(n)`` (a negative index would silently pick another action)."""
        space = self._action_spaces[name]
        try:
            index = int(action)
        except (TypeError, ValueError):
            index = -1
        if index != action or not 0 <= index < space.n:
            raise KcfError(
                f"action {action!r} for {name} is not one of 0..{space.n - 1}", element=f"actions.{name}"
            )
        return index

    def render(self) -> str | None:
        """The grid as text (``render_mode="ansi"``): hunters 1.., ``P`` the prey, front row on top."""
        return self.game.render() if self.render_mode == "ansi" else None

    def close(self) -> None:
        """Nothing to release."""
