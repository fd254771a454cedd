"""An action mapping found from learned values instead of the ontology, in the spirit of MASTER.

Taylor and Stone's MASTER (*Transfer learning via inter-task mappings*, 2007) tries candidate inter-task
mappings and keeps the one under which the source task's learned values best predict the target's. kcf's
baseline does this for the action side χ_A: each target action maps to the **one** source action whose
Q-values agree best with its own, by the smallest mean squared difference

    d(a, b) = mean over shared states s of (A_t(s, a) - A_src(s, b))^2,  T(s, b) = Σ_c w_c Q_src(χ_S^c(s), b)

where Q_t is the target's table after a short run without transfer, Q_src the source table, χ_S^c the
mapping's state combos (as eq. 8 reads the source: the target observation's slots packed into the source's
state code, :func:`kcf.sim.game.pack_observation`), and A the :func:`advantages` of Q_t and of T: each
state's values minus their mean over the actions, at a common scale. The raw values are not compared: a
short target run has learned far smaller values than the source, and every target action would then map to
the source action with the smallest values. A *shared* state is one that both tables have learned
something about: its target row and its source row(s) differ from the initial value ``q0``. The state side
χ_S is kept as given (the slot correspondence of the task), so only the action mapping comes from data. The
result is a :class:`kcf.model.Mapping` with the same kind of index arrays as the ontology's: the kernel
takes it unchanged.

>>> import numpy as np
>>> target = np.array([[1.0, 5.0], [2.0, 7.0]])
>>> source = target[:, ::-1]  # the source lists the same actions in the other order
>>> distances, shared = action_distances(target, source, np.array([[0]]), np.array([1.0]), 2, (0.0, 0.0), 1)
>>> best_sources(distances).tolist(), shared
([1, 0], 2)
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from kcf.errors import MappingError
from kcf.model import AgentType, Mapping, Match

FOUND_AT = "learned values"
"""What a data-found row shows where an ontology row shows its meeting class."""


def slot_values(codes: NDArray[np.int64], n_slots: int, n_cells: int) -> NDArray[np.int64]:
    """The slot values of packed state codes (the inverse of :func:`kcf.sim.game.pack_observation`), shape
    (len(codes), n_slots): the self cell, then every other slot in 0..n_cells (n_cells: not seen)."""
    values = np.empty((len(codes), n_slots), dtype=np.int64)
    rest = codes.copy()
    for slot in range(n_slots - 1, 0, -1):
        values[:, slot] = rest % (n_cells + 1)
        rest //= n_cells + 1
    values[:, 0] = rest
    return values


def source_codes(values: NDArray[np.int64], combos: NDArray[np.int32], n_cells: int) -> NDArray[np.int64]:
    """For target slot values (one row per state), the source state code of every combo: shape
    (len(values), n_combos)."""
    codes = np.zeros((len(values), len(combos)), dtype=np.int64)
    for number, combo in enumerate(combos):
        code = values[:, combo[0]].copy()
        for slot in combo[1:]:
            code = code * (n_cells + 1) + (values[:, slot] if slot >= 0 else n_cells)
        codes[:, number] = code
    return codes


def action_distances(
    target_q: NDArray[np.floating],
    source_q: NDArray[np.floating],
    combos: NDArray[np.int32],
    combo_weights: NDArray[np.float64],
    n_cells: int,
    q0: tuple[float, float],
    n_slots: int,
) -> tuple[NDArray[np.float64], int]:
    """The mean squared difference of every (target action, source action) pair over the shared states,
    shape (n target actions, n source actions), and how many states are shared. ``q0``: the initial value
    of the target's and of the source's table; ``n_slots``: the target task's slots (a target state code
    packs that many values).

    Raises:
        MappingError: no state is shared (the target run was too short to learn anything the source knows).
    """
    visited = np.flatnonzero((target_q != q0[0]).any(axis=1))
    values = slot_values(visited.astype(np.int64), n_slots, n_cells)
    codes = source_codes(values, combos, n_cells)
    known = (source_q[codes] != q0[1]).any(axis=(1, 2))
    if not known.any():
        raise MappingError(
            f"no state is learned in both tables ({len(visited)} target states learned): the values cannot "
            "be compared; give the target's short run more episodes",
            element="data mapping",
        )
    rows, codes = visited[known], codes[known]
    source_values = advantages(np.einsum("c,scb->sb", combo_weights, source_q[codes].astype(np.float64)))
    target_values = advantages(target_q[rows].astype(np.float64))
    # mean of (t - s)^2 = mean t^2 + mean s^2 - 2 mean t s, without the (states, a, b) array of differences
    cross = target_values.T @ source_values / len(rows)
    squares = (target_values**2).mean(axis=0)[:, None] + (source_values**2).mean(axis=0)[None, :]
    return np.maximum(squares - 2 * cross, 0.0), int(len(rows))


def advantages(values: NDArray[np.float64]) -> NDArray[np.float64]:
    """Each row's values minus their mean over the actions (which actions are better than the others in a
    state), then each column standardised over the rows (mean 0, root mean square 1; a constant column
    stays 0): the mean squared difference of two such columns is 2 (1 - their correlation).

    >>> advantages(np.array([[1.0, 3.0], [10.0, 10.0]])).tolist()
    [[-1.0, 1.0], [1.0, -1.0]]
    """
    centered = values - values.mean(axis=1, keepdims=True)
    centered = centered - centered.mean(axis=0, keepdims=True)
    scale = np.sqrt((centered**2).mean(axis=0, keepdims=True))
    return np.divide(centered, scale, out=np.zeros_like(centered), where=scale > 0)


def best_sources(distances: NDArray[np.float64]) -> NDArray[np.int32]:
    """Each target action's source action with the smallest distance (ties: the lowest index)."""
    return np.argmin(distances, axis=1).astype(np.int32)


def task_slots(n_states: int, n_cells: int) -> int:
    """The number of slots of a task whose state codes number ``n_states`` on ``n_cells`` cells.

    >>> task_slots(49 * 50 * 50, 49), task_slots(49, 49)
    (3, 1)
    """
    slots, size = 1, n_cells
    while size < n_states:
        slots, size = slots + 1, size * (n_cells + 1)
    if size != n_states:
        raise MappingError(f"{n_states} states are no task's on {n_cells} cells", element="data mapping")
    return slots


def value_mapping(
    mapping: Mapping,
    agents: tuple[AgentType, AgentType],
    target_q: NDArray[np.floating],
    source_q: NDArray[np.floating],
    n_cells: int,
    q0: tuple[float, float],
) -> Mapping:
    """``mapping`` with its action side found from the learned values: each action of the target agent
    (``agents``: source, target) maps to its :func:`best_sources` action with weight 1; the state side
    (combos and slot rows) is kept."""
    combos, weights = mapping.state_combos, mapping.state_weights
    n_slots = task_slots(int(target_q.shape[0]), n_cells)
    distances, _ = action_distances(target_q, source_q, combos, weights, n_cells, q0, n_slots)
    chosen = best_sources(distances)
    names = [action.name for action in agents[0].actions]
    found = [f"{FOUND_AT} (MSD {distances[number, source]:.4g})" for number, source in enumerate(chosen)]
    matches = tuple(
        Match(action.name, (names[source],), (at,), None, (1.0,))
        for action, source, at in zip(agents[1].actions, chosen, found, strict=True)
    )
    return replace(
        mapping,
        action_matches=matches,
        action_sources=chosen.reshape(-1, 1).copy(),
        action_weights=np.ones((len(chosen), 1), dtype=np.float64),
        warnings=(),
    )
