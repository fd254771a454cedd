"""The kcf test suite; its folders mirror the packages of ``kcf/`` (``tests/sim/`` tests ``kcf/sim/``, ...).

``tests/commands/`` holds the command-line tests, run in-process through :func:`kcf.cli.main`; ``tests/data/``
holds the hand-written golden and broken fixtures, found by glob.
"""

from pathlib import Path

#: The fixture folder: ``oitm/*.json`` (hand-written mapping tables) and ``broken/*/`` (the validate corpus).
TEST_DATA = Path(__file__).resolve().parent / "data"
