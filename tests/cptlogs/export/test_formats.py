"""The package re-exports the raw-log names of cptlogs.export.rawlog, imported on first use
(the writers' table itself: test_registry.py)."""

import pytest

import cptlogs.export


def test_the_raw_log_names_are_re_exported_and_no_other():
    from cptlogs.export import rawlog

    assert cptlogs.export.write_mcap is rawlog.write_mcap
    assert cptlogs.export.CSV_OUTPUT is rawlog.CSV_OUTPUT
    with pytest.raises(AttributeError, match="no_such_name"):
        cptlogs.export.no_such_name  # noqa: B018
