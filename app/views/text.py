"""User text on the page: every string that comes from a file, a column, metadata or a
library entry goes through :func:`md_text` before it joins a Markdown pane.

Panel's Markdown panes pass raw HTML through (CommonMark allows it), so a file named
``<img src=x onerror="alert(1)">.csv`` would become an element with an event handler. Here
HTML's special characters become entities and Markdown's punctuation is backslash-escaped, so
the text renders exactly as typed and can form neither markup nor a link, emphasis or table
cell.
"""

from __future__ import annotations

_ENTITIES = {"&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;", "'": "&apos;"}
_MARKDOWN = set("\\`*_{}[]()#!|~")


def md_text(value: object) -> str:
    """``value`` as literal text inside Markdown (HTML entities, escaped punctuation)."""
    out = []
    for ch in str(value):
        if ch in _ENTITIES:
            out.append(_ENTITIES[ch])
        elif ch in _MARKDOWN:
            out.append("\\" + ch)
        elif ch in "\r\x00":
            continue
        else:
            out.append(ch)
    return "".join(out)


def md_lines(values: list[str]) -> str:
    """A Markdown bullet list of literal texts."""
    return "\n".join(f"- {md_text(v)}" for v in values)
