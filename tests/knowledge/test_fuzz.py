"""schemathesis against a real ``kcf serve`` (the session's ``api_server``, which test_service uses too), from
the service's own OpenAPI document: no request it makes up gets a 5xx. Bounded: a few examples per operation,
no deadline (the machine is shared)."""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Iterator

import pytest

from tests.knowledge.conftest import SERVER_TOKEN as TOKEN

# schemathesis and hypothesis are imported by the test, not at collection: together they cost ~3 s of CPU
# at every collection, which the edit-test loop (-m "not slow" deselects this test) pays for nothing.

pytestmark = pytest.mark.slow  # the session's API server (shared with test_service), a hundred requests


@contextlib.contextmanager
def without_assertion_rewriting() -> Iterator[None]:
    """Imports in the block skip pytest's assertion rewriting. pytest rewrites every package of a distribution
    that declares a pytest plugin (schemathesis, hypothesis: ~300 modules), even with the plugin disabled
    (``-p no:schemathesis``), and with PYTHONDONTWRITEBYTECODE it caches nothing: about 3 s of CPU at each
    run for this test's imports. Their own asserts keep working; only their failure messages would differ.
    The test's own asserts are outside the blocks (and this module was rewritten when it was collected)."""
    hooks = [
        (at, finder)
        for at, finder in enumerate(sys.meta_path)
        if type(finder).__name__ == "AssertionRewritingHook"
    ]
    for _, finder in hooks:
        sys.meta_path.remove(finder)
    try:
        yield
    finally:
        for at, finder in hooks:
            sys.meta_path.insert(at, finder)


@pytest.fixture(scope="module")
def api_schema(api_server):
    with without_assertion_rewriting():  # schemathesis imports most of itself when it reads a schema
        schemathesis = pytest.importorskip("schemathesis")
        pytest.importorskip("hypothesis")
        return schemathesis.openapi.from_url(f"{api_server}/openapi.json")


def test_no_request_gets_a_server_error(api_schema):
    # Operation by operation (schemathesis' pytest loader fails on this pytest): examples drawn from the
    # operation's schema, sent with the token so that pushes reach the repository's checks.
    import schemathesis
    from hypothesis import HealthCheck, given, settings

    operations = [result.ok() for result in api_schema.get_all_operations()]
    assert len(operations) >= 8

    for operation in operations:

        @given(case=operation.as_strategy())
        @settings(max_examples=15, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True)
        def no_server_error(case):
            case.call_and_validate(
                headers={"Authorization": f"Bearer {TOKEN}"}, checks=[schemathesis.checks.not_a_server_error]
            )

        with without_assertion_rewriting():  # and more of itself, and of hypothesis, as the examples run
            no_server_error()
