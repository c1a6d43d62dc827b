"""The paper's Fig. 6(a) run: hits and LCDPs of one observe run, for the fidelity table.

An observe run never ends on a declaration (:func:`cptlogs.sim.run.run` with ``observe``), so
it traces for the whole ``t_max_s`` (the paper's 1000 s), as the run of Fig. 6(a)
(4066 odor-hit points, 38 LCDPs) evidently did.
"""

from cptlogs.evaluation.fidelity import ObserveRun
from cptlogs.sim.params import SimParams
from cptlogs.sim.run import run


def observe_run(params: SimParams, seed: int) -> ObserveRun:
    """Hits and LCDPs of the observe run of ``(params, seed)``, ``t_max_s`` long."""
    result = run(params, seed, observe=True)
    return ObserveRun(seed=int(seed), duration_s=float(result.t_s[-1]),
                      n_hits=result.n_hits, n_lcdps=len(result.lcdps))
