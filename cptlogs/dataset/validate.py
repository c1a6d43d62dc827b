"""Check a mission directory against its format version and say everything that is wrong."""

from pathlib import Path

from cptlogs.dataset.checks import check_mission
from cptlogs.dataset.mission import Mission
from cptlogs.dataset.schema import STREAMS, table_file
from cptlogs.errors import DatasetError
from cptlogs.files.atomic import leftovers


def validate(path: Path | str) -> list[str]:
    """Problems found in the mission at ``path`` (empty when it is valid).

    A structural problem (unreadable metadata, a table with the wrong columns)
    stops the check at the first one; content problems are all listed.  Opening
    the mission finishes an interrupted replace of it; what such a write left
    that cptlogs could not resolve is listed too.
    """
    path = Path(path)
    try:
        mission = Mission.open(path, check=False)
    except DatasetError as err:
        return [str(err), *leftovers(path)]
    problems = [f"{path / table_file(s)} exists but mission.json does not list {s!r}"
                for s in STREAMS if (path / table_file(s)).exists() and s not in mission.streams]
    return leftovers(path) + problems + check_mission(mission)
