"""The one precision of each quantity in a printed table, by field name: the report's
tables (``cptlogs.report.html``) and the terminal's (``cptlogs sweep``) format their
cells here, so the same number reads the same in both.

Light (no numpy, pandas or matplotlib), for the command line.
"""

import numbers
from collections.abc import Iterable, Sequence

from cptlogs.humanfmt import measured

QUANTITY_FORMATS = (("lat", ".7f"), ("lon", ".7f"), ("_mps", ".3f"), ("_deg", ".1f"),
                    ("_m", ".2f"), ("_s", ".2f"), ("threshold", ".3f"), ("_rate", ".3f"))
"""The one precision of each quantity, by field name (exact or suffix): degrees of
latitude/longitude to 1 cm, m/s to mm/s, directions to 0.1 deg, metres to cm, seconds
to 10 ms, the threshold and rates to three decimals."""


def quantity_format(name: str) -> str | None:
    """The format spec of the field ``name`` (:data:`QUANTITY_FORMATS`), ``None`` if none."""
    for key, spec in QUANTITY_FORMATS:
        if name == key or (key.startswith("_") and name.endswith(key)):
            return spec
    return None


def is_number(value: object) -> bool:
    """Whether ``value`` is a number that a table right-aligns (not a boolean)."""
    return isinstance(value, numbers.Real) and not _is_bool(value)


def cell_text(value: object, spec: str | None = None) -> str:
    """``value`` as its table cell: booleans ``yes``/``no``, integers whole, other numbers
    in ``spec`` (``.6g`` without one), NaN ``n/a`` (``humanfmt.MISSING``), ``None`` empty."""
    if _is_bool(value):
        return "yes" if value else "no"
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        return measured(float(value), spec or ".6g")
    return "" if value is None else str(value)


def text_table(headers: Sequence[str], rows: Iterable[Sequence[object]]) -> str:
    """A plain-text table: a header line, then one line per row, each cell in its
    column's :func:`quantity_format` (:func:`cell_text`), numbers right-aligned."""
    specs = [quantity_format(h) for h in headers]
    cells = [[(cell_text(v, spec), is_number(v)) for v, spec in zip(row, specs, strict=True)]
             for row in rows]
    widths = [max([len(h), *(len(row[i][0]) for row in cells)]) for i, h in enumerate(headers)]
    right = [any(row[i][1] for row in cells) for i in range(len(headers))]
    lines = [[h.rjust(w) if r else h.ljust(w) for h, w, r in zip(headers, widths, right,
                                                                 strict=True)]]
    lines += [[text.rjust(w) if r else text.ljust(w)
               for (text, _), w, r in zip(row, widths, right, strict=True)] for row in cells]
    return "\n".join("  ".join(line).rstrip() for line in lines)


def _is_bool(value: object) -> bool:
    """A Python or NumPy boolean (``numpy.bool``, which is no ``numbers.Real``)."""
    return isinstance(value, bool) or type(value).__name__ in ("bool", "bool_")
