"""The pure-Python learner: the same learning run as :mod:`kcf.sim.kernel`, written plainly over
:class:`kcf.sim.game.PursuitGame`.

It is the specification the compiled kernel is tested against (same seed -> the same steps per episode and
the bitwise-same Q-tables) and the baseline of the benchmark (``benchmarks/bench_sim.py``). It lives in the
package, not in ``benchmarks/``, so that the tests can import it.

Arithmetic is that of the kernel: Q-tables store float32 (``array('f')``), every computation is in float64
(Python floats) in the same order, ``math.exp`` in both, and the same SplitMix64 draws in the same order:
one uniform per hunter selection and one per prey move (two when the prey flees with a probability
below 1 and sees a hunter).
"""

from __future__ import annotations

import math
import time
from array import array
from collections.abc import Sequence

import numpy as np

from kcf.config.rules import GameConfig, LearningConfig
from kcf.model import AgentType, TaskSpec
from kcf.sim.game import PursuitGame, build_rules, pack_observation
from kcf.sim.learner import LearningResult
from kcf.sim.packing import keep_weight
from kcf.sim.rng import PySplitMix64
from kcf.sim.transfer import (
    CheckedSource,
    HunterSetup,
    check_run,
    check_sources,
    initial_tables,
    source_tau,
)


def boltzmann_choice(values: Sequence[float], temperature: float, uniform: float) -> int:
    """Eq. 3: pick an action with probability ∝ exp(Q/T), computed stably as exp((Q - max Q) · (1/T)).

    ``uniform`` is one draw in [0, 1). When all values are equal the choice is ``int(uniform * n)``, the same
    uniform distribution the formula gives.

    >>> boltzmann_choice([0.0, 0.0, 0.0, 0.0], 0.01, 0.6)
    2
    >>> boltzmann_choice([0.5, 0.5 + 0.01 * math.log(3.0)], 0.01, 0.2)  # p = (1/4, 3/4)
    0
    >>> boltzmann_choice([0.5, 0.5 + 0.01 * math.log(3.0)], 0.01, 0.3)
    1
    """
    count = len(values)
    top, low = max(values), min(values)
    if top == low:
        return int(uniform * count)
    inverse_temperature = 1.0 / temperature
    weights = [math.exp((value - top) * inverse_temperature) for value in values]
    total = 0.0
    for weight in weights:
        total += weight
    threshold = uniform * total
    cumulative = 0.0
    last = 0
    for action, weight in enumerate(weights):
        cumulative += weight
        if weight > 0.0:
            last = action
        if threshold < cumulative:
            return action
    return last


def q_update(old: float, target: float, alpha: float) -> float:
    """Eq. 1: ``Q + α (target - Q)`` with ``target = r + γ V(s')`` (``r`` alone at capture).

    >>> q_update(0.0, 1.0, 0.1)
    0.1
    """
    return old + alpha * (target - old)


def blend_values(
    target_row: Sequence[float],
    observation: Sequence[int],
    sources: Sequence[CheckedSource],
    n_cells: int,
    episode: int = 0,
) -> list[float]:
    """Eq. 8 for one observation: ``(1 - Σ τ_k) Q_t(s,a) + Σ_k τ_k T_k(s,a)``, with the τ of ``episode``.

    ``T_k(s,a)`` combines the source Q-values over the mapping's state combos (χ_S) and matched source
    actions (χ_A): the weighted mean (combo weight × action weight), or the max; a target action with no
    matched source action uses ``Q_t(s,a)``.
    """
    keep = keep_weight(sources, episode)
    out = [keep * value for value in target_row]
    for source in sources:
        mapping, tau = source.mapping, source_tau(source, episode)
        codes = []
        for combo in mapping.state_combos:
            values = [n_cells if slot < 0 else observation[slot] for slot in combo]
            codes.append(pack_observation(values, n_cells))
        for action, row in enumerate(mapping.action_sources):
            matched = [
                (int(s), float(w)) for s, w in zip(row, mapping.action_weights[action], strict=True) if s >= 0
            ]
            if not matched:
                out[action] += tau * target_row[action]
                continue
            if source.use_max:
                value = max(float(source.q_table[code, s]) for code in codes for s, _ in matched)
            else:
                value = 0.0
                for code, combo_weight in zip(codes, mapping.state_weights, strict=True):
                    inner = 0.0
                    for s, weight in matched:
                        inner += weight * float(source.q_table[code, s])
                    value += float(combo_weight) * inner
            out[action] += tau * value
    return out


def reference_learn(
    task: TaskSpec,
    hunters: Sequence[HunterSetup],
    prey: AgentType,
    game: GameConfig,
    learning: LearningConfig,
    episodes: int,
    seed: int,
) -> LearningResult:
    """:func:`kcf.sim.learner.learn` in plain Python (slow: for tests and the benchmark's baseline)."""
    check_run(learning, episodes)
    rules = build_rules(task, [setup.agent for setup in hunters], prey, game)
    sources = check_sources(task, hunters, game, learning, episodes)
    n_states = task.n_states(game.grid_size)
    counts = [setup.agent.n_actions for setup in hunters]
    tables = [array("f", [learning.q0]) * (n_states * count) for count in counts]
    for table, initial in zip(tables, initial_tables(task, hunters, game), strict=True):
        if initial is not None:
            table[:] = array("f", initial.ravel().tobytes())
    rng = PySplitMix64(seed)
    env = PursuitGame(rules)
    steps_out = np.zeros(episodes, dtype=np.int64)
    capped = turns = 0
    started, started_cpu = time.perf_counter(), time.thread_time()
    for episode in range(episodes):
        steps, captured, episode_turns = _episode(env, tables, counts, sources, learning, rng, episode)
        steps_out[episode] = steps
        turns += episode_turns
        capped += not captured
    elapsed, cpu = time.perf_counter() - started, time.thread_time() - started_cpu
    q_tables = [
        np.frombuffer(t, dtype=np.float32).reshape(n_states, c).copy()
        for t, c in zip(tables, counts, strict=True)
    ]
    return LearningResult(steps_out, capped, q_tables, elapsed, turns, cpu)


def _episode(env, tables, counts, sources, learning, rng, episode) -> tuple[int, bool, int]:  # noqa: ANN001
    """Episode ``episode`` (0-based: the τ of a schedule); returns (steps, captured, hunter turns)."""
    rules = env.rules
    env.reset()
    previous: list[int | None] = [None] * rules.n_hunters
    steps = turns = 0
    captured = False
    while steps < rules.step_cap and not captured:
        steps += 1
        for hunter in range(rules.n_hunters):
            previous[hunter] = _turn(
                env, hunter, tables[hunter], counts[hunter], sources[hunter], previous[hunter], learning, rng,
                episode,
            )  # fmt: skip
            turns += 1
            if rules.capture_each_move and env.captured():
                captured = True
                break
        if not captured:
            env.move(rules.prey_index, env.prey_action(rng.uniform))
            captured = env.captured()
    if captured:
        for hunter, index in enumerate(previous):
            if index is not None:
                tables[hunter][index] = q_update(tables[hunter][index], learning.reward, learning.alpha)
    return steps, captured, turns


def _turn(env, hunter, table, count, sources, previous, learning, rng, episode) -> int:  # noqa: ANN001
    """One hunter turn: observe, update the previous pair with reward 0, select on Q_j, move."""
    observation = env.observation(hunter)
    row = pack_observation(observation, env.rules.n_cells) * count
    target_row = list(table[row : row + count])
    if previous is not None:
        table[previous] = q_update(table[previous], learning.gamma * max(target_row), learning.alpha)
        target_row = list(table[row : row + count])
    n_cells = env.rules.n_cells
    values = blend_values(target_row, observation, sources, n_cells, episode) if sources else target_row
    action = boltzmann_choice(values, learning.temperature, rng.uniform())
    env.move(hunter, action)
    return row + action
