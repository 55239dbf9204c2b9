"""Text made safe for a terminal: control and format characters escaped, length bounded."""

from __future__ import annotations

import pytest
from twinarm.schemas._text import MESSAGE_LIMIT, printable


@pytest.mark.parametrize(
    "text, shown",
    [
        ("unknown field `speed`", "unknown field `speed`"),
        ("\x1b[31mred\x1b[0m", "\\x1b[31mred\\x1b[0m"),
        ("line\r\nnext\ttab", "line\\x0d\\x0anext\\x09tab"),
        ("\x00\x7f\x9b", "\\x00\\x7f\\x9b"),  # NUL, DEL, the C1 control sequence introducer
        ("abc\u202edef\u2066", "abc\\u202edef\\u2066"),  # bidi override and isolate
        ("a\u2028b", "a\\u2028b"),  # line separator
        ("no\u00a0break, é, 平面", "no\u00a0break, é, 平面"),  # printable text and spaces stay
        ("\U000e0001tag", "\\U000e0001tag"),
    ],
)
def test_control_and_format_characters_are_escaped(text: str, shown: str) -> None:
    assert printable(text) == shown


def test_long_text_is_cut_with_an_ellipsis() -> None:
    assert printable("x" * 5000) == "x" * (MESSAGE_LIMIT - 3) + "..."
    assert printable("\x1b" * 1000, limit=10) == "\\x1b\\x1..."
    assert printable("x" * MESSAGE_LIMIT) == "x" * MESSAGE_LIMIT
