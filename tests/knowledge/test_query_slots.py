"""The /sparql runner's deadlines, in-process, with a stand-in repository whose query blocks until released
(no CPU burnt): a runaway query is answered 503 within twice a short time limit, a full house of slots too,
and a query that ends in time is answered. The real server's runaway test is in test_service.py."""

from __future__ import annotations

import json
import threading
import time

import pytest

from kcf.errors import QueryError
from kcf.knowledge.service import QUERY_MARGIN, QueryRunner, Refused


class BlockingRepository:
    """Answers ``ASK {}`` at once; any other query blocks until :attr:`release` is set (a runaway)."""

    def __init__(self) -> None:
        self.release = threading.Event()

    def query(self, text: str, *, timeout: float, bounded: bool) -> dict:
        if text == "bad":
            raise QueryError("not SPARQL")
        if text != "ASK {}":
            self.release.wait(60)
        return {"head": {}, "boolean": True}


def timed_refusal(runner: QueryRunner, query: str) -> tuple[Refused, float]:
    start = time.monotonic()
    with pytest.raises(Refused) as refused:
        runner.answer(query, None)
    return refused.value, time.monotonic() - start


@pytest.mark.parametrize("timeout", [0.1, 0.25])
def test_a_short_time_limit_gets_its_503s_within_twice_the_limit(timeout):
    repo = BlockingRepository()
    runner = QueryRunner(repo, timeout)  # type: ignore[arg-type]
    within_twice = 2 * timeout + 0.2  # twice the limit, and room for the thread switches of a busy machine
    try:
        assert json.loads(runner.answer("ASK {}", None).body) == {"head": {}, "boolean": True}
        for _ in range(2):  # each runaway holds a slot
            refused, elapsed = timed_refusal(runner, "SELECT (COUNT(*) AS ?n) {}")
            assert refused.status == 503 and "time limit" in refused.message
            assert 0.9 * timeout <= elapsed < within_twice  # not before the limit (a clock tick aside)
        refused, elapsed = timed_refusal(runner, "ASK {}")
        assert refused.status == 503 and "too many queries" in refused.message
        assert 0.9 * timeout <= elapsed < within_twice
    finally:
        repo.release.set()
    # the released threads give their slots back: the next query finds one within the margin
    assert json.loads(runner.answer("ASK {}", None).body)["boolean"] is True
    assert timed_refusal(runner, "bad")[0].status == 400


def test_the_margin_is_at_most_a_second_and_at_most_the_limit():
    repo = BlockingRepository()
    assert QueryRunner(repo, 10.0).margin == QUERY_MARGIN == 1.0  # type: ignore[arg-type]
    assert QueryRunner(repo, 0.3).margin == 0.3  # type: ignore[arg-type]
