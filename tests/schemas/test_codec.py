"""Encoding resolution and the error codes of the contract."""

from __future__ import annotations

import pytest
from twinarm.schemas import codes
from twinarm.schemas._codec import JSON, MSGPACK, UnsupportedEncodingError, encode, resolve_encoding


@pytest.mark.parametrize(
    "declared, payload, expected",
    [
        ("application/json", b"\x81", JSON),
        ("text/json", b"", JSON),
        ("application/msgpack", b"{", MSGPACK),
        ("application/x-msgpack;schema", b"", MSGPACK),
        (None, b'{"start": []}', JSON),
        ("zenoh/bytes", b'  {"start": []}', JSON),
        ("zenoh/bytes", encode({"start": []}, MSGPACK), MSGPACK),
        ("text/plain", b"not json", JSON),
        (None, b"", JSON),
    ],
)
def test_resolve_encoding(declared, payload, expected) -> None:
    assert resolve_encoding(declared, payload) == expected


def test_an_unsupported_encoding_is_named() -> None:
    with pytest.raises(UnsupportedEncodingError) as error:
        resolve_encoding("application/cbor", b"\xa0")
    assert str(error.value) == (
        "unsupported encoding 'application/cbor': send application/json or application/msgpack"
    )


def test_the_contract_repeats_every_planner_code() -> None:
    from twinarm.planner._errors import CODES

    assert codes.PLANNER_CODES == CODES


def test_codes_are_unique_upper_case_words() -> None:
    assert len(set(codes.CODES)) == len(codes.CODES)
    assert all(code.isupper() and " " not in code for code in codes.CODES)


# --- duplicate keys ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    "value, found",
    [
        ({"start": [1.0, 2.0], "goal": [], "options": {"sample_period": 0.1}}, None),
        (
            {
                "a": [{"b": 1}, {"c": 2}],
                "d": "e" * 300,
                "f": None,
                "g": True,
                "h": -(2**40),
                "i": 2**63,
                "j": b"\x00" * 70_000,
                "k": 1.5,
            },
            None,
        ),
    ],
)
@pytest.mark.parametrize("encoding", [JSON, MSGPACK])
def test_no_duplicate_key_in_ordinary_payloads(value, found, encoding: str) -> None:
    from twinarm.schemas._codec import duplicate_key

    if encoding == JSON and any(isinstance(v, bytes) for v in value.values()):
        value = {k: v for k, v in value.items() if not isinstance(v, bytes)}
    assert duplicate_key(encode(value, encoding), encoding) is found


@pytest.mark.parametrize(
    "data, found",
    [
        (b'{"start": [], "start": []}', ("$", "start")),
        (b'{"start":[],"start":[]}', ("$", "start")),  # as msgspec writes, no spaces
        (b'{"a":{"b":1,"b":1}}', ("$.a", "b")),
        (b'{"options": {"sample_period": 1, "sample_period": 2}}', ("$.options", "sample_period")),
        (b'{"a": [{"x": 1}, {"y": 1, "y": 2}]}', ("$.a[1]", "y")),
        (b'{"a": {"b": 1, "b": 1}, "a": 2}', ("$", "a")),
    ],
)
def test_a_duplicate_json_key_is_found_with_its_path(data: bytes, found) -> None:
    from twinarm.schemas._codec import duplicate_key

    assert duplicate_key(data, JSON) == found


@pytest.mark.parametrize(
    "data, found",
    [
        (b"\x82\xa5start\x90\xa5start\x90", ("$", "start")),  # fixmap, fixstr
        (b"\xde\x00\x02\xd9\x05start\xc0\xd9\x05start\xc0", ("$", "start")),  # map16, str8
        (
            b"\x81\xa7options\xdf\x00\x00\x00\x02\xa1v\xcb"
            + b"\x00" * 8
            + b"\xa1v\xca"
            + b"\x00" * 4,
            ("$.options", "v"),
        ),  # map32, float64 and float32 values
        (b"\x82\xa1a\xdc\x00\x02\xc4\x02xy\xd6\x01abcd\xa1b\xa1c", None),  # array16, bin8, fixext4
    ],
)
def test_a_duplicate_msgpack_key_is_found_with_its_path(data: bytes, found) -> None:
    from twinarm.schemas._codec import duplicate_key

    assert duplicate_key(data, MSGPACK) == found
