"""How deeply JSON text nests, found in one pass before any parser sees it.

Parsers recurse per level of nesting: 100,000 levels in a 15 kB message crash
pyarrow's JSON reader (and exhaust ``json.loads``'s recursion).  :func:`deepest`
counts brackets outside strings (escapes honoured) and stops as soon as the
depth passes the limit, so a check costs one numba pass over the bytes.
"""

import numba
import numpy as np

MAX_JSON_DEPTH = 100
"""The deepest nesting of objects and arrays accepted in a JSON message."""


@numba.njit(cache=True)
def deepest(text: np.ndarray, limit: int) -> int:
    """The maximum bracket depth of the JSON bytes ``text`` (uint8), or limit + 1 once past it."""
    depth = 0
    most = 0
    in_string = False
    escaped = False
    for byte in text:
        if in_string:
            if escaped:
                escaped = False
            elif byte == 92:  # backslash
                escaped = True
            elif byte == 34:  # quote
                in_string = False
        elif byte == 34:
            in_string = True
        elif byte == 123 or byte == 91:  # { [
            depth += 1
            if depth > most:
                most = depth
                if most > limit:
                    return most
        elif (byte == 125 or byte == 93) and depth > 0:  # } ]
            depth -= 1
    return most


def too_deep(payload: bytes, limit: int = MAX_JSON_DEPTH) -> bool:
    """Whether the JSON bytes ``payload`` nest more than ``limit`` levels."""
    return deepest(np.frombuffer(payload, dtype=np.uint8), limit) > limit
