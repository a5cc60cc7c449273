"""The goal region of the lab's follow-up (icaros-usc/dsas, ``BC_collab.tml``) as an sa-qd space.

The lab puts both goals in x in [0.52, 0.68], y in [-0.08, 0.18] of its robot frame [m],
disturbances in [-0.05, 0.05], on the same 25 x 100 grid as sa-qd's BC1 & BC2 with 2 goals
(shared/notes/surrogate-search.md). :func:`lab_space` is sa-qd's ``distance-variation`` space
with 2 goals whose goal box is the lab's: the measures (goal distance, human variation) depend
only on the box's shape, so this space has the lab's cells and reachable set; it is not the
lab's scene (its start and arm differ), and no episode is run in it.
"""

from __future__ import annotations

import copy

from sa_qd_master.search.spaces import BehaviourSpace, make_space

__all__ = ["LAB_X", "LAB_Y", "lab_space"]

LAB_X: tuple[float, float] = (0.52, 0.68)
LAB_Y: tuple[float, float] = (-0.08, 0.18)


def lab_space() -> BehaviourSpace:
    """sa-qd's distance-variation space with 2 goals, its goal box replaced by the lab's."""
    space = make_space("distance-variation", goals=2)
    enc = copy.copy(space.encoding)
    enc.lower = enc.lower.copy()
    enc.upper = enc.upper.copy()
    for i in range(2):
        enc.lower[2 * i:2 * i + 2] = (LAB_X[0], LAB_Y[0])
        enc.upper[2 * i:2 * i + 2] = (LAB_X[1], LAB_Y[1])
    return BehaviourSpace(name=space.name, measures=space.measures, n_goals=2, encoding=enc)
