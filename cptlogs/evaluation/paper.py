"""The paper's figures that a campaign is compared with, and the target band of each.

Table II itself is :data:`cptlogs.evaluation.table2.PAPER`; this module holds the paper's other
figures (its Fig. 5(a) flow range and window, the hits and LCDPs of its Fig. 6(a), the
REMUS's turn-rate and speed limits, the run time its 130 hours imply) and
:data:`TARGETS`, the band a simulated campaign must fall in for each row of the fidelity
table (:mod:`cptlogs.evaluation.fidelity`), with the reason for its width.  The simulator's
calibration (``cptlogs.sim.calibrate``) aims at the same figures and reports the same rows.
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
"""Each error group's target: the paper's share within this many percentage points (about
twice the half-width of its binomial interval at the paper's 968 valid runs, 3.0-3.2)."""

_COUNTS = "about the 95 % interval of the paper's own count at its 1000 runs, rounded out"
_UNSTATED = ("wider than its sampling error: the paper leaves parts of its simulation "
             "unstated (the plume's intermittency, the sensor's response) that move this row")

TARGETS = {
    "success rate": Band(95.5, 98.0, f"% of runs; {_COUNTS} (95.51-97.80 %)"),
    "spurious": Band(18.0, 45.0, f"per 1000 runs; {_COUNTS} (21.1-44.0)"),
    "over-time": Band(None, 5.0, f"per 1000 runs; {_COUNTS} (0.03-5.57)"),
    "mean error": Band(2.6, 3.3, f"m; the paper's 2.92 m within about 11 %, {_UNSTATED}"),
    "STD of error": Band(1.2, 1.9, f"m; the paper's 1.53 m within about 22 %, {_UNSTATED}"),
    "mean identification time": Band(90.0, 120.0, f"s; the paper's 104.0 s within about "
                                     f"15 %, {_UNSTATED}"),
    "STD of identification time": Band(30.0, 55.0, f"s; the paper's 40.6 s within about "
                                       f"35 %, {_UNSTATED}"),
    "flow speed": Band(0.82, 1.21, "m/s; Fig. 5(a)'s 0.86-1.17 m/s widened by about 0.04 m/s "
                       "for reading one run off a plot"),
    "largest heading rate": Band(None, MAX_TURN_RATE_DPS, "deg/s; the REMUS's hard turn limit"),
    "heading rate within guidance": Band(99.9, None, "% of the least run's 10 Hz intervals "
                                         "within the REMUS's guidance limit"),
    "largest speed": Band(None, PAPER_MAX_SPEED_MPS, "m/s; the REMUS's maximum speed"),
    "observe hits": Band(2500.0, 6000.0, "Fig. 6(a)'s 4066 of one run, a noisy measurement: "
                         "about 0.6-1.5 times it"),
    "observe LCDPs": Band(25.0, 60.0, "Fig. 6(a)'s 38 of one run, a noisy measurement: about "
                          "0.6-1.5 times it"),
}
"""The target band of each fidelity row, by row key, with the reason for its width: the
paper's figure with room for both campaigns' sampling error and for what the paper leaves
unstated (``docs/montecarlo.md``, *Why these bands*)."""


def group_band(paper_share_pct: float) -> Band:
    """The target of an error group whose paper share is ``paper_share_pct`` (%)."""
    return Band(paper_share_pct - GROUP_TOLERANCE_PCT, paper_share_pct + GROUP_TOLERANCE_PCT,
                f"% of valid runs; the paper's share within {GROUP_TOLERANCE_PCT:g} points, about "
                "twice the half-width of its binomial interval at 968 valid runs")
