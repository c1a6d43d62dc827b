"""A Monte Carlo campaign's summary files: Table II beside the paper's, and the fidelity table.

``summary.md`` is :func:`cptlogs.evaluation.table2.to_markdown` followed by
:func:`cptlogs.evaluation.fidelity.to_markdown`; ``summary.json`` is ``{"campaign": ...,
"paper": ..., "fidelity": [...]}`` (:meth:`Table2.to_json`, :meth:`Row.to_json`),
read back by :func:`read_json` and :func:`read_fidelity`.
"""

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from cptlogs.errors import DatasetError
from cptlogs.evaluation import fidelity, table2
from cptlogs.evaluation.fidelity import Row
from cptlogs.evaluation.table2 import PAPER, Table2
from cptlogs.files.atomic import atomic_file
from cptlogs.files.outputs import GENERATOR, JSON, MARKDOWN, MARKDOWN_STAMP
from cptlogs.files.textfiles import loads


def to_markdown(table: Table2, rows: Sequence[Row], paper: Table2 = PAPER) -> str:
    """Table II of ``table`` beside ``paper``'s, then the fidelity ``rows``."""
    return f"{table2.to_markdown(table, paper)}\n{fidelity.to_markdown(rows)}"


def to_json(table: Table2, rows: Sequence[Row], paper: Table2 = PAPER) -> dict[str, Any]:
    """``{"campaign": ..., "paper": ..., "fidelity": [...]}``, strict JSON."""
    return {"campaign": table.to_json(), "paper": paper.to_json(),
            "fidelity": [row.to_json() for row in rows]}


def write_markdown(table: Table2, rows: Sequence[Row], path: Path | str,
                   force: bool = False) -> Path:
    """Write :func:`to_markdown` to ``path`` atomically."""
    with atomic_file(path, force=force, kind=MARKDOWN) as tmp:
        tmp.write_text(to_markdown(table, rows) + f"\n{MARKDOWN_STAMP}\n", encoding="utf-8")
    return Path(path)


def write_json(table: Table2, rows: Sequence[Row], path: Path | str,
               force: bool = False) -> Path:
    """Write :func:`to_json` to ``path`` atomically."""
    doc = {"generator": GENERATOR, **to_json(table, rows)}
    with atomic_file(path, force=force, kind=JSON) as tmp:
        tmp.write_text(json.dumps(doc, indent=2, allow_nan=False) + "\n", encoding="utf-8")
    return Path(path)


def read_json(path: Path | str) -> Table2:
    """The campaign's :class:`Table2` from a file written by :func:`write_json`."""
    campaign = _document(path)["campaign"]
    if not isinstance(campaign, dict):
        raise DatasetError(f"{path} is not a Table II summary written by cptlogs: "
                           "'campaign' is not an object")
    return Table2.from_json(campaign)


def read_fidelity(path: Path | str) -> tuple[Row, ...]:
    """The fidelity rows from a file written by :func:`write_json`."""
    rows = _document(path)["fidelity"]
    if not isinstance(rows, list):
        raise DatasetError(f"{path} is not a Table II summary written by cptlogs: "
                           "'fidelity' is not a list")
    return tuple(Row.from_json(row) for row in rows)


def _document(path: Path | str) -> dict[str, Any]:
    path = Path(path)
    try:
        doc = loads(path.read_text(encoding="utf-8"))
    except OSError as err:
        raise DatasetError(f"cannot read the Table II summary {path}: {err.strerror}") from err
    except ValueError as err:
        raise DatasetError(f"{path} is not a Table II summary written by cptlogs: {err}") \
            from err
    if not isinstance(doc, dict) or not {"campaign", "fidelity"} <= set(doc):
        raise DatasetError(f"{path} is not a Table II summary written by cptlogs: it lacks "
                           "'campaign' or 'fidelity'")
    return doc
