"""A damaged Parquet table of a mission dataset is refused with a DatasetError, never read
back with other values and never a crash: a single-bit flip of every byte of a numeric and
a text table's data pages, and of every fourth byte of their footers.

Before: a flip inside a compressed data page could decode to other finite, sorted values
(the pages carried no checksum) and a flip in a column name raised UnicodeDecodeError."""

import shutil

import pytest
from click.testing import CliRunner

from cptlogs.cli.main import cli
from cptlogs.dataset.mission import read_table
from cptlogs.dataset.schema import table_file
from cptlogs.errors import DatasetError
from tests.conftest import small_mission


@pytest.mark.parametrize("stream", ["chem", "behavior"])
def test_every_bit_flip_is_refused_or_harmless(stream, tmp_path):
    folder = small_mission().write(tmp_path / "m")
    file = folder / table_file(stream)
    data = file.read_bytes()
    footer = len(data) - 8 - int.from_bytes(data[-8:-4], "little")  # Parquet's layout
    expected = read_table(folder, stream)
    changed = []
    for pos in [*range(footer), *range(footer, len(data), 4)]:
        flipped = bytearray(data)
        flipped[pos] ^= 0x01 if pos % 2 else 0x80
        file.write_bytes(bytes(flipped))
        try:
            table = read_table(folder, stream)
        except DatasetError:
            continue
        if not table.equals(expected):
            changed.append(pos)
    assert changed == []


def test_a_column_name_that_is_not_text_is_one_line(tmp_path):
    folder = small_mission().write(tmp_path / "m")
    file = folder / table_file("behavior")
    file.write_bytes(file.read_bytes().replace(b"mode", b"m\xe9de"))
    for args in (["info", str(folder)], ["export", str(folder), "--to", "geojson",
                                         "-o", str(tmp_path / "m.geojson")]):
        result = CliRunner().invoke(cli, args)
        assert result.exit_code == 2, result.output
        assert result.stderr.startswith("cptlogs: error: ") and result.stderr.count("\n") == 1
        assert "behavior.parquet: cannot read the behavior table" in result.stderr
    assert not (tmp_path / "m.geojson").exists()
    shutil.rmtree(folder)
