"""The command-line tests run ``kcf.cli.main(argv)`` in-process; the commands get the session's knowledge
bases of the shipped ontologies instead of reasoning over them again for every command."""

from __future__ import annotations

import pytest


@pytest.fixture(autouse=True)
def _commands_share_the_session_knowledge(shared_kb_loader):
    return shared_kb_loader
