"""``kcf.sim.valuemap``: the action mapping found from learned values recovers answers known by design."""

from __future__ import annotations

import numpy as np
import pytest

from kcf.errors import MappingError
from kcf.sim.game import pack_observation
from kcf.sim.valuemap import action_distances, best_sources, slot_values, source_codes, value_mapping
from tests.sim.sim_specs import COMBOS_3V1_TO_2V1, H1_TO_H2, agent, mapping

N_CELLS = 4  # a 2x2 grid: 4 * 5 * 5 = 100 states in 2 vs. 1


def test_slot_values_invert_the_packing():
    observations = [[3, 4, 0], [0, 0, 0], [2, 1, 4]]
    codes = np.array([pack_observation(obs, N_CELLS) for obs in observations], dtype=np.int64)
    assert slot_values(codes, 3, N_CELLS).tolist() == observations
    # a 3 vs. 1 observation read as the 2 vs. 1 source's, by the combo (self, third hunter, prey)
    values = np.array([[1, 2, 3, 4]], dtype=np.int64)
    codes = source_codes(values, np.array(COMBOS_3V1_TO_2V1, dtype=np.int32), N_CELLS)
    assert codes.tolist() == [[pack_observation([1, 2, 4], N_CELLS), pack_observation([1, 3, 4], N_CELLS)]]


def test_a_source_listing_the_same_values_in_another_order_is_mapped_back():
    """Hunter 1's source table is hunter 2's values with the columns permuted: the search must find, for
    each of hunter 2's actions, the source column that holds its values."""
    rng = np.random.default_rng(7)
    target = rng.normal(size=(100, 5)).astype(np.float32)
    permutation = [3, 0, 4, 1, 2]  # source column b holds target action permutation[b]
    source = target[:, permutation] + rng.normal(scale=0.01, size=(100, 5)).astype(np.float32)
    ontology = mapping("hunter1", "hunter2", H1_TO_H2)
    found = value_mapping(ontology, (agent("hunter1"), agent("hunter2")), target, source, N_CELLS, (0.0, 0.0))
    # target action a is held by the source column b with permutation[b] == a
    assert found.action_sources[:, 0].tolist() == [1, 3, 4, 0, 2]
    assert found.action_weights.tolist() == [[1.0]] * 5
    assert [m.sources for m in found.action_matches] == [
        ("hunter1_back",), ("hunter1_left",), ("hunter1_stop",), ("hunter1_front",), ("hunter1_right",)
    ]
    assert [m.target for m in found.action_matches][0] == "hunter2_upper_right"
    assert np.array_equal(found.state_combos, ontology.state_combos)  # the state side is kept


def test_the_source_is_read_through_the_state_combos():
    """A 3 vs. 1 target on a 2 vs. 1 source: T(s, b) is the combos' mean, as eq. 8 reads it. A source whose
    column 1 is, at every source state, the value the target's action 0 has at the matching states is
    found, and the states only the target visited do not count."""
    n_target = N_CELLS * (N_CELLS + 1) ** 3
    codes = np.arange(n_target, dtype=np.int64)
    values = slot_values(codes, 4, N_CELLS)
    source = np.zeros((N_CELLS * (N_CELLS + 1) ** 2, 2))
    source[:, 1] = np.arange(len(source)) + 1.0  # the state's code: a value known at every source state
    source[:, 0] = 7.0
    combos = np.array(COMBOS_3V1_TO_2V1, dtype=np.int32)
    source_of = source_codes(values, combos, N_CELLS)
    target = np.zeros((n_target, 2))
    target[:, 0] = (source_of + 1.0).mean(axis=1)  # the mean of the two combos' source values
    target[:, 1] = 7.0
    distances, shared = action_distances(target, source, combos, np.array([0.5, 0.5]), N_CELLS, (0.0, 0.0), 4)
    assert best_sources(distances).tolist() == [1, 0] and shared == n_target
    assert distances[0, 1] == pytest.approx(0.0) and distances[1, 0] == pytest.approx(0.0)


def test_no_shared_state_is_an_error_naming_the_remedy():
    target = np.zeros((100, 5))
    target[3, 0] = 1.0
    with pytest.raises(MappingError, match="more episodes"):
        action_distances(target, np.zeros((100, 5)), np.array([[0, 1, 2]]), np.ones(1), N_CELLS, (0, 0), 3)
