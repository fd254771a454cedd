"""Wall time of a sweep: ``kcf sweep`` of the self-transfer condition over 5 values of τ × 20 seeds.

The target of issue 11: within 3 minutes on this 2-core machine (the file's budget: 10 000 episodes per arm,
sources of 10 000 episodes learned once per seed and shared by the 5 points). The sweep runs as a user runs
it, ``python -m kcf sweep ...`` in a fresh interpreter, into a temporary folder (nothing is reused); CPU
time of the child processes is printed beside the wall time, since other jobs on the machine slow the wall
clock down.

Run: .venv/bin/python benchmarks/bench_sweep.py [--seeds 20] [--episodes N] [--jobs 2] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TARGET_S = 180.0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--episodes", type=int, help="episodes per arm and source (default: the file's)")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--json", action="store_true", help="one JSON object instead of text")
    args = parser.parse_args()
    budget = ["--seeds", str(args.seeds), "--jobs", str(args.jobs), "--quiet"]
    if args.episodes:
        budget += ["--episodes", str(args.episodes), "--source-episodes", str(args.episodes)]
        budget += ["--window", str(min(100, args.episodes))]
    with tempfile.TemporaryDirectory() as folder:
        experiment, out = str(ROOT / "experiments" / "self_transfer.yaml"), str(Path(folder) / "sweep")
        argv = [sys.executable, "-m", "kcf", "sweep", experiment, "-m", "learning.tau=0.1,0.3,0.5,0.7,0.9",
                "--out", out, *budget]  # fmt: skip
        started = time.perf_counter()
        subprocess.run(argv, check=True, cwd=folder, env={**os.environ, "PYTHONPATH": str(ROOT)},
                       stdout=subprocess.DEVNULL)  # fmt: skip
        wall = time.perf_counter() - started
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    figures = {
        "points": 5, "seeds": args.seeds, "episodes": args.episodes or "file", "jobs": args.jobs,
        "wall_s": round(wall, 1), "cpu_s": round(usage.ru_utime + usage.ru_stime, 1), "target_s": TARGET_S,
    }  # fmt: skip
    if args.json:
        print(json.dumps(figures))
    else:
        print(f"kcf sweep, self_transfer, 5 points x {args.seeds} seeds, {args.jobs} jobs: "
              f"{figures['wall_s']} s wall, {figures['cpu_s']} s CPU (target {TARGET_S:.0f} s)")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
