"""Fixtures of the experiment tests."""

from __future__ import annotations

import os

import pytest


@pytest.fixture
def umask_022():
    """The usual umask (group and others may read), whatever the test process was started with."""
    previous = os.umask(0o022)
    yield
    os.umask(previous)
