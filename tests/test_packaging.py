"""kcf as a real package (issue 10): the shipped ontologies, queries, experiments and Java tool sources are
package data found through ``importlib.resources``, so kcf works wherever it is installed.

The real wheel (built, installed into a fresh virtualenv, run from outside the clone) is checked by
``scripts/wheel_smoke.sh`` in CI; these tests check the same property without a build: a copy of the
package, away from the project root, still finds everything.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from importlib import resources
from pathlib import Path

import pytest

from kcf import paths
from kcf.errors import KcfError

PACKAGE = Path(paths.__file__).resolve().parent
SHIPPED = {
    "ontologies": ["kcf.ttl", "catalog-v001.xml", "core.ttl", "shapes.ttl"],
    "queries": ["prefixes.rq", "element_classes.rq", "action_mapping.rq", "checks/missing-label.rq"],
    "experiments": ["source_2v1.yaml", "self_transfer.yaml"],
    "tools": ["owlapi/ProfileCheck.java", "owlapi/RoundTrip.java", "hermit/HermitCheck.java"],
}


@pytest.mark.parametrize("name", sorted(SHIPPED))
def test_each_shipped_folder_is_package_data_on_disk(name):
    folder = paths.shipped_folder(name)
    assert folder == Path(str(resources.files("kcf") / "_shipped" / name)).resolve()
    for file in SHIPPED[name]:
        assert (folder / file).is_file(), f"{name}/{file}"


def test_the_module_constants_are_the_shipped_folders():
    assert paths.ONTOLOGY_DIR == paths.shipped_folder("ontologies")
    assert paths.QUERY_DIR == paths.shipped_folder("queries")
    assert paths.EXPERIMENT_DIR == paths.shipped_folder("experiments")
    assert paths.TOOLS_DIR == paths.shipped_folder("tools")


def test_git_holds_the_shipped_files_once_at_the_project_root():
    """In the source tree ``kcf/_shipped/NAME`` links to the root folder NAME, which users edit."""
    links = PACKAGE / "_shipped"
    assert sorted(entry.name for entry in links.iterdir()) == sorted(SHIPPED)
    for name in SHIPPED:
        assert os.readlink(links / name) == f"../../{name}"
        assert paths.shipped_folder(name) == (PACKAGE.parent / name).resolve()


@pytest.mark.slow  # a Python subprocess
def test_kcf_copied_away_from_the_project_root_finds_its_data(tmp_path):
    """What a wheel installs, without a build: the package with its links replaced by the folders, imported
    from elsewhere, resolves a mapping (shipped ontologies and queries; no reasoning, which is not the point
    here and takes seconds) and finds the Java tool sources."""
    site = tmp_path / "site"
    shutil.copytree(PACKAGE, site / "kcf", ignore=shutil.ignore_patterns("__pycache__"))
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    script = (
        "import sys; from kcf.cli import main; from kcf.validate import java, protege\n"
        "status = main(['resolve', '--reasoner', 'none', '--source', 'hunter1', '--target', 'hunter3', "
        "'--source-task', '2v1', '--target-task', '3v1'])\n"
        "sources = [java.TOOLS_DIR / 'owlapi' / 'ProfileCheck.java', protege.ROUND_TRIP_SOURCE]\n"
        "print('SOURCES', all(source.is_file() for source in sources), *sources)\n"
        "sys.exit(status)\n"
    )
    environment = {**os.environ, "PYTHONPATH": str(site)}
    result = subprocess.run(
        [sys.executable, "-c", script], cwd=elsewhere, env=environment, capture_output=True, text=True
    )
    assert result.returncode == 0, result.stderr
    assert f"ontologies: {(site / 'kcf' / '_shipped' / 'ontologies').resolve()}" in result.stdout
    assert "hunter3_long_right" in result.stdout  # a row of the mapping table
    sources_line = next(line for line in result.stdout.splitlines() if line.startswith("SOURCES"))
    assert sources_line.split()[1] == "True"
    assert all(Path(source).is_relative_to(site) for source in sources_line.split()[2:])


def test_a_missing_java_tool_source_is_a_kcf_error_naming_it(tmp_path):
    if shutil.which("java") is None or shutil.which("javac") is None:
        pytest.skip("no JDK")
    from kcf.validate.java import compile_tool

    missing = paths.TOOLS_DIR / "owlapi" / "Missing.java"
    with pytest.raises(KcfError, match="cannot read the Java tool source") as error:
        compile_tool(missing, (), tmp_path / "cache")
    assert error.value.file == str(missing)
    assert error.value.hint is not None and "reinstall kcf" in error.value.hint
