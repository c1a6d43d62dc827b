"""The live Foxglove view's updates, which build the messages of the rows the kept mission
gained alone, publish at every poll exactly what a view rebuilding every message of the
whole mission publishes: checked update by update on a simulated alog read by windows."""

from dataclasses import replace

import numpy as np

from cptlogs.export.foxglove import ROW_TOPICS
from cptlogs.watch.foxglove import FoxgloveSink, ServeAddress
from cptlogs.watch.live import IngestOptions
from cptlogs.watch.session import Watch, WatchParams
from tests.cptlogs.watch.cases import SIM_ORIGIN, FakeClock
from tests.cptlogs.watch.chunks import write_in_chunks


class Rebuilding:
    """The Foxglove view told nothing of which rows the mission kept: at every update it
    builds every message and compares all of them with those it published."""

    settled_only = rows_only = True

    def __init__(self) -> None:
        self.sink = FoxgloveSink(ServeAddress("127.0.0.1", 0))

    def update(self, live, horizon_ns, now) -> None:
        self.sink.update(replace(live, kept=None), horizon_ns, now)

    def close(self) -> None:
        self.sink.close()


def test_each_update_publishes_what_a_view_rebuilding_every_message_publishes(
        simulated, tmp_path):
    """The first 150 s of a simulated alog (LCDPs, their evaluations, a smaller SIZ box
    replacing the one drawn) written in pieces under a watch with both views."""
    lines = simulated["alog"].read_bytes().splitlines(keepends=True)
    log = tmp_path / "first150.alog"
    log.write_bytes(b"".join(line for line in lines
                             if line.startswith(b"%") or float(line.split()[0]) <= 150.0))
    target = tmp_path / "live" / log.name
    sink, full = FoxgloveSink(ServeAddress("127.0.0.1", 0)), Rebuilding()
    options = IngestOptions(profile="moos-nav", origin=SIM_ORIGIN)
    kept = []
    with Watch(target, lambda event: None, ingest_options=options, params=WatchParams(),
               sinks=[sink, full], clock=FakeClock()) as watch:
        kept_before = watch.live.kept_before

        def told(earlier, mission):
            kept.append(kept_before(earlier, mission))
            return kept[-1]

        watch.live.kept_before = told

        def step():
            watch.step()
            assert sink.published == full.sink.published
            assert sink.revisions == full.sink.revisions

        write_in_chunks([(log, target)], np.random.default_rng(7), 16, step)
        watch.finish("test")
        assert sink.published == full.sink.published
    # the updates over windows built the new rows' messages alone, of many rows by then;
    # a smaller SIZ box replaced the one drawn
    assert len(kept) > 8 and None not in kept
    assert sum(len(m) for t, m in sink.published.items() if t in ROW_TOPICS) > 20_000
    assert sink.revisions == 1 and sink.published["/map/siz_box"]
