"""The watch's defaults that ``cptlogs watch --help`` shows.

Light (no numpy, pandas or matplotlib), so the help shows them without loading the watch.
"""

DEFAULT_EVERY_S = 10.0
"""Seconds of the watch's clock between two rewrites of the ``--html`` report, by default."""
