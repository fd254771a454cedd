# Table I, "Heterogeneous": three different hunter types in 3 vs. 1, each reusing another type's knowledge
# through both the action and the state ontology.
name: heterogeneous
description: "2 vs. 1 -> 3 vs. 1; hunter1 <- hunter2, hunter2 <- hunter1, hunter3 <- hunter1"
paper_row: heterogeneous
source: source_2v1.yaml
target:
  task: 3v1
  hunters: [hunter1, hunter2, hunter3]
transfer:
  - {target: 0, source: 1}   # hunter1 <- hunter2
  - {target: 1, source: 0}   # hunter2 <- hunter1
  - {target: 2, source: 0}   # hunter3 <- hunter1
learning: {alpha: 0.1, gamma: 0.99, reward: 1.0, temperature: 0.01, q0: 0.0, tau: 0.5}
episodes: 10000
seeds: 20
window: 100
game:
  preset: closest-levels   # the rule set closest to the paper's levels (docs/calibration.md); or calibrated, text
reasoner: owlrl
ontology: ../ontologies
allow_gaps: false
