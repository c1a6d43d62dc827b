"""Facts any ingested dataset must satisfy, read with pyarrow, independent of ``validate``.

Times lie in the plausible range that ingest accepts (1990-2100); the required
numeric columns are finite; the chem threshold lies in (0, full_scale].
"""

import json
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

EARLIEST_NS = int(np.datetime64("1990-01-01", "ns").astype(np.int64))
LATEST_NS = int(np.datetime64("2100-01-01", "ns").astype(np.int64))
REQUIRED_NUMBERS = {"nav": ("x_m", "y_m"), "flow": ("east_mps", "north_mps"), "chem": ("value",)}


def problems(dataset: Path) -> list[str]:
    """What is wrong with ``dataset`` by these facts (empty when nothing)."""
    found = []
    for path in sorted(dataset.glob("*.parquet")):
        table = pq.read_table(path)
        if "time" not in table.schema.names:  # the simulator's snapshots count seconds (t_s)
            continue
        t = table.column("time").cast("int64").to_numpy()
        if len(t) and (t.min() < EARLIEST_NS or t.max() >= LATEST_NS):
            found.append(f"{path.stem}: times outside 1990-2100")
        for name in REQUIRED_NUMBERS.get(path.stem, ()):
            values = table.column(name).to_numpy(zero_copy_only=False)
            if not np.all(np.isfinite(values.astype(float))):
                found.append(f"{path.stem}: {name} not finite")
    chem = json.loads((dataset / "mission.json").read_text()).get("chem", {})
    threshold, full_scale = chem.get("threshold"), chem.get("full_scale")
    if not (isinstance(threshold, float | int) and isinstance(full_scale, float | int)
            and 0 < threshold <= full_scale):
        found.append(f"chem: threshold {threshold!r} not in (0, full_scale {full_scale!r}]")
    return found
