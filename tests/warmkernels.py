"""Compile the simulator's kernels into numba's cache before the suite (``make test``).

On a fresh clone numba's cache is empty, and the simulator's kernels take about 45 s of
CPU to compile: each test process, and each worker process a campaign test starts,
would compile them on its own at about the same time.  One short simulated mission
(with its online declarer) compiles them once, beside the type check and the docs
build; every process of the suite then loads them from the cache.

``python -m tests.warmkernels``
"""

from cptlogs.sim.params import SimParams
from cptlogs.sim.run import run


def main() -> None:
    run(SimParams(t_max_s=5.0), 1, observe=True)


if __name__ == "__main__":
    main()
