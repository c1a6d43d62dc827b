"""Saving figures: the format from the file suffix, written atomically, never over a file
without ``force``; and the bytes of a figure for embedding in the HTML report."""

import io
from collections.abc import Iterable
from pathlib import Path

from matplotlib import rc_context
from matplotlib.figure import Figure

from cptlogs.files.atomic import atomic_file
from cptlogs.files.outputs import GENERATOR, GIF, PDF, PNG, SVG, check_output
from cptlogs.report.choices import DEFAULT_DPI
from cptlogs.report.errors import ReportError

FORMATS = {".png": "png", ".svg": "svg", ".pdf": "pdf", ".gif": "gif"}
STILL_FORMATS = (".png", ".svg", ".pdf")
# No time stamp or software version in the files: the same figure gives the same bytes;
# cptlogs' stamp (see cptlogs.files.outputs) marks a file as one force may replace.
METADATA = {"png": {"Software": GENERATOR}, "svg": {"Date": None, "Creator": GENERATOR},
            "pdf": {"CreationDate": None, "Producer": None, "Creator": GENERATOR}}
KINDS = {"png": PNG, "svg": SVG, "pdf": PDF, "gif": GIF}


def figure_format(path: Path | str, allowed: tuple[str, ...] = STILL_FORMATS) -> str:
    """The matplotlib format name of ``path``'s suffix; raises :class:`ReportError` otherwise."""
    suffix = Path(path).suffix.lower()
    if suffix not in allowed:
        raise ReportError(f"{path}: unknown figure format {suffix or '(no suffix)'!r}: "
                          f"use one of {', '.join(allowed)}")
    return FORMATS[suffix]


def check_figure_output(path: Path | str, force: bool = False, inputs: Iterable[Path | str] = (),
                        allowed: tuple[str, ...] = STILL_FORMATS) -> str:
    """The format of figure file ``path`` after :func:`cptlogs.files.outputs.check_output` allowed
    writing it (``inputs``: what the command reads); raises :class:`ReportError` for a format
    not in ``allowed``."""
    fmt = figure_format(path, allowed)
    check_output(path, KINDS[fmt], force, inputs)
    return fmt


def check_dpi(dpi: float) -> float:
    """``dpi`` if it is between 10 and 1200 dots per inch, else :class:`ReportError`."""
    if not 10 <= dpi <= 1200:
        raise ReportError(f"dpi must be between 10 and 1200 dots per inch, got {dpi!r}",
                          option="dpi")
    return float(dpi)


def save_figure(fig: Figure, path: Path | str, dpi: float = DEFAULT_DPI,
                force: bool = False) -> Path:
    """Write ``fig`` to ``path`` (PNG, SVG or PDF by suffix) atomically; returns ``path``.

    An existing file is replaced only with ``force``.
    """
    path = Path(path)
    fmt = figure_format(path)
    dpi = check_dpi(dpi)
    with atomic_file(path, force=force, kind=KINDS[fmt]) as tmp, \
            rc_context({"svg.hashsalt": GENERATOR}):
        fig.savefig(tmp, format=fmt, dpi=dpi, metadata=METADATA[fmt])
    return path


def figure_bytes(fig: Figure, fmt: str = "png", dpi: float = 100) -> bytes:
    """The encoded figure (``"png"`` or ``"svg"``) in memory."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format=fmt, dpi=dpi, metadata=METADATA[fmt])
    return buffer.getvalue()
