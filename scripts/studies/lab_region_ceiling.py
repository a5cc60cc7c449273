#!/usr/bin/env python3
"""Coverage ceiling of BC1 & BC2 with 2 goals in sa-qd's goal region and in the lab's.

The lab's shared-autonomy domain (icaros-usc/dsas, ``BC_collab.tml``; shared/notes/
surrogate-search.md) puts both goals in x in [0.52, 0.68], y in [-0.08, 0.18] of its robot
frame, disturbances in [-0.05, 0.05], on the same 25 x 100 grid (goal distance [0, 0.32],
human variation [0, 0.112]). The ceiling needs no episode: it is the share of cells the
parameter box can reach (sa_qd_master.search.reachable_cells). Prints one line per region.

Usage: scripts/studies/lab_region_ceiling.py   (about a minute)
"""

from __future__ import annotations

from sa_qd_master.search.lab_region import lab_space
from sa_qd_master.search.reachable_cells import axis_extent, reachable_share
from sa_qd_master.search.spaces import make_space


def main() -> None:
    for title, space in (("sa-qd region x [0, 0.25], y [0, 0.2]", make_space("distance-variation", goals=2)),
                         ("lab region x [0.52, 0.68], y [-0.08, 0.18]", lab_space())):
        extents = [axis_extent(space, a) for a in range(2)]
        share = reachable_share(space)
        print(f"{title}: goal distance [{extents[0][0]:.4f}, {extents[0][1]:.4f}] m, human variation "
              f"[{extents[1][0]:.4f}, {extents[1][1]:.4f}] m; reachable cells {round(share * space.cells)} "
              f"of {space.cells} ({100 * share:.1f}%)")


if __name__ == "__main__":
    main()
