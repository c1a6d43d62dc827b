"""The bundled simulator: a filament plume in a meandering flow, a REMUS-like vehicle
and the moth-inspired plume-tracing behaviours, writing synthetic mission datasets.

``docs/simulator.md`` documents every equation and constant.  Entry points:
:func:`cptlogs.sim.run.run` (one run, a pure function of parameters and seed) and
:func:`cptlogs.sim.mission.to_mission` (a run as a mission dataset).  Importing the package
makes sure no compiled kernel is stale (:mod:`cptlogs.jit.cache`).
"""

from pathlib import Path

from cptlogs import replay
from cptlogs.jit.cache import kernel_modules
from cptlogs.jit.cache import refresh as _refresh

KERNEL_MODULES = (*replay.kernel_modules(), *kernel_modules(__name__, Path(__file__).parent))
"""The modules the simulator's compiled kernels are built from: the replay's (the online
declarers) and every kernel module of this package."""

KERNELS_STALE = _refresh(KERNEL_MODULES)
"""True when this process found no up-to-date compiled kernels in numba's cache (a fresh
install, or a changed source): the first run compiles them (:func:`cptlogs.sim.run.simulate`
says so through logging)."""
