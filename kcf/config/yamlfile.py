r"""Reading experiment YAML files with the line of every key path, for errors users can act on.

:class:`YamlLocator` finds the line of a key path (``transfer.1.source``) in PyYAML's node tree;
:class:`Origin` turns a key path into a :class:`~kcf.errors.ConfigError` naming the file and that line
(for a source given by reference, the source file).

Reading is bounded (:func:`load_bounded`): a file of at most :data:`MAX_YAML_BYTES`, a document that expands
to at most :data:`MAX_YAML_VALUES` values once its aliases are followed (a 1.3 KB "billion laughs" of nested
``&anchor`` / ``*alias`` would otherwise expand to hundreds of millions), no recursive alias, no nesting
deeper than Python's recursion allows. A value shown in a message goes through :func:`shown`, which bounds it.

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


class YamlLimitError(yaml.MarkedYAMLError):
    """A document beyond a bound of :func:`load_bounded`; ``element`` is the top-level key concerned."""

    def __init__(self, problem: str, mark: yaml.Mark | None = None, element: str | None = None) -> None:
        super().__init__(problem=problem, problem_mark=mark)
        self.element = element


def load_bounded(text: str) -> Any:
    """``yaml.safe_load(text)`` within the bounds of the module docstring.

    Raises:
        yaml.YAMLError: malformed YAML, or :class:`YamlLimitError` for a document beyond a bound.
    """
    _check_flow_depth(text, MAX_FLOW_DEPTH)
    loader = yaml.SafeLoader(text)
    try:
        root = loader.get_single_node()
        if root is None:
            return None
        _check_expansion(root, MAX_YAML_VALUES)
        return loader.construct_document(root)
    except RecursionError:
        raise YamlLimitError("the document is nested too deeply") from None
    except (ValueError, OverflowError) as err:  # an integer of over 4,300 digits, a date like 2001-02-30
        raise YamlLimitError(f"a value cannot be read: {str(err)[:200]}") from None
    finally:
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
            self._root = yaml.compose(text, Loader=yaml.SafeLoader)
        except (yaml.YAMLError, RecursionError):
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
        problem = getattr(err, "problem", None) or str(err)
        context, context_mark = getattr(err, "context", None), getattr(err, "context_mark", None)
        if context and context_mark is not None and context_mark.line + 1 != line:
            problem += f" ({context} at line {context_mark.line + 1})"
        element = getattr(err, "element", None)
        raise ConfigError(f"invalid YAML: {problem}", file=file, line=line, element=element) from None


def with_line(err: ConfigError, locator: YamlLocator) -> ConfigError:
    """``err`` with the line of its key path added."""
    if err.element and err.line is None:
        err.line = locator.line(split_path(err.element))
    return err
