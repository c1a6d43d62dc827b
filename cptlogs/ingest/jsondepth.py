"""How deeply JSON messages nest, found with numpy before any parser sees them.

Parsers recurse per level of nesting: 100,000 levels in a 15 kB message crash
pyarrow's JSON reader (and exhaust ``json.loads``'s recursion).  A message
cannot nest deeper than it has opening brackets, so a batch is first screened
by counting ``{`` and ``[`` per message (one vectorised pass); only a message
with more than the limit is measured exactly (brackets outside strings,
escapes honoured).  The exact depth is an upper bound of what a parser
reaches, since a parser only recurses along a valid prefix.
"""

import numpy as np

MAX_JSON_DEPTH = 100
"""The deepest nesting of objects and arrays accepted in a JSON message."""

_OPEN = (ord("{"), ord("["))
_CLOSE = (ord("}"), ord("]"))


def first_too_deep(payloads: list[bytes], joined: bytes, limit: int = MAX_JSON_DEPTH
                   ) -> int | None:
    """The index of the first payload nesting more than ``limit`` levels, else None.

    ``joined`` is ``b"\\n".join(payloads)``.
    """
    text = np.frombuffer(joined, dtype=np.uint8)
    openers = np.flatnonzero((text == _OPEN[0]) | (text == _OPEN[1]))
    if len(openers) <= limit:
        return None
    ends = np.cumsum(np.fromiter(map(len, payloads), dtype=np.int64, count=len(payloads)) + 1)
    per_message = np.diff(np.searchsorted(openers, ends), prepend=0)
    for i in np.flatnonzero(per_message > limit):
        if depth(payloads[i]) > limit:
            return int(i)
    return None


def depth(payload: bytes) -> int:
    """The deepest bracket nesting of the JSON bytes ``payload``, brackets in strings ignored."""
    text = np.frombuffer(payload, dtype=np.uint8)
    if not len(text):
        return 0
    position = np.arange(len(text))
    last_plain = np.maximum.accumulate(np.where(text == ord("\\"), -1, position))
    quotes = np.flatnonzero(text == ord('"'))
    before = np.where(quotes > 0, last_plain[np.maximum(quotes - 1, 0)], -1)
    backslashes = np.where(quotes > 0, quotes - 1 - before, 0)
    toggles = np.zeros(len(text), dtype=np.int64)
    toggles[quotes[backslashes % 2 == 0]] = 1
    outside = np.cumsum(toggles) % 2 == 0
    step = (np.isin(text, _OPEN).astype(np.int64) - np.isin(text, _CLOSE)) * outside
    return int(np.cumsum(step).max(initial=0))
