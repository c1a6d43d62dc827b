"""Make the sample missions of data_samples/ with the bundled simulator.

Two simulated CPT runs with the paper's parameters (``cptlogs.sim.params.SimParams``),
exported as raw logs in the two default ingest layouts, plus what the vehicle
declared online in each (``*.online.json``), so that a test can check that
ingesting the log and replaying SIZ_M offline gives the vehicle's own answer:

- ``duck_mission.mcap``: seed 16, nav in lat/lon around an origin off Duck, NC
  (the site of the paper's 2003 in-water tests);
- ``sci_mission/``: seed 11, nav in local x/y metres only.

Run: ``.venv/bin/python data_samples/make_samples.py`` (each run is a pure
function of its parameters and seed).
"""

import json
from pathlib import Path

from cptlogs.dataset import Origin
from cptlogs.export import write_log
from cptlogs.files.atomic import atomic_file
from cptlogs.sim.mission import to_mission
from cptlogs.sim.params import SimParams
from cptlogs.sim.run import run

HERE = Path(__file__).resolve().parent
DUCK_ORIGIN = Origin(36.1833, -75.75)
SAMPLES = (
    ("duck-sample", 16, DUCK_ORIGIN, "mcap-log", "duck_mission.mcap"),
    ("sci-sample", 11, None, "csv-log", "sci_mission"),
)


def make_sample(mission_id: str, seed: int, origin: Origin | None, fmt: str, name: str) -> None:
    """Simulate one sample, export its raw logs and record the online declaration."""
    mission = to_mission(run(SimParams(), seed), mission_id=mission_id, origin=origin)
    write_log(mission, fmt, HERE / name, force=True)
    online = mission.meta.attributes["simulator"]["online"]
    with atomic_file(HERE / f"{name.split('.')[0]}.online.json", force=True) as tmp:
        tmp.write_text(json.dumps({"mission_id": mission_id, "seed": seed, **online},
                                  indent=2) + "\n", encoding="utf-8")


def main() -> None:
    for sample in SAMPLES:
        make_sample(*sample)


if __name__ == "__main__":
    main()
