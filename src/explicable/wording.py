"""Words for counts in messages: ``plural(1, "plan")`` is "1 plan", ``plural(2, "plan")``
"2 plans"; and docstrings made plain text for the command line's help (:func:`plain`)."""

from __future__ import annotations

import re


def plural(count: int, noun: str, many: str | None = None) -> str:
    """``count`` and ``noun``, in the plural (``many``, default ``noun + "s"``) unless
    ``count`` is 1."""
    return f"{count} {noun if count == 1 else (many or noun + 's')}"


_ROLE = re.compile(r":[\w:]+:`(~?)([^`<]*?)(?:\s*<[^>]*>)?`")


def plain(text: str) -> str:
    """reStructuredText's inline markup of a docstring made plain for a terminal:
    ````code```` -> ``code``, ``:role:`~a.b.name``` -> ``name``, ``:role:`text <target>```
    -> ``text``, ``*emphasis*`` -> ``emphasis``."""
    def role(m: re.Match[str]) -> str:
        target = m.group(2).strip()
        return target.rsplit(".", 1)[-1] if m.group(1) else target

    text = _ROLE.sub(role, text)
    text = re.sub(r"``([^`]+)``", r"\1", text)
    return re.sub(r"(?<![\w*])\*([^*\s][^*]*)\*(?![\w*])", r"\1", text)
