"""What the command line prints of the library's log: one ``cptlogs:`` line per record."""

import logging

from click.testing import CliRunner

from cptlogs.cli.main import cli

RELAYED = ("DOLfYN: The variable x is expected to be uniform, but it is not.\n"
           "Values found: [10.105, 10.106]\nUsing the most common value: 10.105")


def test_a_multi_line_warning_is_one_line(monkeypatch):
    """Found by the long fuzz profile: DOLfYN's three-line warning on a damaged AD2CP file
    reached stderr as two lines that did not start with ``cptlogs:``."""
    def summary(_path):
        logging.getLogger("cptlogs.ingest.ad2cp").warning(RELAYED)
        return "a profile"

    monkeypatch.setattr("cptlogs.ingest.profile.shipped_summary", summary)
    result = CliRunner().invoke(cli, ["formats"])
    assert result.exit_code == 0, result.output
    lines = result.stderr.splitlines()
    assert lines and all(line.startswith("cptlogs: warning: DOLfYN: ") for line in lines)
    assert lines[0] == ("cptlogs: warning: DOLfYN: The variable x is expected to be uniform, "
                        "but it is not. Values found: [10.105, 10.106] Using the most common "
                        "value: 10.105")
