"""Reading JSON (cptlogs' own metadata, manifests, journals and summaries) without surprises.

``json.loads`` raises ``RecursionError`` on nesting deeper than the interpreter's
stack: here that is an ordinary ``ValueError``, like any other text that is not
JSON, so a tampered file gives a one-line error instead of a traceback.
"""

import json
from typing import Any


def loads(text: str | bytes) -> Any:
    """The JSON value of ``text``; ``ValueError`` when it is not JSON or nested too deeply."""
    try:
        return json.loads(text)
    except RecursionError as err:
        raise ValueError("nested too deeply") from err
