"""The ceiling of coverage: which archive cells any scenario can reach, without episodes.

For a space whose every axis is a function of the parameters
(:mod:`~sa_qd_master.search.exact_measures`) and whose axes read disjoint parameter groups
(goal distance reads the goals, human variation the disturbances, objects' x distance the
goal's and obstacle's x), the reachable cells are a product: each axis's function is
continuous on its (connected) box, so its image is the interval ``[min, max]`` over the
box, and every bin that interval touches is reachable (values beyond an axis's range are
clipped into its edge bins, as the workers' measures are). The extrema are found by
bounded L-BFGS-B from many deterministic starts (scipy). Spaces with an axis that needs an
episode (rationality, collision) have no ceiling here (None).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import minimize

from sa_qd_master.search.exact_measures import exact_measure_functions, param_groups
from sa_qd_master.search.spaces import BehaviourSpace

__all__ = ["axis_extent", "reachable_cells", "reachable_share"]


def axis_extent(space: BehaviourSpace, axis: int, *, starts: int = 12, seed: int = 0) -> tuple[float, float]:
    """``(min, max)`` of the exact measure on ``axis`` over the parameter box."""
    fn = exact_measure_functions(space)[axis]
    enc = space.encoding
    group = param_groups(space)[axis]
    lo, hi = enc.lower[group], enc.upper[group]
    rng = np.random.default_rng(seed)
    corners = [np.where(rng.uniform(size=len(group)) < 0.5, lo, hi) for _ in range(starts // 2)]
    x0s = corners + list(rng.uniform(lo, hi, size=(starts - len(corners), len(group))))
    base = (enc.lower + enc.upper) / 2.0

    def f(sub: np.ndarray, sign: float) -> float:
        full = base.copy()
        full[group] = sub
        return sign * float(fn(full[None, :])[0])

    best = {1.0: math.inf, -1.0: math.inf}
    for sign in (1.0, -1.0):
        for x0 in x0s:
            res = minimize(f, x0, args=(sign,), method="L-BFGS-B", bounds=list(zip(lo, hi, strict=True)))
            best[sign] = min(best[sign], float(res.fun), f(np.clip(res.x, lo, hi), sign))
    return best[1.0], -best[-1.0]


def _bin(space: BehaviourSpace, axis: int, value: float) -> int:
    m = space.measures[axis]
    i = math.floor((value - m.low) / (m.high - m.low) * m.bins)
    return min(max(i, 0), m.bins - 1)


def reachable_cells(space: BehaviourSpace) -> np.ndarray | None:
    """``(cells,)`` bool mask in the archive's flat cell order (row-major over the axes, as
    pyribs' ``GridArchive`` indexes), or None when the space has an episode-only axis or
    axes sharing parameters."""
    exact = exact_measure_functions(space)
    if len(exact) != len(space.measures):
        return None
    groups = list(param_groups(space).values())
    seen: set[int] = set()
    for g in groups:
        if seen & set(g.tolist()):
            return None
        seen |= set(g.tolist())
    per_axis = []
    for axis, m in enumerate(space.measures):
        lo, hi = axis_extent(space, axis)
        mask = np.zeros(m.bins, dtype=bool)
        mask[_bin(space, axis, lo):_bin(space, axis, hi) + 1] = True
        per_axis.append(mask)
    grid = per_axis[0]
    for mask in per_axis[1:]:
        grid = np.logical_and.outer(grid, mask)
    return grid.reshape(-1)


def reachable_share(space: BehaviourSpace) -> float | None:
    """Reachable cells / all cells, or None (see :func:`reachable_cells`)."""
    mask = reachable_cells(space)
    return None if mask is None else float(mask.mean())
