"""kcf: the knowledge co-creation framework (KCF) and hierarchical transfer learning (HTL).

Stages (one module each): config -> ontology/oitm (mappings from OWL + SPARQL) -> kernel (compiled
pursuit game + Q-learning + eq. 8 transfer) -> metrics -> report.  See README.md.
"""

__version__ = "0.1.0"
