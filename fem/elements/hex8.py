"""hex8: the trilinear 8-node hexahedron, full 2x2x2 Gauss integration.

Node diagram (VTK/meshio order) with reference coordinates (xi, eta, zeta)::

        7-------6          zeta
       /|      /|           |  eta
      4-------5 |           | /
      | 3-----|-2           |/
      |/      |/            +---- xi
      0-------1

    0 (-1,-1,-1)  1 (+1,-1,-1)  2 (+1,+1,-1)  3 (-1,+1,-1)
    4 (-1,-1,+1)  5 (+1,-1,+1)  6 (+1,+1,+1)  7 (-1,+1,+1)

Shape functions N_a = (1 + xi xi_a)(1 + eta eta_a)(1 + zeta zeta_a) / 8.

Kept as the honest bad example: with one element through a thin strip it locks in
bending (parasitic shear), so its frequencies come out far too high.
"""

from __future__ import annotations

import numpy as np

from fem.elements import ELEMENTS

CELL_TYPE = ELEMENTS["hex8"].cell_type  # the facts are declared in fem.elements
N_NODES = ELEMENTS["hex8"].nodes_per_cell
STIFFNESS_ORDER = 2
MASS_ORDER = 2

REFERENCE_NODES = np.array(
    [
        [-1, -1, -1],
        [1, -1, -1],
        [1, 1, -1],
        [-1, 1, -1],
        [-1, -1, 1],
        [1, -1, 1],
        [1, 1, 1],
        [-1, 1, 1],
    ],
    dtype=float,
)

#: the 6 faces as corner quadruples, ordered with an outward normal (right-handed)
FACES = np.array(
    [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [2, 3, 7, 6], [0, 4, 7, 3], [1, 2, 6, 5]],
    dtype=np.int64,
)


def shape_functions(xi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Values (nq, 8) and reference derivatives (nq, 3, 8) at points ``xi`` (nq, 3)."""
    xi = np.atleast_2d(xi)
    f = 1.0 + xi[:, None, :] * REFERENCE_NODES[None, :, :]  # (nq, 8, 3)
    n = 0.125 * f.prod(axis=2)
    dn = np.empty((xi.shape[0], 3, 8))
    for d in range(3):
        others = [k for k in range(3) if k != d]
        dn[:, d, :] = 0.125 * REFERENCE_NODES[None, :, d] * f[:, :, others[0]] * f[:, :, others[1]]
    return n, dn
