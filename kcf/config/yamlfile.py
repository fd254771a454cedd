r"""Reading experiment YAML files with the line of every key path, for errors users can act on.

:class:`YamlLocator` finds the line of a key path (``transfer.1.source``) in PyYAML's node tree;
:class:`Origin` turns a key path into a :class:`~kcf.errors.ConfigError` naming the file and that line
(for a source given by reference, the source file).

Reading is bounded (:func:`load_bounded`): a file of at most :data:`MAX_YAML_BYTES`, a document that expands
to at most :data:`MAX_YAML_VALUES` values once its aliases are followed (a 1.3 KB "billion laughs" of nested
``&anchor`` / ``*alias`` would otherwise expand to hundreds of millions), no recursive alias, no nesting
deeper than Python's recursion allows, and no key given twice in one mapping (PyYAML keeps the later value
silently; :class:`DuplicateKeyError` names both lines). A value shown in a message goes through :func:`shown`,
which bounds it. Every YAML file kcf reads goes through :func:`load_bounded` (or :func:`read_yaml`, which
adds the size check), with one loader class, :class:`Loader`.

>>> YamlLocator("a:\n  b: [1, 2]\n").line(["a", "b", 1])
2
>>> str(Origin(Path("x.yaml"), YamlLocator("a:\n  b: 1\n")).error("a.b", "bad"))
'x.yaml:2: a.b: bad'
"""

from __future__ import annotations

import re
import reprlib
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from kcf.errors import ConfigError

MAX_YAML_BYTES = 2**20
"""Largest experiment or source-task file read (1 MiB; a shipped experiment is about 1 KB, a list of 10,000
seeds 70 KB)."""
MAX_YAML_VALUES = 100_000
"""Most values (scalars, lists, mappings) a document may expand to once its aliases are followed."""
MAX_FLOW_DEPTH = 50
"""Deepest nesting of ``[...]`` and ``{...}``: PyYAML's scanner is quadratic in it (1,000 levels cost 2 s)."""
FLOW_BRACKET = re.compile(r"[\[\]{}]")


_LIBYAML_LOADER = getattr(yaml, "CSafeLoader", None)


class Loader(_LIBYAML_LOADER or yaml.SafeLoader):  # type: ignore[misc]
    """The one YAML loader of kcf: PyYAML's safe loader (no Python objects are ever built), on libyaml's
    parser where PyYAML has it (its wheels do: five times faster than the pure-Python scanner); the
    bounds and the duplicate-key check of :func:`load_bounded` run on its node tree before anything is
    constructed. A document it refuses is read again by :class:`ExactLoader`, whose message it is."""


class ExactLoader(yaml.SafeLoader):
    """PyYAML's pure-Python safe loader: what a refused document's error says (its messages name the
    character at fault and quote the line, libyaml's do not), with the same bounds."""


class YamlLimitError(yaml.MarkedYAMLError):
    """A document beyond a bound of :func:`load_bounded`; ``element`` is the top-level key concerned."""

    def __init__(self, problem: str, mark: yaml.Mark | None = None, element: str | None = None) -> None:
        super().__init__(problem=problem, problem_mark=mark)
        self.element = element

    def __str__(self) -> str:
        line = f" (line {self.problem_mark.line + 1})" if self.problem_mark is not None else ""
        return f"{self.problem}{line}"


class DuplicateKeyError(YamlLimitError):
    """A mapping that gives one key twice; ``element`` is the key's path (``learning.alpha``).

    >>> try:
    ...     load_bounded("seeds: 2\\nepisodes: 10\\nepisodes: 20\\n")
    ... except DuplicateKeyError as error:
    ...     print(error.element, "|", error)
    episodes | key 'episodes' is given twice, at lines 2 and 3 (YAML would keep the later value silently): \
remove one
    """

    def __str__(self) -> str:
        return str(self.problem)  # the message names both lines already


def load_bounded(text: str) -> Any:
    """``yaml.safe_load(text)`` within the bounds of the module docstring.

    Raises:
        yaml.YAMLError: malformed YAML, or :class:`YamlLimitError` for a document beyond a bound.
    """
    _check_flow_depth(text, MAX_FLOW_DEPTH)
    try:
        return _load(Loader, text)
    except yaml.YAMLError:
        if _LIBYAML_LOADER is None:
            raise
        return _load(ExactLoader, text)  # refused by libyaml: PyYAML's own reader says why, as before


def _load(loader_class: type[yaml.SafeLoader], text: str) -> Any:
    loader = None
    try:
        loader = loader_class(text)  # libyaml's encodes the text first: a lone surrogate fails here
        root = loader.get_single_node()
        if root is None:
            return None
        _check_expansion(root, MAX_YAML_VALUES)
        _check_duplicate_keys(root)
        return loader.construct_document(root)
    except RecursionError:
        raise YamlLimitError("the document is nested too deeply") from None
    except (ValueError, OverflowError) as err:  # an integer of over 4,300 digits, a date like 2001-02-30
        raise YamlLimitError(f"a value cannot be read: {str(err)[:200]}") from None
    finally:
        if loader is not None:
            loader.dispose()


def _check_flow_depth(text: str, limit: int) -> None:
    """Refuse brackets nested deeper than ``limit``, before the scanner sees them (a bracket inside a quoted
    string counts too: no experiment holds 50 unclosed ones)."""
    depth = 0
    for match in FLOW_BRACKET.finditer(text):
        depth = depth + 1 if match.group() in "[{" else max(0, depth - 1)
        if depth > limit:
            line = text.count("\n", 0, match.start())
            mark = yaml.Mark("<text>", match.start(), line, 0, text, match.start())
            raise YamlLimitError(f"lists or mappings are nested more than {limit} deep", mark)


def _children(node: yaml.Node) -> Iterator[yaml.Node]:
    if isinstance(node, yaml.SequenceNode):
        yield from node.value
    elif isinstance(node, yaml.MappingNode):
        for key, value in node.value:
            yield key
            yield value


def _check_expansion(root: yaml.Node, limit: int) -> None:
    """Refuse a node tree that expands to more than ``limit`` nodes, or that holds itself (a recursive alias).

    An alias is the same node object as its anchor, so the tree is a graph: each node's expanded size is
    computed once (children first, without recursion), in time linear in the text.
    """
    sizes: dict[int, int] = {}
    ancestors: set[int] = set()
    stack: list[tuple[yaml.Node, bool]] = [(root, False)]
    while stack:
        node, children_done = stack.pop()
        if children_done:
            ancestors.discard(id(node))
            sizes[id(node)] = 1 + sum(sizes[id(child)] for child in _children(node))
            if sizes[id(node)] > limit:
                where = _top_level_key(root, node)
                raise YamlLimitError(
                    f"this value expands to more than {limit:,} values through anchors (&) and aliases (*); "
                    "write the values out",
                    node.start_mark,
                    where,
                )
            continue
        if id(node) in sizes:
            continue
        if id(node) in ancestors:
            raise YamlLimitError("an alias refers to a value that contains it", node.start_mark)
        ancestors.add(id(node))
        stack.append((node, True))
        stack.extend((child, False) for child in _children(node) if id(child) not in sizes)


MERGE_TAG = "tag:yaml.org,2002:merge"


def _key_identity(node: yaml.Node, scalars: yaml.SafeLoader) -> tuple[str, Any] | None:
    """What makes two scalar keys the same key: their resolved tag and value (``1`` and ``0x1`` are one key,
    ``1`` and ``"1"`` two), or None for a key that is not a scalar, or a merge key (``<<``: the mapping may
    override the keys it merges)."""
    if not isinstance(node, yaml.ScalarNode) or node.tag == MERGE_TAG:
        return None
    try:
        value = scalars.construct_object(node)
        hash(value)
    except (yaml.YAMLError, ValueError, OverflowError, TypeError):
        value = node.value
    return node.tag, value


def _check_duplicate_keys(root: yaml.Node) -> None:
    """Refuse a mapping that gives one key twice, naming both lines (walks each node once, aliases included).

    Run before construction: PyYAML's merge keys (``<<: *base``) rewrite a mapping's entries while it is
    constructed, and a key that overrides a merged one is allowed.
    """
    seen: set[int] = set()
    scalars = Loader("")
    stack: list[tuple[yaml.Node, tuple[str, ...]]] = [(root, ())]
    while stack:
        node, path = stack.pop()
        if id(node) in seen:
            continue
        seen.add(id(node))
        if isinstance(node, yaml.SequenceNode):
            stack.extend((child, (*path, str(number))) for number, child in enumerate(node.value))
        elif isinstance(node, yaml.MappingNode):
            first: dict[tuple[str, Any], yaml.Node] = {}
            for key, value in node.value:
                identity = _key_identity(key, scalars)
                name = str(key.value)[:60] if isinstance(key, yaml.ScalarNode) else "?"
                if identity is not None and identity in first:
                    lines = (first[identity].start_mark.line + 1, key.start_mark.line + 1)
                    raise DuplicateKeyError(
                        f"key {shown(key.value, 60)} is given twice, at lines {lines[0]} and {lines[1]} "
                        "(YAML would keep the later value silently): remove one",
                        key.start_mark,
                        ".".join((*path, name)),
                    )
                if identity is not None:
                    first[identity] = key
                stack.append((value, (*path, name)))


def _top_level_key(root: yaml.Node, node: yaml.Node) -> str | None:
    """The top-level key whose value holds ``node`` (by position in the text), if any."""
    if not isinstance(root, yaml.MappingNode):
        return None
    for key, value in root.value:
        if value.start_mark.index <= node.start_mark.index <= value.end_mark.index:
            return str(key.value)[:60] if isinstance(key.value, str) else None
    return None


def shown(value: Any, limit: int = 80) -> str:
    """A bounded ``repr`` of a user value for a message: at most a few items per level, three levels deep and
    ``limit`` characters (a repr of a large or alias-expanded value costs time and memory).

    >>> shown(list(range(1000)))
    '[0, 1, 2, 3, 4, 5, ...]'
    >>> shown("x" * 1000, 20)
    "'xxxxxxxxxxxxxxxx..."
    """
    bounded = reprlib.Repr()
    bounded.maxlevel, bounded.maxstring, bounded.maxother, bounded.maxlong = 3, limit, limit, limit
    text = bounded.repr(value) if not isinstance(value, str) else repr(value[: limit + 1])
    return text if len(text) <= limit else text[: limit - 3] + "..."


class YamlLocator:
    """Finds the line of a key path (``transfer.1.source``) in a YAML document's node tree."""

    def __init__(self, text: str) -> None:
        try:
            self._root = yaml.compose(text, Loader=Loader)
        except (yaml.YAMLError, RecursionError, ValueError):  # ValueError: text libyaml cannot encode
            self._root = None

    def line(self, path: Sequence[str | int]) -> int | None:
        """1-based line of the deepest node of ``path`` found (the key of a mapping entry)."""
        node, line = self._root, None
        for part in path:
            if isinstance(node, yaml.MappingNode):
                match = [(k, v) for k, v in node.value if str(k.value) == str(part)]
                if not match:
                    break
                line, node = match[0][0].start_mark.line + 1, match[0][1]
            elif isinstance(node, yaml.SequenceNode) and str(part).isdigit() and int(part) < len(node.value):
                node = node.value[int(part)]
                line = node.start_mark.line + 1
            else:
                break
        return line


def split_path(key_path: str) -> list[str | int]:
    """``"transfer.1.source"`` -> ``["transfer", 1, "source"]``."""
    return [int(p) if p.isdigit() else p for p in key_path.split(".") if p]


@dataclass(frozen=True)
class Origin:
    """Where an experiment's keys are written: its file and, for a source given by reference, that file."""

    path: Path | None
    locator: YamlLocator
    source_path: Path | None = None
    source_locator: YamlLocator | None = None

    def error(self, key_path: str, message: str, hint: str | None = None) -> ConfigError:
        """A ConfigError at ``key_path`` with the file and line where that key is written."""
        parts = split_path(key_path)
        if self.source_path is not None and self.source_locator is not None and parts[:1] == ["source"]:
            file, line = str(self.source_path), self.source_locator.line(parts[1:])
            element = ".".join(str(p) for p in parts[1:]) or "source"
        else:
            file, line, element = str(self.path) if self.path else None, self.locator.line(parts), key_path
        return ConfigError(message, file=file, line=line, element=element or None, hint=hint)


def read_yaml(path: Path) -> tuple[str, Any]:
    """Text and parsed data of a YAML file; unreadable, too large or malformed: a ConfigError (the line)."""
    try:
        size = path.stat().st_size
        if size > MAX_YAML_BYTES:
            message = f"the file is {size:,} bytes; an experiment file is at most {MAX_YAML_BYTES:,}"
            raise ConfigError(message, file=str(path))
        text = path.read_text(encoding="utf-8")
    except OSError as err:
        raise ConfigError(f"cannot read the experiment file: {err.strerror}", file=str(path)) from None
    except UnicodeDecodeError as err:
        raise ConfigError(f"not a UTF-8 text file: {err.reason}", file=str(path)) from None
    return text, parse_yaml(text, str(path))


def parse_yaml(text: str, file: str | None) -> Any:
    """The data of a YAML document (:func:`load_bounded`); malformed or beyond a bound -> ConfigError."""
    try:
        return load_bounded(text)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        line = mark.line + 1 if mark is not None else None
        problem = getattr(err, "problem", None) or (str(err).splitlines() or [""])[0]  # not "in <string>"
        context, context_mark = getattr(err, "context", None), getattr(err, "context_mark", None)
        if context and context_mark is not None and context_mark.line + 1 != line:
            problem += f" ({context} at line {context_mark.line + 1})"
        element = getattr(err, "element", None)
        raise ConfigError(f"invalid YAML: {problem}", file=file, line=line, element=element) from None


def dump_yaml(data: Any) -> str:
    """``data`` as a YAML document (block style, keys in their order), as :func:`load_bounded` reads it."""
    return yaml.safe_dump(data, sort_keys=False)


def with_line(err: ConfigError, locator: YamlLocator) -> ConfigError:
    """``err`` with the line of its key path added."""
    if err.element and err.line is None:
        err.line = locator.line(split_path(err.element))
    return err
