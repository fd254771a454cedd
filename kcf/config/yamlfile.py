r"""Reading experiment YAML files with the line of every key path, for errors users can act on.

:class:`YamlLocator` finds the line of a key path (``transfer.1.source``) in PyYAML's node tree;
:class:`Origin` turns a key path into a :class:`~kcf.errors.ConfigError` naming the file and that line
(for a source given by reference, the source file).

>>> YamlLocator("a:\n  b: [1, 2]\n").line(["a", "b", 1])
2
>>> str(Origin(Path("x.yaml"), YamlLocator("a:\n  b: 1\n")).error("a.b", "bad"))
'x.yaml:2: a.b: bad'
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from kcf.errors import ConfigError


class YamlLocator:
    """Finds the line of a key path (``transfer.1.source``) in a YAML document's node tree."""

    def __init__(self, text: str) -> None:
        try:
            self._root = yaml.compose(text)
        except yaml.YAMLError:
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
    """Text and parsed data of a YAML file; unreadable or malformed -> ConfigError with the line."""
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as err:
        raise ConfigError(f"cannot read the experiment file: {err.strerror}", file=str(path)) from None
    return text, parse_yaml(text, str(path))


def parse_yaml(text: str, file: str | None) -> Any:
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        line = mark.line + 1 if mark is not None else None
        problem = getattr(err, "problem", None) or str(err)
        context, context_mark = getattr(err, "context", None), getattr(err, "context_mark", None)
        if context and context_mark is not None and context_mark.line + 1 != line:
            problem += f" ({context} at line {context_mark.line + 1})"
        raise ConfigError(f"invalid YAML: {problem}", file=file, line=line) from None


def with_line(err: ConfigError, locator: YamlLocator) -> ConfigError:
    """``err`` with the line of its key path added."""
    if err.element and err.line is None:
        err.line = locator.line(split_path(err.element))
    return err
