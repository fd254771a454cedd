"""The Protégé catalog of an ontology folder: ``catalog-v001.xml`` (an OASIS XML catalog) maps each ontology
IRI to its local file, so that ``owl:imports`` are followed offline.

Plain XML (no rdflib): the loader (:mod:`kcf.semantic.ontology`) and the knowledge-base cache, which hashes
every file the catalog reaches, read it the same way.
"""

from __future__ import annotations

import xml.etree.ElementTree as ElementTree
from pathlib import Path
from urllib.parse import unquote, urlsplit

from kcf.errors import OntologyError
from kcf.vocabulary import CATALOG_NAME

CATALOG_NAMESPACE = "urn:oasis:names:tc:entity:xmlns:xml:catalog"


def read_catalog(catalog: Path) -> dict[str, Path]:
    """Parse a Protégé XML catalog into ``{ontology IRI: local file}``.

    Args:
        catalog: path of ``catalog-v001.xml``; relative ``uri`` attributes are resolved against its folder.

    Raises:
        OntologyError: the catalog is missing or is not well-formed XML.
    """
    if not catalog.is_file():
        raise OntologyError(
            "catalog not found",
            file=str(catalog),
            hint=f"every ontology folder needs a Protégé {CATALOG_NAME}",
        )
    try:
        tree = ElementTree.parse(catalog)
    except ElementTree.ParseError as err:
        line = err.position[0] if err.position else None
        raise OntologyError(f"catalog is not well-formed XML ({err})", file=str(catalog), line=line) from err
    entries: dict[str, Path] = {}
    for element in tree.getroot().iter():
        if element.tag in (f"{{{CATALOG_NAMESPACE}}}uri", "uri"):
            name, uri = element.get("name"), element.get("uri")
            if name and uri:
                entries[name] = catalog_target(catalog.parent, uri)
    return entries


def catalog_target(directory: Path, uri: str) -> Path:
    """The file a catalog entry's ``uri`` names: relative to the catalog's folder, ``file:`` URIs and
    percent-escapes (``my%20actions.ttl``, as Protégé writes a space) decoded.

    >>> catalog_target(Path("/onto"), "actions.ttl"), catalog_target(Path("/onto"), "my%20actions.ttl")
    (PosixPath('/onto/actions.ttl'), PosixPath('/onto/my actions.ttl'))
    >>> catalog_target(Path("/onto"), "file:sub/a.ttl"), catalog_target(Path("/onto"), "file:///data/a.ttl")
    (PosixPath('/onto/sub/a.ttl'), PosixPath('/data/a.ttl'))
    """
    location = urlsplit(uri).path if uri.startswith("file:") else uri
    return (directory / unquote(location)).resolve()
