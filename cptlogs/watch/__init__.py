"""Following logs while they are written: ``cptlogs watch`` (``docs/watch.md``).

:mod:`~cptlogs.watch.framing` finds where the complete records of a growing file end,
:mod:`~cptlogs.watch.tail` follows one file or folder read-only into a private copy of
its complete part, :mod:`~cptlogs.watch.live` ingests those copies as ``ingest`` would,
:mod:`~cptlogs.watch.gate` decides up to which time every stream has data,
:mod:`~cptlogs.watch.events` turns the method's online evaluations into events, and
:mod:`~cptlogs.watch.session` is the loop that ties them together; it feeds live views
(:mod:`~cptlogs.watch.sink`), such as the report :mod:`~cptlogs.watch.htmlview` rewrites.
"""
