"""The commands' ``--help`` text: their module docstrings with the reStructuredText markup removed."""

from __future__ import annotations

import re

_ROLE = re.compile(r":(?:mod|func|class|meth|data|attr|obj|exc|ref|doc):`(~?)([^`<]*?)(?:\s*<[^>]*>)?`")
_LITERAL = re.compile(r"``([^`]+)``")


def plain_text(doc: str | None) -> str:
    """``doc`` as plain text: ````code```` -> ``code``, ``:mod:`a.b``` -> ``a.b``,
    ``:func:`~a.b``` -> ``b`` (the role's shown name), ``*item*`` bullets kept."""
    if not doc:
        return ""

    def role(m: re.Match) -> str:
        name = m[2].strip()
        return name.rsplit(".", 1)[-1] if m[1] else name

    return _LITERAL.sub(r"\1", _ROLE.sub(role, doc))
