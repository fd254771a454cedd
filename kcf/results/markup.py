"""Text from run data made safe for a file name or a page: figure file names, Markdown and HTML text.

A condition name is a key of ``metrics.json``, which anyone may edit, so it is hostile input: ``../../PWN``
must not become a path outside the report folder, nor ``<script>`` or ``|`` markup in report.md.

A figure's file name is :func:`figure_stem`, which *sanitises* rather than refuses: the name itself when it
is one plain file name (every name ``kcf run`` accepts but ``overview``, the overview's own file), else the
name with every other character replaced and a hash of the original appended. Refusing would make the report
of real results fail over a display name (an older or hand-edited ``metrics.json``); the hash keeps apart
two names that sanitise alike. Text is escaped for its page: :func:`markdown_text` for report.md,
:func:`html_text` for report.html (the figure titles escape matplotlib's ``$`` in :mod:`kcf.results.plots`).
"""

from __future__ import annotations

import hashlib
import html
import re

PLAIN_STEM = re.compile(r"[A-Za-z0-9_-][A-Za-z0-9_.-]{0,99}")
"""A figure name used as it is: no separator, no leading dot, at most 100 characters."""
OVERVIEW = "overview"
CONTROL = re.compile(r"[\x00-\x1f\x7f-\x9f]")
MARKDOWN_SPECIAL = re.compile(r"[\\`*_|~$]|\](?=[(\[])")
"""What Markdown (CommonMark, GitHub's tables and math) would read as markup: emphasis, code, cell
separators, strike-through, math, and a ``]`` that closes a link's text. ``<``, ``>`` and ``&`` become HTML
entities. Newlines are gone already (:func:`plain_text`): no line can start a heading or a link definition,
so a bracket that closes no link text (``2v1 [hunter1, hunter2]``) stays as it is."""


def figure_stem(name: str) -> str:
    """The figure file name for a condition ``name``: itself if plain, else sanitised plus a hash of it.

    >>> figure_stem("self_transfer"), figure_stem("v1.2")
    ('self_transfer', 'v1.2')
    >>> figure_stem("../../PWN")
    '_.._PWN-f4c9af8d23'
    >>> figure_stem("overview")  # the overview's own file
    'overview-bd445c462b'
    """
    if PLAIN_STEM.fullmatch(name) and name != OVERVIEW:
        return name
    plain = re.sub(r"[^A-Za-z0-9_.-]", "_", name).lstrip(".")[:80]
    digest = hashlib.sha256(name.encode("utf-8", "surrogatepass")).hexdigest()[:10]
    return f"{plain or 'condition'}-{digest}"


def plain_text(text: str) -> str:
    """One line of text UTF-8 can write: control characters become spaces, lone surrogates (from a JSON
    escape or an undecodable file name) backslash escapes.

    >>> plain_text("two\\nlines\\ud800")
    'two lines\\\\ud800'
    """
    return CONTROL.sub(" ", text).encode("utf-8", "backslashreplace").decode("utf-8")


def markdown_text(text: str) -> str:
    """``text`` as literal Markdown (:data:`MARKDOWN_SPECIAL`).

    >>> markdown_text("a|b <i>*x*</i> [l](u)")
    'a\\\\|b &lt;i&gt;\\\\*x\\\\*&lt;/i&gt; [l\\\\](u)'
    """
    escaped = html.escape(plain_text(text), quote=False)
    return MARKDOWN_SPECIAL.sub(lambda match: "\\" + match.group(), escaped)


def html_text(text: str) -> str:
    """``text`` as literal HTML.

    >>> html_text("<b>&</b>")
    '&lt;b&gt;&amp;&lt;/b&gt;'
    """
    return html.escape(plain_text(text))
