"""Stage 3, sim: the pursuit game (readable rules), the compiled learning kernel and the learner around it.

Only plain data from :mod:`kcf.model` and numpy arrays come in: this stage never reads an ontology.
:mod:`kcf.sim.game` is the executable specification, :mod:`kcf.sim.kernel` the compiled loop,
:mod:`kcf.sim.reference` a pure-Python learner that agrees with it bit for bit. The names below are imported
on first use (:func:`kcf.lazy_export`): importing this package compiles nothing.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from kcf import lazy_export

if TYPE_CHECKING:
    from kcf.sim.game import PursuitGame, Rules, build_rules
    from kcf.sim.learner import LearningResult, learn
    from kcf.sim.qtable import load_q_table, save_q_table
    from kcf.sim.transfer import CheckedSource, HunterSetup, TransferSource

EXPORTS: dict[str, str] = {
    "PursuitGame": "kcf.sim.game",
    "Rules": "kcf.sim.game",
    "build_rules": "kcf.sim.game",
    "LearningResult": "kcf.sim.learner",
    "learn": "kcf.sim.learner",
    "load_q_table": "kcf.sim.qtable",
    "save_q_table": "kcf.sim.qtable",
    "CheckedSource": "kcf.sim.transfer",
    "HunterSetup": "kcf.sim.transfer",
    "TransferSource": "kcf.sim.transfer",
}
"""Public name -> the module defining it."""

__all__ = [
    "CheckedSource",
    "HunterSetup",
    "LearningResult",
    "PursuitGame",
    "Rules",
    "TransferSource",
    "build_rules",
    "learn",
    "load_q_table",
    "save_q_table",
]


def __getattr__(name: str) -> Any:
    return lazy_export(__name__, EXPORTS, name)
