"""The command-line tests run ``kcf.cli.main(argv)`` in-process; the commands get the session's knowledge
bases of the shipped ontologies instead of reasoning over them again for every command."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from kcf.paths import ONTOLOGY_DIR

#: The note every command prints for :func:`misnamed_folder`.
MISNAMED_NOTE = "agents.ttl holds RDF/XML, not the Turtle its name suggests"


@pytest.fixture(autouse=True)
def _commands_share_the_session_knowledge(shared_kb_loader):
    return shared_kb_loader


@pytest.fixture
def misnamed_folder(tmp_path: Path) -> Path:
    """A copy of the shipped ontologies whose agents.ttl holds RDF/XML (as Protégé's File > Save As >
    RDF/XML writes it under the old name): it loads, with a note."""
    from rdflib import Graph

    folder = Path(shutil.copytree(ONTOLOGY_DIR, tmp_path / "ontologies"))
    agents = folder / "agents.ttl"
    agents.write_text(Graph().parse(agents, format="turtle").serialize(format="xml"), encoding="utf-8")
    return folder
