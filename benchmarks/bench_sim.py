"""Benchmark of the simulator: ``python benchmarks/bench_sim.py [--json] [--quick]`` (same as ``kcf bench``).

Prints agent-steps per second (one agent-step = one hunter's turn: observe, Q update, Boltzmann selection
with eq. 8 transfer, move) for 2v1, 2v1 with transfer, 3v1 and 3v1 with transfer from 2v1, the same
figure for the pure-Python reference learner (:mod:`kcf.sim.reference`, 2v1) and the ratio, the compile (or
cache-load) time and the peak RSS. The rates are per second of the learning thread's CPU time
(``wall_agent_steps_per_s`` in the JSON is per wall-clock second): on a shared machine the CPU figure is
the one that measures the code; note the load average (``uptime``) beside any figure you quote.
"""

from __future__ import annotations

import sys

from kcf.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", *sys.argv[1:]]))
