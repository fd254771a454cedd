"""Every error of an experiment file at once: ``kcf validate``'s KCF-EXPERIMENT check.

``kcf run`` stops at the first error (:func:`kcf.config.schema.parse_experiment`); a CI gate should list
them all. :func:`experiment_errors` runs the same schema (the same models, the same checks across keys, the
same messages, files and lines), collecting every error of the models instead of the first.

>>> for error in experiment_errors("name: x\\nwindw: 3\\nepisods: 9\\n", file="x.yaml")[:2]:
...     print(error)
x.yaml:2: windw: unknown key; did you mean 'window'?
x.yaml:3: episods: unknown key; did you mean 'episodes'?
"""

from __future__ import annotations

from pathlib import Path

from kcf.config.rules import model_errors
from kcf.config.schema import (
    ExperimentConfig,
    ExperimentFile,
    SourceConfig,
    check_experiment,
    is_source_task,
    prepared_data,
)
from kcf.config.yamlfile import Origin, YamlLocator, parse_yaml
from kcf.errors import ConfigError


def experiment_errors(
    text: str, *, file: str | None = None, base_dir: Path | None = None
) -> list[ConfigError]:
    """Every error :func:`~kcf.config.schema.parse_experiment` would find in an experiment (or in a
    source-task file: its :class:`~kcf.config.schema.SourceConfig`), each naming its file and line; [] when
    ``kcf run`` would accept it. The checks across keys run once the models pass (they need the values)."""
    try:
        data = parse_yaml(text, file)
        if is_source_task(data):
            origin = Origin(Path(file) if file else None, YamlLocator(text))
            _, errors = model_errors(SourceConfig, data, file=file)
            return [origin.error(e.element or "", e.message, e.hint) for e in errors]
        data, origin = prepared_data(text, file, base_dir)
        config, errors = model_errors(ExperimentConfig, data, file=file)
        if errors or config is None:
            return [origin.error(e.element or "", e.message, e.hint) for e in errors]
        check_experiment(ExperimentFile(config, origin))
    except ConfigError as err:
        return [err]
    return []
