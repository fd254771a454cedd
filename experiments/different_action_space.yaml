# Table I, "Different action space": new hunter types reuse knowledge through the action ontology.
name: different_action_space
description: "2 vs. 1 -> 2 vs. 1; hunter2 <- hunter1, hunter3 <- hunter2"
paper_row: different_action_space
source: source_2v1.yaml
target:
  task: 2v1
  hunters: [hunter2, hunter3]
transfer:
  - {target: 0, source: 0}   # hunter2 <- hunter1
  - {target: 1, source: 1}   # hunter3 <- hunter2
learning: {alpha: 0.1, gamma: 0.99, reward: 1.0, temperature: 0.01, q0: 0.0, tau: 0.5}
episodes: 10000
seeds: 20
window: 100
game:
  preset: closest-levels   # the rule set closest to the paper's levels (docs/calibration.md); or calibrated, text
reasoner: owlrl
ontology: ../ontologies
allow_gaps: false
