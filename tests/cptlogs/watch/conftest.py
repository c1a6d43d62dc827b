"""The watch tests' shared logs: a short simulated mission in three formats."""

import pytest


@pytest.fixture(scope="session")
def simulated(tmp_path_factory):
    """A short simulated mission exported as alog, MCAP and CSV (``sim run --export``)."""
    from cptlogs.export import write_log
    from cptlogs.sim.mission import to_mission
    from cptlogs.sim.params import SimParams
    from cptlogs.sim.run import run

    folder = tmp_path_factory.mktemp("sim")
    mission = to_mission(run(SimParams(t_max_s=300.0), 16), mission_id="sim16",
                         origin=(36.1833, -75.75))
    return {fmt: write_log(mission, log, folder / name)
            for fmt, log, name in (("alog", "alog", "sim16.alog"),
                                   ("mcap", "mcap-log", "sim16.mcap"),
                                   ("csv", "csv-log", "sim16"))}
