"""The paper's figures that a campaign is compared with, and the target band of each.

Table II itself is :data:`cptlogs.table2.PAPER`; this module holds the paper's other
figures (its Fig. 5(a) flow range and window, the hits and LCDPs of its Fig. 6(a), the
REMUS's turn-rate and speed limits, the run time its 130 hours imply) and
:data:`TARGETS`, the band a simulated campaign must fall in for each row of the fidelity
table (:mod:`cptlogs.fidelity`), with the reason for its width.  The simulator's
calibration (``sim.calibrate``) aims at the same figures and reports the same rows.
"""

import math
from dataclasses import dataclass

PAPER_FLOW_MPS = (0.86, 1.17)
"""Fig. 5(a): the flow speed range the vehicle measured in :data:`PAPER_FLOW_WINDOW_S` (m/s)."""
PAPER_FLOW_WINDOW_S = (26.69, 234.30)
"""The time window of Fig. 5(a) (s since the vehicle started)."""
PAPER_OBSERVE_HITS = 4066
"""Fig. 6(a): the odor-hit points of one simulated 1000 s run."""
PAPER_OBSERVE_LCDPS = 38
"""Fig. 6(a): the LCDPs of the same run."""
GUIDANCE_TURN_RATE_DPS = 10.0
"""The REMUS guidance limit on the turn rate (deg/s)."""
MAX_TURN_RATE_DPS = 15.0
"""The REMUS hard maximum turn rate (deg/s)."""
PAPER_MAX_SPEED_MPS = 2.6
"""The REMUS's maximum speed (m/s)."""
PAPER_RUN_TIME_S = 130 * 3600 / 1000
"""The 130 hours the paper's 1000 runs took, per run (468 s); not a target."""
FLOAT_TOLERANCE = 1e-9
"""Target bounds are inclusive to this relative rounding (a speed limited to 2.6 m/s may
be logged as 2.6000000000000005)."""


@dataclass(frozen=True)
class Band:
    """A target: ``low <= value <= high`` (``None``: no bound), within :data:`FLOAT_TOLERANCE`;
    ``reason`` says why the band is as wide as it is."""

    low: float | None = None
    high: float | None = None
    reason: str = ""

    def contains(self, value: float) -> bool:
        """True when ``value`` is known and meets the target."""
        if math.isnan(value):
            return False
        low_ok = self.low is None or value >= self.low - FLOAT_TOLERANCE * max(1, abs(self.low))
        high_ok = self.high is None or \
            value <= self.high + FLOAT_TOLERANCE * max(1, abs(self.high))
        return bool(low_ok and high_ok)


GROUP_TOLERANCE_PCT = 6.0
"""Each error group's target: the paper's share within this many percentage points."""

TARGETS = {
    "success rate": Band(95.5, 98.0, "%; the paper's 96.8 % within about two binomial "
                         "standard errors of a 1000-run campaign"),
    "spurious": Band(18.0, 45.0, "per 1000 runs; the paper's 31 within about 2.4 Poisson "
                     "standard errors"),
    "over-time": Band(None, 5.0, "per 1000 runs; the paper's 1, and 5 is about the 95 % upper "
                      "bound of a Poisson count of 1"),
    "mean error": Band(2.6, 3.3, "m; the paper's 2.92 m within -11 %/+13 %"),
    "STD of error": Band(1.2, 1.9, "m; the paper's 1.55 m within about 23 %"),
    "mean identification time": Band(90.0, 120.0, "s; the paper's 105.3 s within about 14 %"),
    "STD of identification time": Band(30.0, 55.0, "s; the paper's 42.2 s within about 30 %"),
    "flow speed": Band(0.82, 1.21, "m/s; Fig. 5(a)'s 0.86-1.17 m/s widened by 0.04 m/s"),
    "largest heading rate": Band(None, MAX_TURN_RATE_DPS, "deg/s; the REMUS hard maximum"),
    "heading rate within guidance": Band(99.9, None, "% of the least run's 10 Hz intervals "
                                         "within the guidance limit"),
    "largest speed": Band(None, PAPER_MAX_SPEED_MPS, "m/s; the REMUS's maximum speed"),
    "observe hits": Band(2500.0, 6000.0, "Fig. 6(a)'s 4066 within a factor of about 1.5"),
    "observe LCDPs": Band(25.0, 60.0, "Fig. 6(a)'s 38 within a factor of about 1.5"),
}
"""The target band of each fidelity row, by row key, with the reason for its width.

The paper reports one campaign and one observe run, and leaves parts of its simulation
unstated (the flow's noise, the filaments' growth, the behaviours' geometry): the bands
around the error and time rows are wider than a 1000-run campaign's sampling error, to
leave room for what a reimplementation from the text must choose, while the counts'
bands (success, spurious, over-time) are set by their sampling error."""


def group_band(paper_share_pct: float) -> Band:
    """The target of an error group whose paper share is ``paper_share_pct`` (%)."""
    return Band(paper_share_pct - GROUP_TOLERANCE_PCT, paper_share_pct + GROUP_TOLERANCE_PCT,
                f"% of valid runs; the paper's share within {GROUP_TOLERANCE_PCT:g} points")
