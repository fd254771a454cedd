"""Where kcf finds its shipped ontologies, queries and experiments.

They live at the project root (``ontologies/``, ``queries/``, ``experiments/``), beside the ``kcf`` package,
and are found relative to it; every library function that reads them also takes an explicit path.
"""

from __future__ import annotations

from pathlib import Path

PROJECT_ROOT = Path(__file__).resolve().parent.parent
ONTOLOGY_DIR = PROJECT_ROOT / "ontologies"
QUERY_DIR = PROJECT_ROOT / "queries"
EXPERIMENT_DIR = PROJECT_ROOT / "experiments"
