"""Polyline simplification for the interactive replay: the Ramer-Douglas-Peucker rule,
keeping every point whose removal would move the line by more than a tolerance.

:func:`simplify` marks the points kept; every point left out lies within
``tolerance_m`` of the segment between the kept points around it (the distance to the
segment, not to its line, so a track that doubles back keeps its turn), and the first
and last points are always kept.
"""

import numba
import numpy as np


@numba.njit(cache=True)
def _keep_mask(x, y, tolerance_m):
    n = len(x)
    keep = np.zeros(n, dtype=np.bool_)
    if n == 0:
        return keep
    keep[0] = True
    keep[n - 1] = True
    stack = np.empty((n, 2), dtype=np.int64)
    stack[0, 0] = 0
    stack[0, 1] = n - 1
    top = 1
    while top > 0:
        top -= 1
        a, b = stack[top, 0], stack[top, 1]
        if b - a < 2:
            continue
        dx, dy = x[b] - x[a], y[b] - y[a]
        length2 = dx * dx + dy * dy
        worst, at = -1.0, a + 1
        for i in range(a + 1, b):
            u = 0.0
            if length2 > 0.0:
                u = min(1.0, max(0.0, ((x[i] - x[a]) * dx + (y[i] - y[a]) * dy) / length2))
            d = np.hypot(x[i] - x[a] - u * dx, y[i] - y[a] - u * dy)
            if not d <= worst:  # a NaN point is kept
                worst, at = d, i
        if not worst <= tolerance_m:
            keep[at] = True
            stack[top, 0], stack[top, 1] = a, at
            stack[top + 1, 0], stack[top + 1, 1] = at, b
            top += 2
    return keep


def simplify(x_m: np.ndarray, y_m: np.ndarray, tolerance_m: float) -> np.ndarray:
    """Boolean mask of the points of the polyline (``x_m``, ``y_m``, metres) to keep so
    that no point left out lies more than ``tolerance_m`` from the simplified line."""
    x = np.ascontiguousarray(x_m, dtype=float)
    y = np.ascontiguousarray(y_m, dtype=float)
    return _keep_mask(x, y, float(tolerance_m))
