"""``cptlogs watch --foxglove [HOST:]PORT``: where it serves is said once on stderr, the
events are unchanged, and a bad address or a port in use is a one-line error."""

import json
import re
import socket

import pytest
from click.testing import CliRunner

from cptlogs.cli.main import cli
from tests.cli.test_watch_cli import DUCK


def test_watch_serves_foxglove_and_says_where(tmp_path):
    plain = CliRunner().invoke(cli, ["watch", str(DUCK), "--idle", "0.1", "--json"])
    served = CliRunner().invoke(cli, ["watch", str(DUCK), "--idle", "0.1", "--json",
                                      "--foxglove", "127.0.0.1:0"])
    assert plain.exit_code == served.exit_code == 0, served.output
    lines = [line for line in served.stderr.splitlines() if "Foxglove" in line]
    assert len(lines) == 1 and re.fullmatch(r"serving Foxglove on ws://127\.0\.0\.1:(\d+)",
                                            lines[0])
    assert int(lines[0].rpartition(":")[2]) > 0  # port 0: the port chosen is said
    assert [json.loads(line) for line in served.stdout.splitlines()] == \
        [json.loads(line) for line in plain.stdout.splitlines()]


@pytest.mark.parametrize("address", ["abc", "70000", "host:", "127.0.0.1:-5"])
def test_a_bad_address_is_a_one_line_error(address):
    result = CliRunner().invoke(cli, ["watch", str(DUCK), "--idle", "0.1",
                                      "--foxglove", address])
    assert result.exit_code == 2, result.output
    (line,) = result.stderr.strip().splitlines()
    assert line.startswith("cptlogs: error: ") and line.endswith("(--foxglove)")
    assert repr(address) in line or "65535" in line


def test_a_port_in_use_is_a_one_line_error():
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        result = CliRunner().invoke(cli, ["watch", str(DUCK), "--idle", "0.1",
                                          "--foxglove", str(port)])
    assert result.exit_code == 2, result.output
    (line,) = result.stderr.strip().splitlines()
    assert line.startswith(f"cptlogs: error: cannot serve Foxglove on 127.0.0.1:{port}: ")
    assert "in use" in line and line.endswith("(--foxglove)")
