"""Array packing: the game rules and the eq. 8 transfer setups as the integer and float arrays of the kernel.

Done once per learning run; :mod:`kcf.sim.kernel` sees only what these functions return.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from kcf.sim.game import Rules
from kcf.sim.transfer import CheckedSource
from kcf.vocabulary import SIGHT_METRIC_CODES


def pack_rules(rules: Rules) -> dict[str, Any]:
    """The integer arrays of the game rules for :func:`kcf.sim.kernel.run_learning`."""
    agents = rules.agents
    max_actions = max(agent.n_actions for agent in agents)
    moves = np.zeros((5, len(agents), max_actions), dtype=np.int64)
    for i, agent in enumerate(agents):
        for spec in agent.actions:
            moves[:, i, spec.index] = (spec.dx, spec.dy, spec.path_steps, *spec.unit_step)
    agents_int = np.array(
        [
            (a.n_actions, SIGHT_METRIC_CODES[metric], radius)
            for a, (metric, radius) in zip(agents, rules.sights, strict=True)
        ],
        dtype=np.int64,
    )
    game_int = np.array(
        [
            rules.grid_size,
            rules.n_hunters,
            rules.adjacency,
            rules.capture_each_move,
            rules.prey_policy == "flee",
            rules.prey_choose_free,
            rules.all_or_nothing,
            rules.step_cap,
            len(rules.task.slots),
        ],
        dtype=np.int64,
    )
    return {
        "agents_int": agents_int,
        "moves": moves,
        "slot_agents": np.array(rules.slot_agents, dtype=np.int64),
        "starts": np.array(rules.starts, dtype=np.int64),
        "game_int": game_int,
    }


def keep_weight(sources: Sequence[CheckedSource]) -> float:
    """The weight of the target's own value in eq. 8, ``1 - Σ τ_k`` over one hunter's sources (1 with none).

    The one place the τ are summed (in source order, from 0.0), so the kernel's packed weight and the
    reference's (:func:`kcf.sim.reference.blend_values`) are the same float.

    >>> keep_weight([])
    1.0
    """
    total = 0.0
    for source in sources:
        total += source.tau
    return 1.0 - total


def pack_transfer(sources: list[list[CheckedSource]], max_actions: int) -> tuple[NDArray[Any], ...]:
    """The eq. 8 arrays: per hunter its source range and 1 - Σ τ; per source offsets, τ, combos, χ_A."""
    flat = [source for per_hunter in sources for source in per_hunter]
    n_sources = max(len(flat), 1)
    max_combos = max([s.mapping.state_combos.shape[0] for s in flat] or [1])
    max_slots = max([s.mapping.n_source_slots for s in flat] or [1])
    max_matches = max([s.mapping.action_sources.shape[1] for s in flat] or [1])
    hunter_sources = np.zeros((len(sources), 2), dtype=np.int64)
    keep = np.ones(len(sources), dtype=np.float64)
    source_int = np.zeros((n_sources, 4), dtype=np.int64)
    source_float = np.zeros((n_sources, 2), dtype=np.float64)
    combos = np.full((n_sources, max_combos, max_slots), -1, dtype=np.int64)
    combo_w = np.zeros((n_sources, max_combos), dtype=np.float64)
    act_src = np.full((n_sources, max_actions, max_matches), -1, dtype=np.int64)
    act_w = np.zeros((n_sources, max_actions, max_matches), dtype=np.float64)
    offset = 0
    k = 0
    for hunter, per_hunter in enumerate(sources):
        hunter_sources[hunter] = (k, k + len(per_hunter))
        keep[hunter] = keep_weight(per_hunter)
        for source in per_hunter:
            mapping = source.mapping
            n_combos, n_slots = mapping.state_combos.shape
            source_int[k] = (offset, source.q_table.shape[1], n_slots, n_combos)
            source_float[k] = (source.tau, float(source.use_max))
            combos[k, :n_combos, :n_slots] = mapping.state_combos
            combo_w[k, :n_combos] = mapping.state_weights
            rows, matches = mapping.action_sources.shape
            act_src[k, :rows, :matches] = mapping.action_sources
            act_w[k, :rows, :matches] = mapping.action_weights
            offset += source.q_table.size
            k += 1
    src_q = np.concatenate([s.q_table.ravel() for s in flat]) if flat else np.zeros(1, dtype=np.float32)
    return (hunter_sources, keep, source_int, source_float, src_q, combos, combo_w, act_src, act_w)
