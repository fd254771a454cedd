# source task: 2 vs. 1 with hunter 1 and hunter 2
name: source_2v1
task: 2v1
hunters: [hunter1, hunter2]
prey: prey
