"""Shared fixtures: one knowledge base (the shipped ontologies closed under owlrl) for the whole session."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def kb():
    """The shipped ontologies closed under the default reasoner; read only, shared by every test."""
    from kcf.semantic import load_knowledge_base

    return load_knowledge_base()
