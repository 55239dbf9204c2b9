"""Text that is safe to show on a terminal: control characters escaped, length bounded.

Error messages quote what a request sent (an unknown field name, say); the command line prints
them. A raw ESC, carriage return or bidirectional override in such a quote would colour,
overwrite or reorder the user's terminal, so every message is passed through :func:`printable`
by the service that writes it and by the command line that prints it.
"""

from __future__ import annotations

import unicodedata

MESSAGE_LIMIT = 1024
"""Longest message text, characters; a longer one is cut and ends with :data:`ELLIPSIS`."""
ELLIPSIS = "..."


def printable(text: str, limit: int = MESSAGE_LIMIT) -> str:
    """``text`` with every control or format character (C0 including newline and tab, DEL,
    C1, bidi controls such as U+202E, line and paragraph separators, unassigned code points)
    written as a ``\\x1b`` / ``\\u202e`` escape, and cut to ``limit`` characters. Printable
    text (spaces included) is returned as it is."""
    if text.isprintable() and len(text) <= limit:
        return text
    escaped = "".join(_escape(char) for char in text)
    if len(escaped) > limit:
        escaped = escaped[: max(limit - len(ELLIPSIS), 0)] + ELLIPSIS
    return escaped


def _escape(char: str) -> str:
    if char.isprintable():
        return char
    if unicodedata.category(char) == "Zs":  # a space character: harmless
        return char
    code = ord(char)
    return (
        f"\\x{code:02x}"
        if code < 0x100
        else f"\\u{code:04x}"
        if code < 0x10000
        else f"\\U{code:08x}"
    )


__all__ = [
    "ELLIPSIS",
    "MESSAGE_LIMIT",
    "printable",
]
