"""Stage 3, sim: the pursuit game (readable rules), the compiled learning kernel and the learner around it.

Only plain data from :mod:`kcf.model` and numpy arrays come in: this stage never reads an ontology.
:mod:`kcf.sim.game` is the executable specification, :mod:`kcf.sim.kernel` the compiled loop,
:mod:`kcf.sim.reference` a pure-Python learner that agrees with it bit for bit.
"""

from kcf.sim.game import PursuitGame, Rules, build_rules
from kcf.sim.learner import LearningResult, learn
from kcf.sim.qtable import load_q_table, save_q_table
from kcf.sim.transfer import CheckedSource, HunterSetup, TransferSource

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
