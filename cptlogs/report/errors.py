"""The report's input error: a figure cannot be drawn from what it was given."""

from cptlogs.errors import CptlogsError


class ReportError(CptlogsError):
    """A figure or report lacks a stream or column it cannot do without, or an output is bad."""
