"""The velocity references of ADCP water velocities: what the platform's motion is taken from.

``flow.reference`` stores one of :data:`REFERENCES` per row (``dataset.schema``);
``[flow] reference`` (and ``cptlogs ingest --reference``) chooses one of
:data:`MODES` (``cptlogs.ingest.adcp.references``; ``docs/ingest.md``).  A light
module: the CLI shows the choices without loading numpy.
"""

BOTTOM_TRACK, GPS, NONE = "bottom-track", "gps", "none"
AUTO = "auto"
REFERENCES = (BOTTOM_TRACK, GPS, NONE)
"""The per-ensemble references: bottom track, GPS, or nothing subtracted."""
MODES = (AUTO, *REFERENCES)
"""The choices of ``[flow] reference``: ``auto`` is bottom track where valid, else GPS."""
