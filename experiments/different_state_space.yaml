# Table I, "Different state space": the 3 vs. 1 task, mapped onto the 2 vs. 1 source through the state
# ontology (both other hunters of a 3 vs. 1 hunter map onto the "second hunter" of the source).
name: different_state_space
description: "2 vs. 1 -> 3 vs. 1; hunter1 <- hunter1 (both), hunter2 <- hunter2"
paper_row: different_state_space
source: source_2v1.yaml
target:
  task: 3v1
  hunters: [hunter1, hunter1, hunter2]
transfer:
  - {target: 0, source: 0}   # first hunter1 <- hunter1
  - {target: 1, source: 0}   # second hunter1 <- hunter1
  - {target: 2, source: 1}   # hunter2 <- hunter2
learning: {alpha: 0.1, gamma: 0.99, reward: 1.0, temperature: 0.01, q0: 0.0, tau: 0.5}
episodes: 10000
seeds: 20
window: 100
game:
  preset: closest-levels   # the rule set closest to the paper's levels (docs/calibration.md); or calibrated, text
reasoner: owlrl
ontology: ../ontologies
allow_gaps: false
