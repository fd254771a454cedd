"""Class levels and local names: the plain-Python side of the ontologies' hierarchies (no rdflib).

:class:`ClassHierarchy` ranks the classes below a top class (kcf:Action, kcf:StateVariable) by level;
:func:`local_name` names an element or class by the end of its IRI. The readers build them from the closed
graph (:func:`kcf.semantic.reasoning.read_hierarchy`), the mapping resolution and the knowledge-base cache use
them without loading rdflib.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass


def local_name(iri: str) -> str:
    """The part of an IRI after its last ``#`` or ``/``.

    >>> local_name("https://w3id.org/kcf/actions#hunter3_long_right")
    'hunter3_long_right'
    """
    return iri.rsplit("#", 1)[-1] if "#" in iri else iri.rstrip("/").rsplit("/", 1)[-1]


@dataclass(frozen=True)
class ClassHierarchy:
    """The named classes below a top class and their levels (longest subclass chain up to the top, top = 1).

    Build it with :meth:`from_pairs` from the subclass axioms of a graph (``queries/class_hierarchy.rq``); the
    axioms may be the full transitive closure (owlrl), only the direct ones (HermiT), or the asserted ones. A
    class equivalent to another (a cycle of subclass axioms) has that class's level.

    >>> pairs = [("A", "T"), ("B", "A"), ("D", "B"), ("D", "C"), ("C", "T")]
    >>> hierarchy = ClassHierarchy.from_pairs("T", pairs)
    >>> hierarchy.levels["T"], hierarchy.levels["A"], hierarchy.levels["D"]
    (1, 2, 4)
    >>> hierarchy.level("Unrelated") is None
    True
    """

    top: str
    levels: dict[str, int]

    @classmethod
    def from_pairs(cls, top: str, pairs: Iterable[tuple[str, str]]) -> ClassHierarchy:
        """Compute the levels from ``(class, superclass)`` pairs."""
        direct: dict[str, set[str]] = {}
        for sub, sup in pairs:
            if sub != sup:
                direct.setdefault(sub, set()).add(sup)
        reach: dict[str, set[str]] = {}
        for start in direct:
            seen: set[str] = set()
            stack = list(direct[start])
            while stack:
                node = stack.pop()
                if node not in seen:
                    seen.add(node)
                    stack.extend(direct.get(node, ()))
            seen.discard(start)
            reach[start] = seen
        levels: dict[str, int] = {top: 1}

        def level_of(name: str) -> int:
            if name not in levels and name in reach.get(top, ()):  # equivalent to the top class
                levels[name] = 1
            if name not in levels:
                strict = [sup for sup in reach.get(name, ()) if name not in reach.get(sup, ())]
                levels[name] = 1 + max(
                    level_of(sup) for sup in strict if sup == top or top in reach.get(sup, ())
                )
            return levels[name]

        for name, supers in reach.items():
            if name != top and top in supers:
                level_of(name)
        return cls(top=top, levels=levels)

    def level(self, iri: str) -> int | None:
        """The level of a class, or None if it is not below the top class."""
        return self.levels.get(iri)
