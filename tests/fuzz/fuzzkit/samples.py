"""The real sample files the mutations start from, and reading a dataset's times directly."""

from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

ROOT = Path(__file__).resolve().parents[3]
DUCK = ROOT / "data_samples" / "duck_mission.mcap"
SCI = ROOT / "data_samples" / "sci_mission"
ADCP = ROOT / "tests" / "data" / "adcp"
PD0_FILES = ("RDI_test01.000", "RDI_withBT.000", "winriver01.PD0")
AD2CP_FILES = ("Sig1000_online.ad2cp", "Sig100_raw_avg.ad2cp",
               "Sig500_last_ensemble_is_whole.ad2cp", "Sig_SkippedPings01.ad2cp",
               "Sig1000_dp_echo.ad2cp", "Sig100_avg.ad2cp")


def stream_times(dataset: Path) -> dict[str, set[int]]:
    """Times (ns) of every stream table in ``dataset``, read with pyarrow, not cptlogs."""
    return {p.stem: set(pq.read_table(p, columns=["time"]).column("time").cast("int64")
                        .to_numpy().tolist())
            for p in sorted(dataset.glob("*.parquet"))}


def flow_times(dataset: Path) -> np.ndarray:
    """The flow table's times (int64 ns) in file order."""
    table = pq.read_table(dataset / "flow.parquet", columns=["time"])
    return table.column("time").cast("int64").to_numpy()
