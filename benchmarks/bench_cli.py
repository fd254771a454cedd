"""Latency of the ``kcf`` command line: subprocess wall times, best of N, cold and warm, beside a floor.

Each command runs as ``python -m kcf ...`` in a fresh interpreter (what a user waits for). *Cold* runs on an
empty cache folder (a new ``XDG_CACHE_HOME`` each time: the ontologies are loaded, reasoned over and the
cache entry written); *warm* runs on a folder one earlier run filled. ``--no-cache`` rows show a load without
the cache. The *floor* is ``python -c pass`` measured in the same run, interleaved with the commands: the
machine's speed varies 2-3x under load, so compare the ratio to the floor, not the seconds, across runs.
Targets (issue 10): ``--version`` and ``--help`` <= 0.3 s, warm ``agents`` and ``resolve`` <= 0.8 s.

Run: .venv/bin/python benchmarks/bench_cli.py [--repeats 5] [--cold-repeats 3] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

RESOLVE = ("resolve", "--source", "hunter1", "--target", "hunter3", "--source-task", "2v1",
           "--target-task", "3v1")
COMMANDS: dict[str, tuple[tuple[str, ...], float | None]] = {
    "kcf --version": (("--version",), 0.3),
    "kcf --help": (("--help",), 0.3),
    "kcf agents": (("agents",), 0.8),
    "kcf resolve": (RESOLVE, 0.8),
}
"""Name -> (arguments, target warm seconds)."""
CACHED = ("kcf agents", "kcf resolve")
"""The commands that use the cache (the others have no cold/warm difference)."""


def wall_time(argv: list[str], cache_home: Path) -> float:
    """Seconds one subprocess takes, output discarded; a failing command stops the benchmark."""
    environment = {**os.environ, "XDG_CACHE_HOME": str(cache_home)}
    start = time.perf_counter()
    done = subprocess.run(argv, env=environment, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    seconds = time.perf_counter() - start
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(argv)} failed ({done.returncode}): {done.stderr.decode()[-500:]}")
    return seconds


def measure(repeats: int, cold_repeats: int) -> dict[str, dict[str, float]]:
    """Best-of-N seconds: ``floor``, and per command ``warm``, ``cold`` and (cached commands) ``no_cache``."""
    kcf = [sys.executable, "-m", "kcf"]
    times: dict[str, dict[str, list[float]]] = {"floor": {"warm": []}}
    with tempfile.TemporaryDirectory() as root:
        warm_home = Path(root) / "warm"
        for arguments, _ in COMMANDS.values():  # fill the warm cache
            wall_time([*kcf, *arguments], warm_home)
        for run in range(max(repeats, cold_repeats)):
            for name, (arguments, _) in COMMANDS.items():
                row = times.setdefault(name, {})
                if run < repeats:
                    times["floor"]["warm"].append(wall_time([sys.executable, "-c", "pass"], warm_home))
                    row.setdefault("warm", []).append(wall_time([*kcf, *arguments], warm_home))
                if run < cold_repeats:
                    cold_home = Path(tempfile.mkdtemp(prefix="cold-", dir=root))  # empty
                    row.setdefault("cold", []).append(wall_time([*kcf, *arguments], cold_home))
                    if name in CACHED:
                        no_cache = wall_time([*kcf, *arguments, "--no-cache"], cold_home)
                        row.setdefault("no_cache", []).append(no_cache)
    return {name: {kind: min(values) for kind, values in row.items()} for name, row in times.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="warm runs per command (best is kept)")
    parser.add_argument("--cold-repeats", type=int, default=3, help="cold runs per command (best is kept)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args()
    best = measure(args.repeats, args.cold_repeats)
    floor = best["floor"]["warm"]
    if args.json:
        print(json.dumps(best | {"targets": {name: target for name, (_, target) in COMMANDS.items()}}))
        return
    print(f"floor (python -c pass) {floor:.3f} s; best of {args.repeats} warm, {args.cold_repeats} cold runs")
    print(f"{'command':<14} {'cold':>14} {'warm':>14} {'--no-cache':>14}  target (warm)")
    for name, (_, target) in COMMANDS.items():
        cells = []
        for kind in ("cold", "warm", "no_cache"):
            seconds = best[name].get(kind)
            cells.append(f"{seconds:6.2f} s {seconds / floor:4.1f}x" if seconds is not None else "")
        met = "met" if target is None or best[name]["warm"] <= target else "MISSED"
        verdict = "" if target is None else f"<= {target} s: {met}"
        print(f"{name:<14} {cells[0]:>14} {cells[1]:>14} {cells[2]:>14}  {verdict}")


if __name__ == "__main__":
    main()
