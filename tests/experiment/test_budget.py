"""How many runs a worker interleaves (kcf.experiment.budget.choose_lanes): from the table sizes and the
memory available, figures written from the state counts."""

from __future__ import annotations

from kcf.experiment.budget import LANE_MIN_TABLE_BYTES, MAX_LANES, PlanNeeds, choose_lanes, table_bytes
from kcf.paths import EXPERIMENT_DIR
from kcf.sim.memory import MARGIN_MIN_BYTES, Memory
from tests.experiment.runs import plan_of

GIB = 2**30


def test_large_tables_get_the_most_lanes_that_fit(kb):
    plan = plan_of(kb, EXPERIMENT_DIR / "heterogeneous.yaml")  # 3v1: 4 x 6 125 000 x 16 actions of tables
    assert table_bytes(plan.team, 7) == 4 * 49 * 50**3 * (5 + 5 + 6) >= LANE_MIN_TABLE_BYTES
    (plenty,) = choose_lanes([plan], jobs=2, available=Memory(64 * GIB, "a test"))
    assert plenty.lanes == MAX_LANES and f"at most {MAX_LANES}" in plenty.reason
    need, kept = PlanNeeds.of(plan).job, PlanNeeds.of(plan).kept
    room = Memory(MARGIN_MIN_BYTES + kept + 2 * 3 * need + need // 2, "a test")  # 3.5 runs per worker of 2
    (short,) = choose_lanes([plan], jobs=2, available=room, most=8)
    assert short.lanes == 3 and "2 at a time (--jobs 2)" in short.reason
    (none,) = choose_lanes([plan], jobs=2, available=Memory(0, "a test"))
    assert none.lanes == 1  # a single run is check_plans' to refuse


def test_small_tables_run_alone_unless_lanes_are_asked_for(kb):
    plan = plan_of(kb, EXPERIMENT_DIR / "self_transfer.yaml")  # 2v1: 4.7 MiB of tables
    (auto,) = choose_lanes([plan], jobs=2, available=Memory(64 * GIB, "a test"))
    assert auto.lanes == 1 and "4.7 MiB" in auto.reason
    (asked,) = choose_lanes([plan], jobs=2, available=Memory(64 * GIB, "a test"), most=6)
    assert asked.lanes == 6
