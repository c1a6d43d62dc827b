"""The exceptions cptlogs raises for bad input; anything else is a bug.

The command line catches :class:`CptlogsError` alone, prints its message on one
line and exits with status 2.  Messages name the offending path or value and
say what to do about it.
"""


class CptlogsError(Exception):
    """Base of every error caused by the user's input rather than by a bug.

    ``option``: the library parameter that changes the outcome (``"force"``,
    ``"profile"``, ...), or a tuple of them, when there is one; the message speaks of the
    concept and the command line adds its flag (``--force``, ``--profile``).
    """

    option: str | tuple[str, ...] | None = None

    def __init__(self, *args: object, option: str | tuple[str, ...] | None = None) -> None:
        super().__init__(*args)
        if option is not None:
            self.option = option


class DatasetError(CptlogsError):
    """A mission dataset is missing, malformed, or would be overwritten."""


class OutputError(CptlogsError):
    """An output cannot be written where asked: it is an input, a foreign file or an
    unwritable path, or an interrupted replace left something cptlogs cannot resolve."""


class OutputExistsError(OutputError):
    """The output already exists and replacing it was not asked for (no force)."""

    option = "force"


class ReplaceInProgressError(OutputError):
    """Another process is replacing the directory right now (it holds the replace's
    journal locked); the command may be run again when that replace ends."""


class OriginError(CptlogsError):
    """An origin of the local frame is not two finite degrees: latitude in [-90, 90],
    longitude in [-180, 360]."""

    option = "origin"


class IngestError(CptlogsError):
    """An input log cannot be read or mapped onto the mission dataset."""


class DisjointInputsError(IngestError):
    """The inputs' time spans do not overlap (a clock to correct with a time offset, or
    inputs from different missions); ``cptlogs.ingest.clock`` has the tolerance."""

    option = ("time_offset", "allow_disjoint")


class ProfileError(IngestError):
    """An ingest profile (TOML) is malformed or names an unknown key."""


class ReplayError(CptlogsError):
    """A replay (LCDP extraction, SIZ_M declaration, sweep) cannot run on its input."""


class MissingExtraError(CptlogsError):
    """An optional dependency is needed for this input; the message names the extra."""

    def __init__(self, package: str, extra: str, purpose: str) -> None:
        super().__init__(
            f"{purpose} needs the optional package {package!r}: "
            f"install it with: pip install 'cptlogs[{extra}]'"
        )


class ExportError(CptlogsError):
    """A mission cannot be exported as asked (e.g. with a declaration of another mission)."""


class WatchError(CptlogsError):
    """A watch of growing logs cannot run as asked (e.g. a method without an online step)."""
