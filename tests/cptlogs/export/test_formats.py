"""The formats' table names a writer and an output kind that exist, for every format
(they are imported only when used, so a misspelt name would fail only then)."""

import pytest

import cptlogs.export
from cptlogs.export import FORMATS, export_format
from cptlogs.files.outputs import DirOutput, FileOutput
from cptlogs.imports import attribute


@pytest.mark.parametrize("to", sorted(FORMATS))
def test_every_format_names_a_writer_and_an_output_kind(to):
    kind = export_format(to)
    assert callable(attribute(kind.writer))
    assert isinstance(kind.output_kind(), FileOutput | DirOutput)


def test_the_raw_log_names_are_re_exported_and_no_other():
    from cptlogs.export import rawlog

    assert cptlogs.export.write_mcap is rawlog.write_mcap
    assert cptlogs.export.CSV_OUTPUT is rawlog.CSV_OUTPUT
    with pytest.raises(AttributeError, match="no_such_name"):
        cptlogs.export.no_such_name  # noqa: B018
