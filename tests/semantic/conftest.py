"""Fixtures of the semantic-stage tests: an editable copy of the shipped ontologies (``copy``, edited with
:func:`edit_turtle`), and the shipped ontologies as Protégé saves them in each format.

``protege_folders`` runs the OWL API once a session (``kcf.validate.protege.round_trip`` with ``fmt="all"``:
Turtle, RDF/XML and OWL/XML, as Protégé's File > Save As writes them) and builds from that one save every
folder a Protégé user may end up with (see :data:`FOLDERS`). Read only: a test that edits one copies it.
"""

from __future__ import annotations

import shutil
from collections.abc import Iterable
from pathlib import Path

import pytest

from kcf.paths import ONTOLOGY_DIR

#: The folders ``protege_folders`` holds, each a complete ontology folder with its catalog.
FOLDERS = ("rdfxml", "rdfxml-under-ttl-names", "owlxml", "mixed")

#: The mixed folder: which saved copy each shipped file comes from, and the name it gets (agents: OWL/XML
#: under a ``.ttl`` name, so the mix has a file whose name and content disagree too).
MIXED = {
    "kcf.ttl": ("rdfxml", "kcf.owl"),
    "core.ttl": ("turtle", "core.ttl"),
    "actions.ttl": ("rdfxml", "actions.rdf"),
    "states.ttl": ("owlxml", "states.owx"),
    "agents.ttl": ("owlxml", "agents.ttl"),
}
SAVED_SUFFIX = {"turtle": ".ttl", "rdfxml": ".owl", "owlxml": ".owx"}


@pytest.fixture
def copy(tmp_path: Path) -> Path:
    """A copy of the shipped ontology folder, to edit."""
    target = tmp_path / "ontologies"
    shutil.copytree(ONTOLOGY_DIR, target)
    return target


def edit_turtle(path: Path, add: Iterable[tuple] = (), remove: Iterable[tuple] = ()) -> None:
    """Remove, then add triples to the Turtle file ``path`` (a ``None`` in a removed triple matches any
    term), and write it back."""
    from rdflib import Graph

    graph = Graph().parse(path, format="turtle")
    for triple in remove:
        graph.remove(triple)
    for triple in add:
        graph.add(triple)
    graph.serialize(path, format="turtle")


@pytest.fixture(scope="session")
def protege_folders(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Folder name (:data:`FOLDERS`) -> the shipped ontologies saved that way by the OWL API."""
    from kcf.validate.protege import round_trip, write_catalog

    saved = tmp_path_factory.mktemp("protege-saved")
    round_trip(ONTOLOGY_DIR, saved, "all")
    folders = {"rdfxml": saved / "rdfxml", "owlxml": saved / "owlxml"}
    catalog = ONTOLOGY_DIR / "catalog-v001.xml"
    under_ttl = tmp_path_factory.mktemp("rdfxml-under-ttl-names")
    for path in sorted(ONTOLOGY_DIR.glob("*.ttl")):
        copy = saved / "rdfxml" / f"{path.stem}.owl"
        if copy.is_file():
            shutil.copyfile(copy, under_ttl / path.name)
    shutil.copyfile(catalog, under_ttl / catalog.name)  # the names did not change: the catalog neither
    folders["rdfxml-under-ttl-names"] = under_ttl
    mixed = tmp_path_factory.mktemp("mixed")
    renamed = {}
    for name, (syntax, new_name) in MIXED.items():
        folder = saved / syntax if syntax != "turtle" else saved
        source = folder / f"{Path(name).stem}{SAVED_SUFFIX[syntax]}"
        shutil.copyfile(source, mixed / new_name)
        renamed[(ONTOLOGY_DIR / name).resolve()] = mixed / new_name
    write_catalog(catalog, mixed / catalog.name, renamed)
    folders["mixed"] = mixed
    return folders
