"""kcf's vocabulary: every term that more than one stage uses, defined once (as pySHACL's ``consts.py``).

The words of the ontologies (namespaces, top classes), the kinds of things they describe (sight metrics,
slot kinds, roles), the file conventions of an ontology folder (catalog, root file, formats), the reasoner
names and the paper's Table II. Every other module imports them from here; this module imports nothing
from kcf, so any stage may use it.

>>> SIGHT_METRIC_CODES["manhattan"], ONTOLOGY_FORMATS[".owl"]
(1, 'xml')
>>> set(CLOSURE_REASONERS) | set(CONSISTENCY_REASONERS) <= set(REASONERS)
True
"""

from __future__ import annotations

from typing import Literal, get_args

# --- the ontologies' namespaces (queries/prefixes.rq declares the same; a test checks that they agree) ---
NAMESPACES: dict[str, str] = {
    "kcf": "https://w3id.org/kcf/core#",
    "act": "https://w3id.org/kcf/actions#",
    "st": "https://w3id.org/kcf/states#",
    "agt": "https://w3id.org/kcf/agents#",
}
KCF = NAMESPACES["kcf"]
"""The core vocabulary: ``kcf:Action``, ``kcf:hasAction``, ``kcf:dx``..."""
ACTION_TOP = KCF + "Action"
"""Level 1 of the action hierarchy (C^A_1)."""
STATE_TOP = KCF + "StateVariable"
"""Level 1 of the state hierarchy."""
LEVEL = "level"
"""The one name, and scale, of how specific a meeting class is wherever kcf shows it (``kcf resolve``, the
mapping JSON, the docs): its level, the longest ``rdfs:subClassOf`` chain from it up to the top class, top = 1
(:data:`ACTION_TOP`, :data:`STATE_TOP`; ``act:MoveRight`` 3, ``act:MoveFrontRight`` 4); an element that meets
itself is one level below its most specific class. The mapping queries rank classes by a count SPARQL can
compute (``?classRank``) and do not select it, so ``kcf query`` shows no second scale."""

# --- the knowledge repository's descriptions (kcf.knowledge): standard vocabularies, then kcf's own terms ---
RDF = "http://www.w3.org/1999/02/22-rdf-syntax-ns#"
XSD = "http://www.w3.org/2001/XMLSchema#"
PROV = "http://www.w3.org/ns/prov#"
"""PROV-O: who and what generated an item, and what it was derived from (W3C Recommendation)."""
DCAT = "http://www.w3.org/ns/dcat#"
"""DCAT: the blob as a distribution (byte size, media type)."""
SPDX = "http://spdx.org/rdf/terms#"
"""SPDX: the blob's checksum, as DCAT 2 recommends (``spdx:checksum``)."""
MLS = "http://www.w3.org/ns/mls#"
"""ML-Schema: the learning run, its hyper-parameter settings and its measured evaluation."""
REPOSITORY_NAMESPACES: dict[str, str] = {
    "rdf": RDF, "xsd": XSD, "prov": PROV, "dcat": DCAT, "spdx": SPDX, "mls": MLS, **NAMESPACES
}
"""The prefixes a repository query may use without declaring them (``kcf knowledge query``, ``/sparql``)."""
ITEM_PREFIX = "urn:kcf:item:"
"""An item's IRI (and the name of the graph describing it) is this prefix + the SHA-256 of its blob."""
PLAN_PREFIX = "urn:kcf:mapping:"
"""A resolved mapping, as a ``prov:Plan``, is this prefix + the SHA-256 of its index tables."""
ONTOLOGY_GRAPH = "urn:kcf:ontologies"
"""The repository graph holding the ontologies (closed under reasoning) its items' spaces come from."""
KNOWLEDGE_TERMS: tuple[str, ...] = (
    "KnowledgeItem", "agentType", "task", "gridSize", "actionSpace", "stateSpace", "seed", "episodes",
    "gameRules", "learningParameters", "codeFingerprint", "ontologyFingerprint", "meanStepsLast100",
    "episodesLearned", "mappingHash", "sourceAgent", "targetAgent", "sourceTask", "targetTask",
    "QLearning", "itemLabel", "runKey", "teamPosition",
)
"""kcf's own repository terms (local names in the ``kcf:`` namespace)."""
Q_TABLE_MEDIA_TYPE = "application/zip"
"""A Q-table blob's media type: a NumPy ``.npz`` is a zip archive (IANA registers no ``.npz`` type)."""
KNOWLEDGE_UPLOAD_LIMIT = 256 * 2**20
"""Largest blob a repository accepts by default (hunter 3's float32 table in 3-vs-1 on 7x7 is 147 MB)."""
LAST_EPISODES = 100
"""The evaluation window of an item: mean steps of the last 100 episodes (the paper's window)."""
CURVE_POINTS = 2000
"""Most points of an item's stored learning curve (:mod:`kcf.knowledge.curve`): a longer run is binned."""

# --- what the ontologies describe ---
SightMetric = Literal["chebyshev", "manhattan", "euclidean"]
"""Shape of a sight range (Fig. 6): chebyshev = square, manhattan = diamond, euclidean = disc."""
SIGHT_METRICS: tuple[str, ...] = get_args(SightMetric)
SIGHT_METRIC_CODES: dict[str, int] = {metric: code for code, metric in enumerate(SIGHT_METRICS)}
"""The integer the compiled kernel uses for each metric."""
SlotKind = Literal["self", "hunter", "prey"]
"""What a task's state slot observes: the hunter itself, another hunter, or a prey."""
SLOT_KINDS: tuple[str, ...] = get_args(SlotKind)
Role = Literal["hunter", "prey"]
"""An agent type's role: hunters learn, the prey follows a fixed policy."""
ROLES: tuple[str, ...] = get_args(Role)

# --- an ontology folder, as Protégé keeps it ---
CATALOG_NAME = "catalog-v001.xml"
"""The OASIS XML catalog Protégé writes beside the ontologies (ontology IRI -> file)."""
ROOT_FILE = "kcf.ttl"
"""The shipped umbrella ontology that imports the others (open this one in Protégé). The loader finds the
root of a folder through its catalog (the one ontology no other imports), whatever its name; ``--root``
overrides."""
ONTOLOGY_FORMATS: dict[str, str] = {
    ".ttl": "turtle",
    ".owl": "xml",
    ".rdf": "xml",
    ".owx": "owlxml",
    ".nt": "nt",
    ".n3": "n3",
    ".jsonld": "json-ld",
}
"""The syntax a file's suffix suggests (Protégé can save any of these). The file's content decides the
parser (:func:`kcf.semantic.syntax.sniff`); the suffix only picks the files to read and explains a mismatch.
The names are rdflib's parser names, and ``owlxml`` (owlready2's OWL/XML parser reads it: rdflib has none)."""
SYNTAX_NAMES: dict[str, str] = {
    "turtle": "Turtle",
    "xml": "RDF/XML",
    "owlxml": "OWL/XML",
    "nt": "N-Triples",
    "n3": "Notation3",
    "json-ld": "JSON-LD",
}
"""How a user calls each syntax (the names in Protégé's Save As dialogue)."""
PREFIX_FILE = "prefixes.rq"
"""The file in ``queries/`` whose PREFIX lines are prepended to every query."""

# --- reasoners ---
Reasoner = Literal["owlrl", "hermit", "none"]
"""A reasoner that closes the ontologies before the mappings are resolved."""
CLOSURE_REASONERS: tuple[str, ...] = get_args(Reasoner)
ConsistencyReasoner = Literal["hermit", "pellet", "owlrl"]
"""A reasoner ``kcf validate`` checks consistency with (Pellet is refused with the reason on Java 17)."""
CONSISTENCY_REASONERS: tuple[str, ...] = get_args(ConsistencyReasoner)
REASONERS: tuple[str, ...] = ("owlrl", "hermit", "pellet", "none")
"""Every reasoner name kcf knows."""
OWL_PROFILES: tuple[str, ...] = ("DL", "EL", "QL", "RL")
"""The OWL 2 profiles ``kcf validate --profile`` checks (the OWL API's OWL2DLProfile, OWL2ELProfile...)."""
DEFAULT_REASONER: Reasoner = "owlrl"
SHORT_JVM_OPTIONS: tuple[str, ...] = ("-XX:TieredStopAtLevel=1", "-XX:+UseSerialGC", "-Xshare:auto")
"""The options of a JVM that runs for a second or two (kcf's Java tools, HermiT under owlready2): the JIT's
client compiler only (C1) and the serial collector cost about half the CPU of the defaults."""

# --- what the commands write (the command line lists them without loading the stage that writes them) ---
REPORT_FORMATS: tuple[str, ...] = ("text", "json", "junit", "github")
"""The formats ``kcf validate`` renders its report in (:mod:`kcf.validate.formats`)."""
VALIDATE_MAX_FILE_SIZE = 16 * 2**20
"""Largest file ``kcf validate`` reads by default (``--max-file-size``): rdflib parses about 0.3 MB/s, and the
checks after it took 455 s and 2.8 GB for a 50 MB ontology."""
DIFF_FORMATS: tuple[str, ...] = ("text", "markdown", "json")
"""The formats ``kcf diff`` prints its report in (:mod:`kcf.validate.diff_format`; Markdown: a PR comment)."""
ROUND_TRIP_FORMATS: tuple[str, ...] = ("turtle", "rdfxml", "owlxml", "both", "all")
"""How ``kcf roundtrip`` saves the ontologies: Turtle under their names, RDF/XML (``.owl``), OWL/XML
(``.owx``), both Turtle and RDF/XML, or all three."""

# --- the paper's Table II (one run each, 10 000 episodes, window 100) ---
PaperRow = Literal["self_transfer", "different_action_space", "different_state_space", "heterogeneous"]
"""The four conditions of Table I / Table II."""
PAPER_ROWS: tuple[str, ...] = get_args(PaperRow)
PAPER_METRICS: tuple[str, ...] = ("JS", "RJS", "DCS", "RDCS")
"""The four metrics of Table II (eq. 15-18), in its column order."""
PAPER_TABLE_II: dict[str, dict[str, float]] = {
    "self_transfer": {"JS": 297.16, "RJS": 0.20, "DCS": 42.84, "RDCS": 0.64},
    "different_action_space": {"JS": 108.35, "RJS": 0.42, "DCS": -3.64, "RDCS": 1.06},
    "different_state_space": {"JS": 4433.01, "RJS": 0.06, "DCS": 1095.25, "RDCS": 0.19},
    "heterogeneous": {"JS": 3059.12, "RJS": 0.28, "DCS": 602.67, "RDCS": 0.51},
}
PAPER_TITLES: dict[str, str] = {
    "self_transfer": "Self-transfer",
    "different_action_space": "Different action space",
    "different_state_space": "Different state space",
    "heterogeneous": "Heterogeneous",
}
