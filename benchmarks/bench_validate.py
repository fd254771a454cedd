"""Wall time of ``kcf validate`` on the shipped project (ontologies/, queries/, experiments/).

Prints: the first run with an empty Java cache (compiles the two Java tools), then the median of warm runs
with HermiT (JVM start-up included: each run starts two JVMs) and with OWL RL. The target is < 15 s.

Run: .venv/bin/python benchmarks/bench_validate.py [--repeats 3]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from kcf.validate import validate
from kcf.validate.java import DEFAULT_CACHE


def timed(**options: object) -> tuple[float, int]:
    start = time.perf_counter()
    report = validate(**options)  # type: ignore[arg-type]
    return time.perf_counter() - start, len(report.findings)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as empty_cache:
        cold, _ = timed(cache_dir=Path(empty_cache))
    print(f"kcf validate, first run (compiles the Java tools): {cold:.2f} s")
    for reasoner in ("hermit", "owlrl"):
        runs = [timed(reasoner=reasoner, cache_dir=DEFAULT_CACHE) for _ in range(args.repeats)]
        times = [seconds for seconds, _ in runs]
        print(
            f"kcf validate --reasoner {reasoner}: median {statistics.median(times):.2f} s "
            f"(min {min(times):.2f}, max {max(times):.2f}, {args.repeats} runs, {runs[0][1]} findings)"
        )


if __name__ == "__main__":
    main()
