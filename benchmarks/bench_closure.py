"""The OWL 2 RL closure of the shipped ontologies: kcf's (kcf.semantic.rlclosure) beside owlrl's own.

Both run in this one process, interleaved, best of N CPU seconds each; the ratio is the figure to compare
across runs (the machine's speed varies 2-3x under load), the seconds are printed beside it. Both closures are
checked to be the same set of triples (tests/semantic/test_rlclosure.py does so on more graphs).

Run: .venv/bin/python benchmarks/bench_closure.py [--repeats 5] [--ontologies DIR] [--json]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import owlrl
from rdflib import Graph

from kcf.paths import ONTOLOGY_DIR
from kcf.semantic.ontology import load_ontologies
from kcf.semantic.rlclosure import fresh_rl_closure


def owlrl_closure(graph: Graph) -> Graph:
    closed = Graph()
    closed += graph
    owlrl.DeductiveClosure(owlrl.OWLRL_Semantics).expand(closed)
    return closed


def cpu_seconds(close: object, graph: Graph) -> tuple[float, Graph]:
    start = time.process_time()
    closed = close(graph)  # type: ignore[operator]
    return time.process_time() - start, closed


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--ontologies", type=Path, default=ONTOLOGY_DIR)
    parser.add_argument("--json", action="store_true")
    options = parser.parse_args()
    graph = load_ontologies(options.ontologies).merged
    times: dict[str, list[float]] = {"owlrl": [], "kcf": []}
    for _ in range(max(1, options.repeats)):
        seconds, reference = cpu_seconds(owlrl_closure, graph)
        times["owlrl"].append(seconds)
        seconds, fast = cpu_seconds(fresh_rl_closure, graph)
        times["kcf"].append(seconds)
    same = set(reference) == set(fast)
    best = {name: min(values) for name, values in times.items()}
    figures = {
        "triples_in": len(graph),
        "triples_out": len(fast),
        "owlrl_s": round(best["owlrl"], 4),
        "kcf_s": round(best["kcf"], 4),
        "ratio": round(best["owlrl"] / best["kcf"], 2),
        "same_triples": same,
    }
    if options.json:
        print(json.dumps(figures))
    else:
        print(f"OWL 2 RL closure of {options.ontologies} ({len(graph)} -> {len(fast)} triples), best of "
              f"{options.repeats} CPU seconds:")
        print(f"  owlrl's own: {best['owlrl']:.3f} s")
        print(f"  kcf's:       {best['kcf']:.3f} s   ({figures['ratio']:.1f}x faster; same triples: {same})")
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())
