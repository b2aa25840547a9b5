"""Text that people type: checked on the way in, neutralised on the way out.

* :func:`clean_name` — a name as typed: NFC-normalised, runs of white space made one space;
  refused (``ValueError`` with the reason) when it holds invalid Unicode (a lone surrogate),
  control characters (C0/C1, NUL, ESC, DEL), line or paragraph separators or bidirectional
  controls (right-to-left override etc.).
* :func:`valid_unicode` — ``ValueError`` for a string that cannot be UTF-8 (lone surrogates).
* :func:`printable` — any string made safe for a terminal: every character that is not
  printable (controls, escapes, bidirectional controls, surrogates) is shown as ``\\uXXXX``.
"""

from __future__ import annotations

import unicodedata

#: bidirectional formatting characters (embeddings, overrides, isolates, marks)
BIDI = frozenset("\u061c\u200e\u200f\u202a\u202b\u202c\u202d\u202e\u2066\u2067\u2068\u2069")


def valid_unicode(text: str) -> str:
    """``text`` if it encodes as UTF-8; ``ValueError`` for a lone surrogate."""
    try:
        text.encode("utf-8")
    except UnicodeEncodeError as exc:
        raise ValueError(f"invalid Unicode (a lone surrogate at character {exc.start + 1})"
                         ) from None
    return text


def _bad(ch: str) -> str | None:
    if ch in BIDI:
        return f"a bidirectional control character (U+{ord(ch):04X})"
    cat = unicodedata.category(ch)
    if cat == "Cc":
        return f"a control character (U+{ord(ch):04X})"
    if cat in ("Zl", "Zp"):
        return f"a line separator (U+{ord(ch):04X})"
    if cat == "Cs":
        return "invalid Unicode (a lone surrogate)"
    return None


def clean_name(text: str, limit: int) -> str:
    """The name to store (see the module doc); ``ValueError`` naming the first problem."""
    valid_unicode(text)
    text = unicodedata.normalize("NFC", text)
    for i, ch in enumerate(text, 1):
        if ch in "\t\n\r ":
            continue
        why = _bad(ch)
        if why:
            raise ValueError(f"must not contain {why} (character {i})")
    text = " ".join(text.split())
    if not text:
        raise ValueError("must not be empty")
    if len(text) > limit:
        raise ValueError(f"longer than {limit} characters")
    return text


def printable(text: str) -> str:
    """``text`` with every non-printable character written as ``\\uXXXX`` (safe to print)."""
    out = []
    for ch in text:
        if ch == " " or (ch.isprintable() and ch not in BIDI):
            out.append(ch)
        else:
            out.append(f"\\u{ord(ch):04x}" if ord(ch) <= 0xFFFF else f"\\U{ord(ch):08x}")
    return "".join(out)
