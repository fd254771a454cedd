# The shared source task of all four conditions (Table I, "Source task"): 2 vs. 1, hunter 1 and hunter 2.
# Every experiment that names this file reuses the same learned Q-tables: for a given seed, the source is
# learned once and kept in the knowledge store (runs/knowledge/), keyed by this config's content and the seed.
# Unset keys (episodes, learning, game) inherit the referring experiment's values.
name: source_2v1
task: 2v1
hunters: [hunter1, hunter2]
prey: prey
