"""What the compiled kernel reads and writes, as named structures of numpy arrays and scalars.

:mod:`kcf.sim.packing` fills them once per learning run; :mod:`kcf.sim.kernel` takes them as arguments.
Each is a ``NamedTuple``: numba passes one as a single argument and resolves every field access when it
compiles, so ``game.grid_size`` costs what an index into an array of rules did. The per-agent, per-action
and per-source numbers are small integer tables whose columns are named by the constants below
(``game.agents[hunter, SIGHT_RADIUS]``): one array per table, not one per column, keeps the arrays the
compiled loop holds as few as they were before the names (each is a pointer and its shape).
The structures split by who owns them (independent learners interleaved in one loop share the first
two, :class:`LaneGroup`):

- :class:`GameArrays`, :class:`LearningParams`, :class:`TransferArrays`: read only for the whole run;
- :class:`LearnerState`: what one learner changes (Q-tables, previous pairs, RNG, learning curve, and the
  clock saying where in its run it stands);
- :class:`Board`: where the agents stand in the current episode;
- :class:`Scratch`: work space of one turn, written before it is read;
- :class:`LaneGroup`: the same six for several learners stacked, so that :func:`kcf.sim.kernel.run_lanes`
  can advance independent learners in turn.

Agents are indexed hunters first (in acting order), then the prey (index ``n_hunters``). Integer arrays are
int64, weights float64, Q-values float32.

numba's on-disk cache is keyed on the kernel's source file, and the constants are compiled in:
importing :mod:`kcf.sim.kernel` gives it the newest time stamp of this file and the other modules it
inlines, so an edit here recompiles it.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

Ints = NDArray[np.int64]
Floats = NDArray[np.float64]

AGENT_COLUMNS = 3  # of GameArrays.agents
N_ACTIONS, SIGHT_METRIC, SIGHT_RADIUS = range(AGENT_COLUMNS)
MOVE_PLANES = 5  # of GameArrays.moves, indexed (plane, agent, action)
DX, DY, PATH_STEPS, UNIT_DX, UNIT_DY = range(MOVE_PLANES)
SOURCE_COLUMNS = 6  # of TransferArrays.sources
TABLE_OFFSET, ROW_LENGTH, N_SOURCE_SLOTS, N_COMBOS, USE_MAX, SCHEDULED = range(SOURCE_COLUMNS)
CLOCK_FIELDS = 6  # of LearnerState.clock
EPISODE, ROUND, HUNTER, ROW, TURNS, CAPPED = range(CLOCK_FIELDS)


class GameArrays(NamedTuple):
    """The rules of :class:`kcf.sim.game.Rules`, as the kernel reads them.

    Attributes:
        grid_size: N; a cell is ``x * N + y``, "not seen" ``N * N``.
        n_hunters: the hunters are agents ``0 .. n_hunters - 1``, the prey is agent ``n_hunters``.
        n_slots: observation slots of the task (slot 0 = the hunter itself).
        adjacency: 4 or 8, the capture neighbourhood.
        capture_each_move: test capture after every move instead of at the end of the round.
        prey_flees: the prey's policy is ``flee`` (else ``random``).
        prey_choose_free: a fleeing prey only considers moves that would succeed.
        all_or_nothing: a multi-cell straight move fails whole if any cell on its way is blocked.
        step_cap: an episode that reaches this many steps ends uncaptured.
        prey_flee_probability: the probability that a prey that sees a hunter flees.
        agents: ``(n_agents, AGENT_COLUMNS)``: per agent ``N_ACTIONS``, ``SIGHT_METRIC``
            (:data:`kcf.vocabulary.SIGHT_METRIC_CODES`) and ``SIGHT_RADIUS``.
        moves: ``(MOVE_PLANES, n_agents, max_actions)``: per agent and action ``DX``, ``DY`` (the
            displacement), ``PATH_STEPS`` (the unit steps of a straight move, taken one by one: 1 for a
            jump, 0 for stop; :attr:`kcf.model.ActionSpec.path_steps`) and ``UNIT_DX``, ``UNIT_DY`` (one
            such step; the whole move for a jump).
        slot_agents: ``(n_hunters, n_slots)``: the agent each hunter observes in each slot.
        starts: ``(n_agents, 2)``: the start cell (x, y) of each agent.
    """

    grid_size: int
    n_hunters: int
    n_slots: int
    adjacency: int
    capture_each_move: bool
    prey_flees: bool
    prey_choose_free: bool
    all_or_nothing: bool
    step_cap: int
    prey_flee_probability: float
    agents: Ints
    moves: Ints
    slot_agents: Ints
    starts: Ints


class LearningParams(NamedTuple):
    """Eq. 1-3's parameters of :class:`kcf.config.rules.LearningConfig`.

    Attributes:
        alpha: learning rate α.
        gamma: discount γ.
        reward: the reward r at capture.
        inverse_temperature: ``1 / T`` (a multiplication instead of a division in every selection).
    """

    alpha: float
    gamma: float
    reward: float
    inverse_temperature: float


class TransferArrays(NamedTuple):
    """The eq. 8 tables of every hunter's sources, numbered ``k`` hunter by hunter.

    With no source at all the per-source arrays hold one unused row, so that their shapes are never empty.

    Attributes:
        first_source: ``(n_hunters + 1,)``: hunter ``h`` reads sources ``first_source[h] <= k <
            first_source[h + 1]``.
        tau: per source, τ_k (a constant; see ``SCHEDULED``).
        schedule: τ of every episode of the run for the sources whose ``SCHEDULED`` column is 1
            (``learning.tau`` as a schedule, :mod:`kcf.config.schedule`); one unused value when none is.
        sources: ``(n_sources, SOURCE_COLUMNS)``: per source ``TABLE_OFFSET`` (where its Q-table starts in
            ``source_q``), ``ROW_LENGTH`` (its number of actions), ``N_SOURCE_SLOTS``, ``N_COMBOS`` (state
            combos), ``USE_MAX`` (1: aggregate by the max, 0: by the weighted mean) and ``SCHEDULED`` (1: its
            τ in episode ``e`` is ``schedule[e]``, 0: ``tau[k]``). A hunter's own weight ``1 - Σ τ_k`` is
            summed in the loop, as :func:`kcf.sim.packing.keep_weight` sums it.
        source_q: every source's Q-table, flat float32 (row-major).
        combos: ``(n_sources, max_combos, max_slots)``: the target slot that fills each source slot (-1:
            "not seen").
        combo_weights: ``(n_sources, max_combos)``: the weight of each combo.
        action_sources: ``(n_sources, max_actions, max_matches)``: the source actions matched to each target
            action (-1 ends the list; a first -1 means none).
        action_weights: the weight of each of those matches.
    """

    first_source: Ints
    tau: Floats
    schedule: Floats
    sources: Ints
    source_q: NDArray[np.float32]
    combos: Ints
    combo_weights: Floats
    action_sources: Ints
    action_weights: Floats


class LearnerState(NamedTuple):
    """What one learner changes as it runs (all updated in place).

    Attributes:
        q: every hunter's Q-table, flat float32; hunter ``h``'s is row-major ``(n_states, n_actions[h])``
            from ``q_offset[h]``.
        q_offset: per hunter, where its table starts in ``q``.
        previous: per hunter, the index in ``q`` of its last (state, action) pair this episode (-1: none).
        rng: the SplitMix64 state (:mod:`kcf.sim.rng`).
        steps: the steps of every episode, filled episode by episode; its length is the episode budget.
        clock: ``(CLOCK_FIELDS,)``, where the run stands between two agent-steps: ``EPISODE`` (the current
            episode), ``ROUND`` (its rounds begun), ``HUNTER`` (the next to act), ``ROW`` (the index in
            ``q`` of that hunter's row for its current observation), ``TURNS`` (agent-steps played) and
            ``CAPPED`` (episodes ended by the step cap). The kernel sets it at the start of a run.
    """

    q: NDArray[np.float32]
    q_offset: Ints
    previous: Ints
    rng: NDArray[np.uint64]
    steps: Ints
    clock: Ints


class Board(NamedTuple):
    """The agents on the grid in the current episode.

    Attributes:
        positions: ``(n_agents, 2)``: the cell (x, y) of each agent.
        occupant: per cell ``x * N + y``, the agent standing there plus one (0: free).
    """

    positions: Ints
    occupant: Ints


class Scratch(NamedTuple):
    """Work space of one turn (allocated once: nothing is allocated in the loop).

    Attributes:
        observation: the slot values of the observation of the hunter to act next (kept from the end of
            one agent-step to the start of the next).
        seen: the hunters the prey sees.
        candidates: the prey's candidate actions.
        distances: their squared distance to the nearest seen hunter.
        bases: per state combo of one source, the flat index of its row in ``source_q``.
        values: the values Boltzmann selection draws from (``Q_t`` or eq. 8's ``Q_j``).
        weights: their Boltzmann weights.
    """

    observation: Ints
    seen: Ints
    candidates: Ints
    distances: Ints
    bases: Ints
    values: Floats
    weights: Floats


class LaneGroup(NamedTuple):
    """Several learning runs of the same rules and learning parameters, stacked for
    :func:`kcf.sim.kernel.run_lanes` (:func:`kcf.sim.packing.pack_lanes` fills it).

    Lane ``i`` sees the structures of one run as views (nothing is copied in the loop): every array of
    ``transfer``, ``board``, ``state.q_offset``, ``state.previous``, ``state.clock`` and
    ``scratch.observation`` has a leading lane axis (the transfer tables padded to common shapes);
    ``state.rng`` holds one generator per lane; ``state.q``, ``state.steps`` and ``transfer.source_q`` are
    the lanes' arrays end to end, lane ``i``'s from ``q_start[i]`` (``steps_start``, ``source_start``) to
    the next lane's start. The rest of ``scratch`` is shared: it is written before it is read in a turn.
    """

    game: GameArrays
    learning: LearningParams
    transfer: TransferArrays
    state: LearnerState
    board: Board
    scratch: Scratch
    q_start: Ints
    steps_start: Ints
    source_start: Ints
