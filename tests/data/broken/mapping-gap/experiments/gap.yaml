# hunter 1 reuses the knowledge of a hunter 2 that has no stop action: hunter 1's stop (act:Stay)
# shares no class below kcf:Action with any hunter 2 action.
name: gap
source: source_2v1.yaml
target:
  task: 2v1
  hunters: [hunter1, hunter2]
transfer:
  - {target: 0, source: 1}   # hunter1 <- hunter2
episodes: 10
window: 5
seeds: 1
ontology: ../ontologies
allow_gaps: false
