"""Reading cptlogs' own JSON and TOML files without surprises.

``json.loads`` raises ``RecursionError`` on nesting deeper than the interpreter's
stack: :func:`loads` makes that an ordinary ``ValueError``, like any other text that is
not JSON, so a tampered metadata file, manifest, journal or summary gives a one-line
error instead of a traceback.  :func:`read_toml` reads profiles, ``mission.toml`` and
parameter files with errors that name the file.
"""

import json
import tomllib
from pathlib import Path
from typing import Any

from cptlogs.errors import CptlogsError


def loads(text: str | bytes) -> Any:
    """The JSON value of ``text``; ``ValueError`` when it is not JSON or nested too deeply."""
    try:
        return json.loads(text)
    except RecursionError as err:
        raise ValueError("nested too deeply") from err


def read_toml(path: Path | str, what: str, error: type[CptlogsError]) -> dict[str, Any]:
    """The tables of TOML file ``path``; ``error`` naming ``what`` and the path if unreadable."""
    path = Path(path)
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as err:
        raise error(f"cannot read {what} {path}: {err.strerror}") from err
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as err:
        raise error(f"{what} {path} is not valid TOML: {err}") from err
    except RecursionError as err:
        raise error(f"{what} {path} is not valid TOML: nested too deeply") from err
