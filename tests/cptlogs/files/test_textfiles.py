"""JSON and TOML files nested deeper than the parser's stack are ordinary bad input."""

import pytest

from cptlogs.errors import ProfileError
from cptlogs.files.textfiles import loads, read_toml

DEEP = 50_000


def test_loads_reads_json():
    assert loads('{"a": [1, 2.5, null]}') == {"a": [1, 2.5, None]}


def test_deep_nesting_is_a_value_error():
    with pytest.raises(ValueError, match="nested too deeply"):
        loads("[" * DEEP + "]" * DEEP)


def test_a_deep_toml_file_is_the_callers_error(tmp_path):
    path = tmp_path / "p.toml"
    path.write_text("a = " + "[" * DEEP + "]" * DEEP + "\n", encoding="utf-8")
    with pytest.raises(ProfileError, match=r"p\.toml is not valid TOML: nested too deeply"):
        read_toml(path, "profile", ProfileError)
