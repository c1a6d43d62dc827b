"""The JSON nesting screen: exact depth, strings and escapes, the per-message screen."""

import json

import pytest

from cptlogs.ingest.jsondepth import depth, first_too_deep


@pytest.mark.parametrize(("text", "expected"), [
    (b"", 0),
    (b"1", 0),
    (b"{}", 1),
    (b'{"a": [1, {"b": [[]]}]}', 5),
    (b'{"a": "[[[{{{"}', 1),
    (b'{"a": "\\"[[[["}', 1),
    (b'{"a": "\\\\", "b": [[1]]}', 3),
    (b"[" * 500 + b"]" * 500, 500),
])
def test_depth_counts_brackets_outside_strings(text, expected):
    assert depth(text) == expected


def test_depth_agrees_with_pythons_parser_on_valid_json():
    value = {"a": [{"b": "x]]}}"}, [[["\\\"{"]]]]}
    text = json.dumps(value).encode()
    assert depth(text) == 5


def test_first_too_deep_finds_the_message():
    payloads = [b'{"value": 1}'] * 5 + [b"[[[1]]]" * 200, b"[" * 200 + b"]" * 200]
    assert first_too_deep(payloads, b"\n".join(payloads), limit=100) == 6
    assert first_too_deep(payloads[:6], b"\n".join(payloads[:6]), limit=100) is None
