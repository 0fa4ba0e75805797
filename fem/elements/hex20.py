"""hex20: the 20-node serendipity hexahedron, 3x3x3 Gauss (2x2x2 reduced optional).

Node diagram (VTK/meshio ``hexahedron20`` order)::

            7-----14------6
           /|            /|
         15 |          13 |            zeta
         /  19         /  18            |  eta
        4------12-----5   |             | /
        |   |         |   |             |/
        |   3-----10--|---2             +---- xi
       16  /         17  /
        | 11          |  9
        |/            |/
        0------8------1

    corners 0-7 as hex8; edge midpoints 8:(0,1) 9:(1,2) 10:(2,3) 11:(3,0)
    12:(4,5) 13:(5,6) 14:(6,7) 15:(7,4) 16:(0,4) 17:(1,5) 18:(2,6) 19:(3,7).

Shape functions (xi_a etc. the node's reference coordinates):
    corner:   N_a = (1+xi xi_a)(1+eta eta_a)(1+zeta zeta_a)(xi xi_a+eta eta_a+zeta zeta_a-2)/8
    midside (xi_a = 0): N_a = (1-xi^2)(1+eta eta_a)(1+zeta zeta_a)/4, likewise for eta, zeta.

Quadratic displacement fields: no shear locking in bending, even with one element
through the thickness. Reduced 2x2x2 stiffness integration has spurious modes in
single elements but not in connected meshes of two or more; it is an option, not the
default.
"""

from __future__ import annotations

import numpy as np

from fem.elements import ELEMENTS
from fem.elements.hex8 import REFERENCE_NODES as _CORNERS

CELL_TYPE = ELEMENTS["hex20"].cell_type  # the facts are declared in fem.elements
N_NODES = ELEMENTS["hex20"].nodes_per_cell
STIFFNESS_ORDER = 3
REDUCED_STIFFNESS_ORDER = 2
MASS_ORDER = 3

#: corner pairs of the edges of midside nodes 8..19 (VTK order)
EDGES = np.array(
    [[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [5, 6], [6, 7], [7, 4],
     [0, 4], [1, 5], [2, 6], [3, 7]],
    dtype=np.int64,
)  # fmt: skip
REFERENCE_NODES = np.vstack([_CORNERS, 0.5 * (_CORNERS[EDGES[:, 0]] + _CORNERS[EDGES[:, 1]])])

#: the 6 faces as (4 corners as in hex8.FACES, then the 4 edge nodes between them)
FACES = np.array(
    [
        [0, 3, 2, 1, 11, 10, 9, 8],
        [4, 5, 6, 7, 12, 13, 14, 15],
        [0, 1, 5, 4, 8, 17, 12, 16],
        [2, 3, 7, 6, 10, 19, 14, 18],
        [0, 4, 7, 3, 16, 15, 19, 11],
        [1, 2, 6, 5, 9, 18, 13, 17],
    ],
    dtype=np.int64,
)


def shape_functions(xi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Values (nq, 20) and reference derivatives (nq, 3, 20) at points ``xi`` (nq, 3)."""
    xi = np.atleast_2d(xi)
    nq = xi.shape[0]
    n = np.empty((nq, 20))
    dn = np.empty((nq, 3, 20))
    x = xi[:, None, :]  # (nq, 1, 3)
    # corners
    c = _CORNERS[None, :, :]
    f = 1.0 + x * c  # (nq, 8, 3)
    s = (x * c).sum(axis=2) - 2.0  # (nq, 8)
    n[:, :8] = 0.125 * f.prod(axis=2) * s
    for d in range(3):
        o1, o2 = [k for k in range(3) if k != d]
        dn[:, d, :8] = (
            0.125
            * c[:, :, d]
            * f[:, :, o1]
            * f[:, :, o2]
            * (
                2.0 * x[:, :, d] * c[:, :, d]
                + x[:, :, o1] * c[:, :, o1]
                + x[:, :, o2] * c[:, :, o2]
                - 1.0
            )
        )
    # midside nodes: one reference coordinate is zero
    mid = REFERENCE_NODES[8:]
    for m in range(12):
        node = 8 + m
        z = int(np.flatnonzero(mid[m] == 0.0)[0])
        o1, o2 = [k for k in range(3) if k != z]
        g = 1.0 - xi[:, z] ** 2
        h1 = 1.0 + xi[:, o1] * mid[m, o1]
        h2 = 1.0 + xi[:, o2] * mid[m, o2]
        n[:, node] = 0.25 * g * h1 * h2
        dn[:, z, node] = -0.5 * xi[:, z] * h1 * h2
        dn[:, o1, node] = 0.25 * g * mid[m, o1] * h2
        dn[:, o2, node] = 0.25 * g * h1 * mid[m, o2]
    return n, dn
