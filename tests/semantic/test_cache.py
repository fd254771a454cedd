"""The disk cache of the knowledge base (kcf.semantic.cache): a warm load gives what a fresh load gives, the
key covers every input, a bad entry is rebuilt, two builders at once are safe, and a warm command line needs
no reasoning and no SPARQL."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import sys
import warnings
from itertools import product
from pathlib import Path

import pytest
from rdflib.compare import isomorphic

from kcf.cli import main
from kcf.paths import ONTOLOGY_DIR
from kcf.semantic import cache
from kcf.semantic.oitm import KnowledgeBase, load_knowledge_base, mapping_as_dict
from kcf.semantic.sparql import rows

HUNTER1_SIGHT = 'kcf:sightMetric "manhattan" ;\n    kcf:sightRadius "3"^^xsd:nonNegativeInteger ;'
RESOLVE = ["resolve", "--source", "hunter1", "--target", "hunter3", "--source-task", "2v1",
           "--target-task", "3v1"]


@pytest.fixture()
def ontologies(tmp_path: Path) -> Path:
    """A copy of the shipped ontologies, to edit."""
    return Path(shutil.copytree(ONTOLOGY_DIR, tmp_path / "ontologies"))


def entries(cache_dir: Path) -> list[Path]:
    return sorted((cache_dir / cache.SUBDIR).glob("*"))


def reasoners() -> list[str]:
    return ["owlrl", "none"] + (["hermit"] if shutil.which("java") else [])


@pytest.mark.slow  # fresh loads and every pair resolved
@pytest.mark.parametrize("reasoner", reasoners())
def test_cached_bases_answer_as_rdflib_does_for_every_pair(reasoner: str, tmp_path: Path) -> None:
    cold = load_knowledge_base(reasoner=reasoner, cache_dir=tmp_path)  # built, mapping rows from Oxigraph
    warm = load_knowledge_base(reasoner=reasoner, cache_dir=tmp_path)  # read back
    parts = (cold.agent_types, cold.tasks, cold.action_hierarchy, cold.state_hierarchy)
    reference = KnowledgeBase(cold.ontologies, cold.graph, reasoner, *parts)
    by_rdflib = {query: rows(cold.graph, query) for query in cache.MAPPING_QUERIES}  # ~1 s each: once
    reference.use_mapping_rows(by_rdflib)
    everything = reference.resolve_all()
    agents, tasks = sorted(cold.agent_types), sorted(cold.tasks)
    assert set(everything) == set(product(agents, agents, tasks, tasks))
    for key, mapping in everything.items():
        assert mapping_as_dict(cold.resolve(*key)) == mapping_as_dict(mapping), key
        assert mapping_as_dict(warm.resolve(*key)) == mapping_as_dict(mapping), key
    by_oxigraph = cache.mapping_rows(cold.graph)
    for query in cache.MAPPING_QUERIES:  # and the rows themselves, as plain strings
        found = [{k: None if v is None else str(v) for k, v in row.items()} for row in by_rdflib[query]]
        plain = {tuple(sorted(row.items())) for row in found}
        assert plain == {tuple(sorted(row.items())) for row in by_oxigraph[query]}, query


@pytest.mark.slow  # fresh loads and every pair resolved
def test_a_warm_base_is_the_fresh_one(kb: KnowledgeBase, tmp_path: Path) -> None:
    cold = load_knowledge_base(cache_dir=tmp_path)
    (entry,) = entries(tmp_path)
    warm = load_knowledge_base(cache_dir=tmp_path)
    assert entries(tmp_path) == [entry]
    assert callable(warm._graph) and callable(warm._ontologies)  # nothing parsed yet
    assert (warm.agent_types, warm.tasks) == (kb.agent_types, kb.tasks)
    assert (warm.action_hierarchy, warm.state_hierarchy) == (kb.action_hierarchy, kb.state_hierarchy)
    assert (warm.reasoner, warm.directory) == ("owlrl", ONTOLOGY_DIR)
    assert set(warm.graph) == set(cold.graph) and isomorphic(warm.graph, kb.graph)  # literal subjects too
    assert sorted(warm.graph.namespaces()) == sorted(kb.graph.namespaces())
    assert sorted(warm.ontologies.graphs) == sorted(kb.ontologies.graphs)


@pytest.mark.parametrize("name", ["kcf.ttl", "core.ttl", "actions.ttl", "states.ttl", "agents.ttl",
                                  "catalog-v001.xml"])
def test_editing_any_file_reached_through_the_catalog_changes_the_key(ontologies: Path, name: str) -> None:
    before = cache.cache_key(ontologies, "owlrl")
    with (ontologies / name).open("a", encoding="utf-8") as stream:
        stream.write("\n" if name.endswith(".ttl") else "<!-- edited -->\n")
    after = cache.cache_key(ontologies, "owlrl")
    assert before and after and before != after


def test_the_key_depends_on_the_reasoner_and_the_place_not_on_unrelated_files(ontologies: Path) -> None:
    keys = {reasoner: cache.cache_key(ontologies, reasoner) for reasoner in ("owlrl", "hermit", "none")}
    assert len(set(keys.values())) == 3
    (ontologies / "notes.txt").write_text("not an ontology", encoding="utf-8")
    assert cache.cache_key(ontologies, "owlrl") == keys["owlrl"]
    moved = Path(shutil.copytree(ontologies, ontologies.parent / "moved"))  # relative IRIs resolve per place
    assert cache.cache_key(moved, "owlrl") != keys["owlrl"]


def test_an_edit_is_seen_on_the_next_load(ontologies: Path, tmp_path: Path) -> None:
    cache_dir = tmp_path / "cache"
    assert load_knowledge_base(ontologies, "none", cache_dir).agent("hunter1").sight_radius == 3
    agents = ontologies / "agents.ttl"
    text = agents.read_text(encoding="utf-8")
    assert text.count(HUNTER1_SIGHT) == 1
    agents.write_text(text.replace(HUNTER1_SIGHT, HUNTER1_SIGHT.replace('"3"', '"5"')), encoding="utf-8")
    assert load_knowledge_base(ontologies, "none", cache_dir).agent("hunter1").sight_radius == 5
    assert len(entries(cache_dir)) == 2
    assert load_knowledge_base(ontologies, "none", cache_dir).agent("hunter1").sight_radius == 5  # warm


def corrupt_entries(path: Path) -> dict[str, bytes]:
    """Ways an entry can go bad: each is read as a miss."""
    text = path.read_text(encoding="utf-8")
    header_line, _, body = text.partition("\n")
    header = json.loads(header_line)

    def resealed(new_body: object, body_text: str | None = None) -> str:  # sealed, of the wrong shape
        body_text = json.dumps(new_body) if body_text is None else body_text
        sealed = header | {"body_sha256": hashlib.sha256(body_text.encode("utf-8")).hexdigest()}
        return json.dumps(sealed) + "\n" + body_text

    radius_as_text = json.loads(body)
    radius_as_text["agent_types"][0]["sight_radius"] = "3"
    extra_field = json.loads(body)
    extra_field["tasks"][0]["colour"] = "red"
    bad_triple = json.loads(body)
    bad_triple["graph"]["triples"][0] = [["i", "urn:x"], ["q", "urn:y"], ["i", "urn:z"]]
    texts = {
        "empty": "",
        "truncated": text[: len(text) // 2],
        "edited": text.replace("hunter1", "hunter9", 1),
        "not json": "\x00\x01 garbage",
        "deeply nested": resealed(None, "[" * 100_000 + "]" * 100_000),
        "another key": json.dumps(header | {"key": "0" * 64}) + "\n" + body,
        "another version": json.dumps(header | {"version": cache.VERSION + 1}) + "\n" + body,
        "a text where a number goes": resealed(radius_as_text),
        "an unknown field": resealed(extra_field),
        "a bad triple": resealed(bad_triple),
        "a list for a body": resealed([]),
    }
    return {what: text.encode("utf-8") for what, text in texts.items()} | {"not UTF-8": b"\xff\xfe{"}


def test_a_corrupt_or_foreign_entry_is_a_miss_and_is_built_again(tmp_path: Path) -> None:
    load_knowledge_base(reasoner="none", cache_dir=tmp_path)
    (path,) = entries(tmp_path)
    key = path.stem
    assert cache.read_entry(tmp_path, key) is not None
    for what, text in corrupt_entries(path).items():
        path.write_bytes(text)
        assert cache.read_entry(tmp_path, key) is None, what
    rebuilt = load_knowledge_base(reasoner="none", cache_dir=tmp_path)  # the last bad entry: no crash
    assert rebuilt.agent("hunter1").sight_radius == 3
    assert cache.read_entry(tmp_path, key) is not None and path.read_bytes() != text


@pytest.mark.slow  # Python subprocesses loading the ontologies
def test_two_processes_building_at_once_leave_one_whole_entry(tmp_path: Path) -> None:
    code = (
        "import sys\nfrom pathlib import Path\nfrom kcf.semantic.oitm import load_knowledge_base\n"
        "kb = load_knowledge_base(reasoner='none', cache_dir=Path(sys.argv[1]))\n"
        "assert kb.agent('hunter3').sight_radius == 4\n"
    )
    builders = [subprocess.Popen([sys.executable, "-c", code, str(tmp_path)]) for _ in range(2)]
    assert [builder.wait(timeout=300) for builder in builders] == [0, 0]
    (path,) = entries(tmp_path)  # no temporary file left behind
    assert cache.read_entry(tmp_path, path.stem) is not None


def test_old_entries_are_pruned(tmp_path: Path) -> None:
    folder = tmp_path / cache.SUBDIR
    folder.mkdir()
    for number in range(cache.MAX_ENTRIES + 5):
        (folder / f"{number:064x}.json").write_text("old", encoding="utf-8")
        os.utime(folder / f"{number:064x}.json", ns=(number * 10**9, number * 10**9))
    load_knowledge_base(reasoner="none", cache_dir=tmp_path)
    kept = {path.name for path in entries(tmp_path)}
    assert len(kept) == cache.MAX_ENTRIES and f"{0:064x}.json" not in kept
    assert f"{cache.MAX_ENTRIES + 4:064x}.json" in kept


def test_a_cache_that_cannot_be_written_is_a_warning(tmp_path: Path) -> None:
    blocked = tmp_path / "a-file"
    blocked.write_text("", encoding="utf-8")
    with pytest.warns(UserWarning, match="cannot write the knowledge-base cache"):
        kb = load_knowledge_base(reasoner="none", cache_dir=blocked)
    assert kb.agent("hunter1").name == "hunter1"


def test_an_unreadable_folder_is_reported_as_without_the_cache(tmp_path: Path, monkeypatch, capsys) -> None:
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    missing = tmp_path / "no-such-folder"
    assert cache.cache_key(missing, "owlrl") is None
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert main(["agents", "--ontologies", str(missing)]) == 2
    assert "no such folder" in capsys.readouterr().err and not (tmp_path / "kcf").exists()


def test_no_cache_reads_and_writes_nothing(tmp_path: Path, monkeypatch, capsys) -> None:
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert main(["agents", "--json", "--no-cache", "--reasoner", "none"]) == 0
    assert json.loads(capsys.readouterr().out)[0]["name"] == "hunter1"
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow  # a fresh load, and a Python subprocess reading the cache
def test_a_warm_command_line_needs_no_reasoning_and_no_sparql(tmp_path: Path, monkeypatch, capsys) -> None:
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert main(["agents", "--json"]) == 0  # cold, in this process: reasons and fills the user cache
    cold = capsys.readouterr().out
    assert len(entries(tmp_path / "kcf")) == 1
    environment = {**os.environ, "XDG_CACHE_HOME": str(tmp_path)}  # a process with none of them loaded
    code = (
        "import io, contextlib, json, sys\nfrom kcf.cli import main\n"
        "def loaded():\n"
        "    return [m for m in ('rdflib', 'owlrl', 'owlready2', 'pyoxigraph', 'pyparsing', 'numpy', 'rich')"
        " if m in sys.modules]\n"
        "out = io.StringIO()\nwith contextlib.redirect_stdout(out):\n"
        "    assert main(['agents', '--json']) == 0\n"
        "    after_agents = loaded()\n"
        f"    assert main({RESOLVE!r} + ['--json']) == 0\n"
        "print(json.dumps({'agents': after_agents, 'resolve': loaded(), 'out': out.getvalue()}))\n"
    )
    warm = subprocess.run([sys.executable, "-c", code], env=environment, capture_output=True, text=True,
                          timeout=300)
    assert warm.returncode == 0, warm.stderr
    report = json.loads(warm.stdout)
    assert report["agents"] == [] and report["resolve"] == ["numpy"]  # the mapping's arrays
    assert report["out"].startswith(cold)
    resolved = json.loads(report["out"][len(cold):])
    assert resolved["state_combos"] == [[0, 1, 3], [0, 2, 3]] and resolved["reasoner"] == "owlrl"


@pytest.mark.slow  # two fresh loads of the shipped ontologies
def test_kcf_run_loads_through_the_cache_unless_no_cache(tmp_path: Path, monkeypatch, capsys) -> None:
    from kcf.paths import EXPERIMENT_DIR

    experiment = str(EXPERIMENT_DIR / "self_transfer.yaml")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "without"))
    assert main(["run", experiment, "--dry-run", "--no-cache"]) == 0
    without = capsys.readouterr().out
    assert not (tmp_path / "without").exists()
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "with"))
    assert main(["run", experiment, "--dry-run"]) == 0  # fills the cache: a later kcf run reads it
    assert len(entries(tmp_path / "with" / "kcf")) == 1
    assert capsys.readouterr().out == without
