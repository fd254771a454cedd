"""Sweeps: an experiment file run at every combination of override values, one run directory per point.

Overrides are written as Hydra writes them, over the keys of the experiment file (dotted paths; a list
item by its position, ``transfer.0.tau``): one value with ``key=value``, several with ``-m key=v1,v2``
(commas inside brackets or quotes do not split), a range with ``-m key=range(a,b[,step])`` (``b``
excluded, as Python's ``range``; decimals allowed). A value is read as YAML: ``0.1``, ``calibrated``,
``{schedule: linear, start: 0.9, end: 0.0, episodes: 2000}``. An override edits the file's data as the
user would: a key the file does not write is added, a ``learning`` key reaches a source that inherits
the experiment's learning. Each point is then checked by the experiment schema
(:func:`kcf.config.schema.parse_experiment`'s checks): an unknown key names its near match and the
override that wrote it.

A point keeps the experiment's name, so its seeds are those of ``kcf run`` on the same file with the same
values (:func:`kcf.experiment.plan.derive_seed` takes the name): the points of a sweep share their random
numbers, and a point equals the single run bit for bit.

>>> split_values("0.1,[1,2],'a,b'")
['0.1', '[1,2]', "'a,b'"]
>>> range_values("range(0.1,0.5,0.2)"), range_values("range(1,4)")
([0.1, 0.3], [1, 2, 3])
"""

from __future__ import annotations

import csv
import io
import itertools
import json
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from kcf.config.rules import validate_model
from kcf.config.schema import ExperimentConfig, ExperimentFile, check_experiment, prepared_data
from kcf.config.yamlfile import parse_yaml, read_yaml
from kcf.errors import ConfigError

MAX_POINTS = 1000
"""Most points of one sweep (each is a whole experiment)."""
METRICS = ("JS", "RJS", "DCS", "RDCS")
"""The figures of the sweep table, one row per point (mean and interval over seeds)."""
RANGE = re.compile(r"range\(([^,()]+),([^,()]+)(?:,([^,()]+))?\)")


@dataclass(frozen=True)
class Override:
    """One ``key=value`` (``values`` has one item) or ``-m key=v1,v2,...`` (the sweep's axis)."""

    key: str
    values: tuple[Any, ...]
    text: str  # as written, for messages


@dataclass(frozen=True)
class SweepPoint:
    """One combination of the swept values and the experiment it makes."""

    label: str  # its run directory's name
    values: dict[str, Any]  # swept key -> value
    loaded: ExperimentFile


def split_values(text: str) -> list[str]:
    """``text`` split at the commas outside brackets, braces, parentheses and quotes."""
    parts, depth, quote, current = [], 0, "", ""
    for char in text:
        if quote:
            quote = "" if char == quote else quote
        elif char in "'\"":
            quote = char
        elif char in "([{":
            depth += 1
        elif char in ")]}":
            depth -= 1
        elif char == "," and depth == 0:
            parts.append(current)
            current = ""
            continue
        current += char
    return [*parts, current]


def range_values(text: str) -> list[Any] | None:
    """The values of ``range(a,b[,step])`` (None if ``text`` is no range); a ConfigError for a bad one."""
    match = RANGE.fullmatch(text.replace(" ", ""))
    if match is None:
        return None
    try:
        start, stop, step = (float(part) if part else 1.0 for part in match.groups())
    except ValueError:
        raise ConfigError(f"{text}: a range takes numbers", element="override") from None
    if step == 0 or not all(map(math.isfinite, (start, stop, step))) or (stop - start) / step > MAX_POINTS:
        raise ConfigError(f"{text}: needs a step that is not 0 and at most {MAX_POINTS} values")
    count = max(0, math.ceil((stop - start) / step - 1e-9))
    values = [round(start + i * step, 10) for i in range(count)]
    whole = all(float(p).is_integer() for p in (start, step))
    return [int(v) for v in values] if whole else values


def parse_override(text: str, *, multi: bool) -> Override:
    """``key=value`` (``multi``: ``key=v1,v2`` or a range) as an :class:`Override`; a ConfigError naming
    the override when it has no ``=``, an empty key, or no value."""
    key, equals, raw = text.partition("=")
    key = key.strip()
    if not equals or not key or not re.fullmatch(r"[A-Za-z0-9_]+(\.[A-Za-z0-9_]+)*", key):
        raise ConfigError(
            "expected key=value with a dotted key (learning.tau=0.3)", element=f"override {text!r}"
        )
    ranged = range_values(raw.strip()) if multi else None
    items = ranged if ranged is not None else [
        parse_yaml(part, f"override {text!r}") for part in (split_values(raw) if multi else [raw])
    ]
    if not items:
        raise ConfigError("the range holds no value", element=f"override {text!r}")
    return Override(key, tuple(items), text)


def set_key(data: dict[str, Any], override: Override, value: Any) -> None:
    """Write ``value`` at the dotted key (mappings created on the way, list items by position)."""
    *parents, last = override.key.split(".")
    node: Any = data
    for depth, part in enumerate([*parents, last]):
        here = ".".join(override.key.split(".")[: depth + 1])
        if isinstance(node, list):
            if not part.isdigit() or int(part) >= len(node):
                raise ConfigError(f"{here}: no item {part} in a list of {len(node)}", element=override.text)
            index: Any = int(part)
        elif isinstance(node, dict):
            index = part
        else:
            raise ConfigError(f"{here}: its parent is a single value, not a mapping", element=override.text)
        if depth == len(parents):
            node[index] = value
        else:
            if isinstance(node, dict) and node.get(index) is None:
                node[index] = {}
            node = node[index]


def _load_point(path: Path, text: str, settings: list[tuple[Override, Any]]) -> ExperimentFile:
    """The experiment of ``path`` with the overrides written in, checked by the experiment schema."""
    data, origin = prepared_data(text, str(path), path.resolve().parent)
    for override, value in settings:
        set_key(data, override, value)
    try:
        config = validate_model(ExperimentConfig, data, file=str(path))
        loaded = ExperimentFile(config, origin)
        check_experiment(loaded)
    except ConfigError as err:
        element = err.element or ""
        for override, value in settings:
            if element == override.key or element.startswith(override.key + ".") or (
                override.key.startswith(element + ".") and element
            ):
                written = f"{override.key}={json.dumps(value, default=str)}"
                raise ConfigError(
                    err.message, file=str(path), element=f"{element} (override {written})", hint=err.hint
                ) from None
        raise origin.error(element, err.message, err.hint) from None
    return loaded


def _label(number: int, values: dict[str, Any]) -> str:
    """A run directory name: the point's number and its values (``03-tau=0.5_preset=calibrated``; a mapping
    by its values: ``tau=linear-0.9-0.0-2000``). The number keeps names distinct when values are cut."""

    def shown(value: Any) -> str:
        if isinstance(value, dict):
            return "-".join(shown(item) for item in value.values())
        text = value if isinstance(value, str) else json.dumps(value, default=str)
        return re.sub(r"[^A-Za-z0-9_.-]+", "-", text).strip("-")

    parts = [f"{key.rsplit('.', 1)[-1]}={shown(value)}" for key, value in values.items()]
    return f"{number:02d}-{'_'.join(parts)}"[:120]


def sweep_points(path: Path, singles: list[str], multis: list[str]) -> list[SweepPoint]:
    """Every point of the sweep of ``path`` (the product of the ``-m`` axes, in their order), each
    experiment loaded and checked before any is run."""
    single = [parse_override(text, multi=False) for text in singles]
    return build_points(path, single, [parse_override(text, multi=True) for text in multis])


def build_points(
    path: Path, single: list[Override], axes: list[Override], names: list[str] | None = None
) -> list[SweepPoint]:
    """The points of parsed overrides (see :func:`sweep_points`); ``names``: the run directory name of each
    point instead of its values."""
    keys = [override.key for override in [*single, *axes]]
    twice = sorted({key for key in keys if keys.count(key) > 1})
    if twice:
        raise ConfigError(f"{twice[0]} is overridden twice", element="overrides")
    count = math.prod(len(axis.values) for axis in axes)
    if count > MAX_POINTS:
        raise ConfigError(f"{count:,} points; a sweep holds at most {MAX_POINTS:,}", element="overrides")
    text, _ = read_yaml(path)
    points = []
    for number, combination in enumerate(itertools.product(*(axis.values for axis in axes))):
        settings = [(o, o.values[0]) for o in single] + list(zip(axes, combination, strict=True))
        values = {axis.key: value for axis, value in zip(axes, combination, strict=True)}
        label = f"{number:02d}-{names[number]}" if names else _label(number, values)
        points.append(SweepPoint(label, values, _load_point(path, text, settings)))
    return points


def point_row(point: SweepPoint, run_dir: Path, metrics: tuple[str, ...] = METRICS) -> dict[str, Any]:
    """One row of the sweep table: the point's values and, from its ``metrics.json`` (written by the
    runner with :mod:`kcf.results.metrics`), each metric's mean and interval bounds."""
    (entry,) = json.loads((run_dir / "metrics.json").read_text(encoding="utf-8")).values()
    row: dict[str, Any] = {"point": point.label, **point.values}
    for name in metrics:
        estimate = entry[name]
        row |= {name: estimate["mean"], f"{name}_low": estimate["ci_low"]}
        row[f"{name}_high"] = estimate["ci_high"]
    row["seeds"], row["confidence"] = len(entry["seeds"]), entry["confidence"]
    return row


def format_cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.6g}"
    return value if isinstance(value, str) else json.dumps(value, default=str)


def interval_cell(row: dict[str, Any], metric: str) -> str:
    """``mean [low, high]`` of ``metric`` in a table row."""
    low, high = format_cell(row[f"{metric}_low"]), format_cell(row[f"{metric}_high"])
    return f"{format_cell(row[metric])} [{low}, {high}]"


def points_csv(rows: list[dict[str, Any]]) -> str:
    """The sweep table as CSV (one row per point; an interval bound is empty when undefined)."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(list(rows[0]))
    for row in rows:
        writer.writerow([format_cell(value) for value in row.values()])
    return buffer.getvalue()


def sweep_markdown(name: str, rows: list[dict[str, Any]], keys: list[str], figures: list[str]) -> str:
    """``sweep.md``: the table (mean [low, high] per metric) and the sensitivity figures."""
    from kcf.results.report import markdown_table

    header = ["point", *keys, *METRICS]
    body = [
        [row["point"], *(format_cell(row[key]) for key in keys)]
        + [interval_cell(row, metric) for metric in METRICS]
        for row in rows
    ]
    seeds = "/".join(str(n) for n in sorted({row["seeds"] for row in rows}))
    levels = "/".join(f"{100 * c:g} %" for c in sorted({row["confidence"] for row in rows}))
    lines = [f"# Sweep of {name}", "", f"Mean over {seeds} seeds [{levels} confidence interval of the mean] "
             "of each metric, per point (each point is a run directory of this folder).", ""]  # fmt: skip
    lines += [markdown_table(header, body), ""]
    lines += [f"![{figure}]({figure})" for figure in figures]
    return "\n".join(lines) + "\n"
