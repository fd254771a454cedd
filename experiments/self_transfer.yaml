# Table I, "Self-transfer": the source task's own agents reuse their own knowledge in the same task.
# Confirms that the transferred knowledge is properly generated (Sec. IV-D).
name: self_transfer
description: "2 vs. 1 -> 2 vs. 1; hunter1 <- hunter1, hunter2 <- hunter2"
paper_row: self_transfer
source: source_2v1.yaml
target:
  task: 2v1
  hunters: [hunter1, hunter2]
# target = position in target.hunters, source = position in the source's hunters
transfer:
  - {target: 0, source: 0}   # hunter1 <- hunter1
  - {target: 1, source: 1}   # hunter2 <- hunter2
learning: {alpha: 0.1, gamma: 0.99, reward: 1.0, temperature: 0.01, q0: 0.0, tau: 0.5}
episodes: 10000
seeds: 20
window: 100
game:
  preset: closest-levels   # the rule set closest to the paper's levels (docs/calibration.md); or calibrated, text
reasoner: owlrl
ontology: ../ontologies
allow_gaps: false
