"""``kcf validate``: ontology checks for CI and for Protégé users.

The library returns a :class:`ValidationReport`; the CLI (:mod:`kcf.commands.validate`) renders it
(:mod:`kcf.validate.formats`) and maps it to an exit status. See docs/validate.md for the checks table.
"""

from kcf.validate.findings import CHECKS, CheckInfo, Finding, Severity, ValidationReport
from kcf.validate.runner import validate

__all__ = ["CHECKS", "CheckInfo", "Finding", "Severity", "ValidationReport", "validate"]
