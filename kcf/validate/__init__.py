"""``kcf validate``: ontology checks for CI and for Protégé users.

The library returns a :class:`ValidationReport`; the CLI (:mod:`kcf.commands.validate`) renders it
(:mod:`kcf.validate.formats`) and maps it to an exit status. See docs/validate.md for the checks table.
The names below are imported on first use (:func:`kcf.lazy_export`): :mod:`kcf.validate.findings` is light.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from kcf import lazy_export

if TYPE_CHECKING:
    from kcf.validate.findings import CHECKS, CheckInfo, Finding, Severity, ValidationReport
    from kcf.validate.runner import validate

EXPORTS: dict[str, str] = {
    "CHECKS": "kcf.validate.findings",
    "CheckInfo": "kcf.validate.findings",
    "Finding": "kcf.validate.findings",
    "Severity": "kcf.validate.findings",
    "ValidationReport": "kcf.validate.findings",
    "validate": "kcf.validate.runner",
}
"""Public name -> the module defining it."""

__all__ = ["CHECKS", "CheckInfo", "Finding", "Severity", "ValidationReport", "validate"]


def __getattr__(name: str) -> Any:
    return lazy_export(__name__, EXPORTS, name)
