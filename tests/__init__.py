"""The kcf test suite; its folders mirror the packages of ``kcf/`` (``tests/sim/`` tests ``kcf/sim/``, ...).

``tests/commands/`` holds the command-line tests, run in-process through :func:`kcf.cli.main`; ``tests/data/``
holds the hand-written golden and broken fixtures, found by glob.
"""

import os
import shutil
from pathlib import Path

import pytest

#: The fixture folder: ``oitm/*.json`` (hand-written mapping tables) and ``broken/*/`` (the validate corpus).
TEST_DATA = Path(__file__).resolve().parent / "data"

#: Skips a test without Java: the Protégé round trip (``kcf roundtrip``) runs the OWL API in a JVM.
NEEDS_OWL_API = pytest.mark.skipif(
    shutil.which("java") is None or shutil.which("javac") is None,
    reason="no Java (java/javac): the Protégé round trip runs the OWL API "
    "(apt-get install default-jdk-headless libowlapi-java)",
)


def subprocess_environment(**variables: str) -> dict[str, str]:
    """The environment of a Python subprocess started by a test: this checkout's ``kcf`` first on PYTHONPATH
    (the in-process tests import it from here, whatever is installed), and ``variables`` on top."""
    root = str(Path(__file__).resolve().parent.parent)
    path = os.pathsep.join([root, *filter(None, [os.environ.get("PYTHONPATH")])])
    return {**os.environ, "PYTHONPATH": path, **variables}
