"""The fast and long fuzz profiles: hypothesis settings and mutation seeds per target.

``CPTLOGS_FUZZ=long`` selects the long profile (``make fuzz``); anything else,
or nothing, the fast one that ``make test`` runs.  ``CPTLOGS_FUZZ_SEEDS=3,17``
replaces the mutation seeds of every target, to reproduce a failure.
"""

import os
from dataclasses import dataclass

from hypothesis import HealthCheck, Phase, settings


@dataclass(frozen=True)
class FuzzProfile:
    """How many hypothesis examples per test and mutation seeds per target file."""

    name: str
    examples: int
    mutations: dict[str, int]


FAST = FuzzProfile("fast", 10, {"mcap": 14, "pd0": 3, "csv": 6, "ad2cp": 2})
LONG = FuzzProfile("long", 200, {"mcap": 1000, "pd0": 150, "csv": 250, "ad2cp": 150})


def current() -> FuzzProfile:
    """The profile the environment selects."""
    return LONG if os.environ.get("CPTLOGS_FUZZ") == "long" else FAST


def seeds(target: str) -> list[int]:
    """The mutation seeds of ``target`` (``"mcap"``, ``"pd0"``, ``"csv"``, ``"ad2cp"``)."""
    chosen = os.environ.get("CPTLOGS_FUZZ_SEEDS")
    if chosen:
        return [int(s) for s in chosen.split(",")]
    return list(range(current().mutations[target]))


def register() -> None:
    """Register both hypothesis profiles and load the current one.

    Fast: derandomized (the same examples on every run, as CI needs) and
    without shrinking (a failure is reported as generated, quickly); long:
    random, failures shrunk to a minimal example.  Neither keeps an example
    database, nor a deadline (a case is a whole ingest).
    """
    common = dict(deadline=None, database=None, print_blob=True,
                  suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                         HealthCheck.function_scoped_fixture])
    settings.register_profile("fast", max_examples=FAST.examples, derandomize=True,
                              phases=(Phase.explicit, Phase.reuse, Phase.generate), **common)
    settings.register_profile("long", max_examples=LONG.examples, **common)
    settings.load_profile(current().name)
