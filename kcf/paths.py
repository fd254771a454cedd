"""Where kcf finds its shipped ontologies, queries, experiments and Java tool sources.

They are package data of ``kcf``, in ``kcf/_shipped/<name>/``, found with :mod:`importlib.resources`, so an
installed wheel reads its own copy wherever it is installed. In the source tree each ``kcf/_shipped/<name>``
is a symbolic link to the project-root folder of that name (``ontologies/``, ``queries/``, ``experiments/``,
``tools/``): the files exist once, at the root where users edit them, and building the wheel copies them in.
A checkout, an editable install and a wheel all find them the same way. Every library function that reads
them also takes an explicit path, for a user's own folders.

>>> (ONTOLOGY_DIR / "kcf.ttl").is_file() and (QUERY_DIR / "prefixes.rq").is_file()
True
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

SHIPPED = "_shipped"
"""The folder of ``kcf`` that holds the shipped data."""


def shipped_folder(name: str) -> Path:
    """The shipped folder ``name`` (``ontologies``, ``queries``, ``experiments`` or ``tools``), resolved.

    Raises:
        ImportError: kcf is imported from an archive (a zip file): the shipped folders are listed, read
            through catalogs and handed to Java, so they must be folders on disk (``pip install`` makes them).
    """
    folder = resources.files("kcf").joinpath(SHIPPED, name)
    if not isinstance(folder, Path):
        raise ImportError(f"kcf's shipped {name}/ is not a folder on disk ({folder}); install kcf with pip")
    return folder.resolve()


ONTOLOGY_DIR = shipped_folder("ontologies")
QUERY_DIR = shipped_folder("queries")
EXPERIMENT_DIR = shipped_folder("experiments")
TOOLS_DIR = shipped_folder("tools")
"""The Java sources of ``kcf validate`` and ``kcf roundtrip`` (:mod:`kcf.validate.java`)."""

PROJECT_ROOT = Path(__file__).resolve().parent.parent
"""The folder holding the ``kcf`` package: the project root in a checkout (tests run from there), but
``site-packages`` in an installed wheel, so library code never reads data relative to it."""
