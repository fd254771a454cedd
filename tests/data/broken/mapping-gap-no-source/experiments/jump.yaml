# hunter 1 reuses hunter 2's knowledge; hunter 1's front move is now typed by act:Jump, a class outside the
# action hierarchy: it shares no class at all with hunter 2's actions.
name: jump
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
