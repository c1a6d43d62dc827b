"""The watch tests' shared logs: a short simulated mission in three formats."""

import pytest

from tests.cptlogs.watch.cases import FORMATS, simulated_log


@pytest.fixture(scope="session")
def simulated(tmp_path_factory):
    """A short simulated mission exported as alog, MCAP and CSV (``sim run --export``)."""
    folder = tmp_path_factory.mktemp("sim")
    return {fmt: simulated_log(folder, 16, fmt, t_max_s=300.0)[0] for fmt in FORMATS}
