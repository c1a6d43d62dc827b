"""Files cptlogs writes and reads back: whole-or-nothing outputs (``atomic``), what may be
written or replaced where (``outputs``), and its own JSON and TOML (``textfiles``)."""
