"""Reading a TOML file with errors that name it (profiles, mission.toml, parameter files)."""

import tomllib
from pathlib import Path
from typing import Any

from cptlogs.errors import CptlogsError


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
