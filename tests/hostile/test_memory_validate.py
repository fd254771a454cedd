"""``kcf validate`` on large inputs: a size limit checked before anything is parsed, and progress output
(issue 13, section 3: a 50 MB ontology took 455 s and 2.8 GB with no guard)."""

from __future__ import annotations

from pathlib import Path

import pytest
import rdflib

from kcf.cli import main
from kcf.errors import ExitStatus, KcfError
from kcf.validate import sources as sources_module
from kcf.validate.loading import load_sources
from kcf.vocabulary import VALIDATE_MAX_FILE_SIZE

SMALL = "@prefix owl: <http://www.w3.org/2002/07/owl#> .\n<urn:a> a owl:Ontology .\n"


def ontology(path: Path, size: int = 0, imports: str = "") -> Path:
    """A Turtle ontology, padded with a comment to ``size`` bytes."""
    text = SMALL + (f"<urn:a> owl:imports <{imports}> .\n" if imports else "")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text + "#" * max(0, size - len(text) - 1) + "\n")
    return path


@pytest.fixture()
def parses(monkeypatch) -> list[str]:
    """The files rdflib is asked to parse."""
    seen: list[str] = []
    original = rdflib.Graph.parse

    def parse(self, *args, **kwargs):
        seen.append(str(kwargs.get("publicID", "")))
        return original(self, *args, **kwargs)

    monkeypatch.setattr(rdflib.Graph, "parse", parse)
    return seen


def test_a_file_over_the_limit_is_refused_before_any_file_is_parsed(tmp_path, parses):
    ontology(tmp_path / "ontologies" / "a.ttl")
    ontology(tmp_path / "ontologies" / "b.ttl", size=5000)
    with pytest.raises(KcfError, match=r"the file is 0\.0 MiB, more than kcf validate reads") as caught:
        load_sources([tmp_path / "ontologies"], max_file_size=4096)
    assert caught.value.file is not None and caught.value.file.endswith("b.ttl")
    assert "--max-file-size 1M" in (caught.value.hint or "")
    assert parses == []


def test_the_default_limit_is_16_mib(tmp_path):
    big = tmp_path / "big.ttl"
    with open(big, "wb") as file:
        file.truncate(VALIDATE_MAX_FILE_SIZE + 1)  # sparse: nothing is written or read
    assert VALIDATE_MAX_FILE_SIZE == 16 * 2**20
    with pytest.raises(KcfError, match=r"the file is 16\.0 MiB, more than kcf validate reads \(16\.0 MiB"):
        load_sources([big])


def test_an_imported_file_is_held_to_the_limit_too(tmp_path, parses):
    root = ontology(tmp_path / "a.ttl", imports="urn:b")
    ontology(tmp_path / "imported" / "b.ttl", size=5000)
    (tmp_path / "catalog-v001.xml").write_text(
        '<catalog xmlns="urn:oasis:names:tc:entity:xmlns:xml:catalog">'
        '<uri name="urn:b" uri="imported/b.ttl"/></catalog>'
    )
    with pytest.raises(KcfError, match="more than kcf validate reads") as caught:
        load_sources([root], max_file_size=4096)
    assert str(caught.value.file).endswith("b.ttl") and len(parses) == 1


def test_the_command_line_option_and_its_error(tmp_path, capsys):
    ontology(tmp_path / "ontologies" / "b.ttl", size=5000)
    assert main(["validate", str(tmp_path / "ontologies"), "--max-file-size", "4K"]) == ExitStatus.ERROR
    err = capsys.readouterr().err
    assert "b.ttl: the file is 0.0 MiB, more than kcf validate reads (0.0 MiB, --max-file-size)" in err
    assert "hint: check it anyway with --max-file-size 1M" in err and "Traceback" not in err
    assert main(["validate", str(tmp_path), "--max-file-size", "lots"]) == ExitStatus.ERROR
    assert "expected a size such as 64M or 500K, got 'lots'" in capsys.readouterr().err


def test_large_files_are_announced_while_they_are_parsed(tmp_path, monkeypatch):
    monkeypatch.setattr(sources_module, "PROGRESS_BYTES", 1000)
    ontology(tmp_path / "ontologies" / "a.ttl")  # small: not announced
    ontology(tmp_path / "ontologies" / "b.ttl", size=5000)
    said: list[str] = []
    load_sources([tmp_path / "ontologies"], progress=said.append)
    assert len(said) == 2
    assert said[0].startswith("parsing ") and said[0].endswith("b.ttl (0.0 MiB)...")
    assert "b.ttl: 1 triples in " in said[1]


@pytest.mark.slow  # validates a copy of the ontologies
def test_progress_goes_to_stderr_on_the_command_line(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(sources_module, "PROGRESS_BYTES", 1000)
    ontology(tmp_path / "ontologies" / "b.ttl", size=5000)
    main(["validate", str(tmp_path / "ontologies"), "--format", "json", "--reasoner", "owlrl"])
    captured = capsys.readouterr()
    assert "kcf validate: parsing " in captured.err and "parsing" not in captured.out
