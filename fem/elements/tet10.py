r"""tet10: the 10-node quadratic tetrahedron (VTK/meshio ``tetra10``).

Node diagram (VTK order) on the reference tetrahedron ``xi, eta, zeta >= 0``,
``xi + eta + zeta <= 1``::

                3                        zeta
               /|\                        |
              / | \                       |
             7  |  9                      +---- eta
            /   8   \                    /
           /    |    \                 xi
          0 - - 6 - - 2
           \    |    /
            4   |   5
             \  |  /
              \ | /
                1

    corners  0 (0,0,0)  1 (1,0,0)  2 (0,1,0)  3 (0,0,1)
    edges    4:(0,1)  5:(1,2)  6:(0,2)  7:(0,3)  8:(1,3)  9:(2,3)

(gmsh numbers the last two edges the other way round, 8:(2,3) 9:(1,3); meshio swaps
them when it reads a ``.msh`` file, and Abaqus C3D10 uses the VTK order.)

Shape functions in volume coordinates ``L0 = 1 - xi - eta - zeta``, ``L1 = xi``,
``L2 = eta``, ``L3 = zeta``::

    corner a:           N_a = L_a (2 L_a - 1)
    edge (a, b):        N   = 4 L_a L_b

Quadrature: stiffness with the 4-point degree-2 rule (Keast; exact for straight-edged
elements, whose strains are linear), consistent mass with a 14-point degree-5 rule with
positive weights (N^T N is of degree 4). Both are given on the reference tetrahedron of
volume 1/6. ``quadrature(degree)`` returns the cheapest rule of at least that degree;
the assembly takes the rules from here, so the generic isoparametric kernel
(:mod:`fem.elements.isoparametric`) does the rest.
"""

from __future__ import annotations

import numpy as np

from fem.elements import ELEMENTS

CELL_TYPE = ELEMENTS["tet10"].cell_type  # the facts are declared in fem.elements
N_NODES = ELEMENTS["tet10"].nodes_per_cell
STIFFNESS_ORDER = 2  # polynomial degree of the stiffness rule
MASS_ORDER = 4  # polynomial degree the mass rule must integrate

#: corner pairs of the 6 edges; row e is the edge of local node 4 + e
EDGES = np.array([[0, 1], [1, 2], [0, 2], [0, 3], [1, 3], [2, 3]], dtype=np.int64)

_CORNERS = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
REFERENCE_NODES = np.vstack([_CORNERS, 0.5 * (_CORNERS[EDGES[:, 0]] + _CORNERS[EDGES[:, 1]])])

#: the 4 faces as (3 corners, 3 edge nodes), corners ordered with an outward normal
FACES = np.array(
    [
        [0, 2, 1, 6, 5, 4],
        [0, 1, 3, 4, 8, 7],
        [1, 2, 3, 5, 9, 8],
        [0, 3, 2, 7, 9, 6],
    ],
    dtype=np.int64,
)


def _symmetric_points(groups: list[tuple[str, float, float, float]]):
    """Points and weights from symmetry orbits given in barycentric form.

    Each group is ``(kind, a, b, w)``: ``'s4'`` is the centroid (a = b = 1/4), ``'s31'``
    the 4 permutations of (a, a, a, 1 - 3a), ``'s22'`` the 6 permutations of
    (a, a, b, b) with b = 1/2 - a.
    """
    pts, wts = [], []
    for kind, a, b, w in groups:
        if kind == "s4":
            bary = [(0.25, 0.25, 0.25, 0.25)]
        elif kind == "s31":
            c = 1.0 - 3.0 * a
            bary = [(c, a, a, a), (a, c, a, a), (a, a, c, a), (a, a, a, c)]
        elif kind == "s22":
            bary = [
                (a, a, b, b),
                (a, b, a, b),
                (a, b, b, a),
                (b, a, a, b),
                (b, a, b, a),
                (b, b, a, a),
            ]
        else:  # pragma: no cover - internal tables only
            raise ValueError(kind)
        for lam in bary:
            pts.append(lam[1:])  # (xi, eta, zeta) = (L1, L2, L3)
            wts.append(w)
    return np.array(pts, dtype=float), np.array(wts, dtype=float)


# Keast (1986) 4-point rule, degree 2; weights sum to 1/6.
_RULE_2 = _symmetric_points([("s31", 0.1381966011250105, 0.0, 1.0 / 24.0)])
# 14-point degree-5 rule with positive weights (Walkington 2000; Keast #6 family).
_RULE_5 = _symmetric_points(
    [
        ("s31", 0.0927352503108912, 0.0, 0.01224884051939366),
        ("s31", 0.3108859192633006, 0.0, 0.01878132095300264),
        ("s22", 0.0455037041256496, 0.4544962958743504, 0.007091003462846911),
    ]
)
# 1-point centroid rule, degree 1.
_RULE_1 = (np.array([[0.25, 0.25, 0.25]]), np.array([1.0 / 6.0]))


def quadrature(degree: int) -> tuple[np.ndarray, np.ndarray]:
    """Points (nq, 3) and weights (nq,) on the reference tetrahedron, exact to ``degree``.

    Degree 1: the centroid; 2: Keast's 4 points; 3 to 5: the 14-point rule.
    """
    if degree < 0:
        raise ValueError("quadrature degree must be >= 0")
    if degree <= 1:
        rule = _RULE_1
    elif degree == 2:
        rule = _RULE_2
    elif degree <= 5:
        rule = _RULE_5
    else:
        raise ValueError(f"no tetrahedral rule of degree {degree} (at most 5)")
    return rule[0].copy(), rule[1].copy()


def shape_functions(xi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Values (nq, 10) and reference derivatives (nq, 3, 10) at points ``xi`` (nq, 3)."""
    xi = np.atleast_2d(np.asarray(xi, dtype=float))
    nq = xi.shape[0]
    lam = np.empty((nq, 4))
    lam[:, 0] = 1.0 - xi.sum(axis=1)
    lam[:, 1:] = xi
    # d L_a / d xi_d: L0 -> -1 for every d; L_{d+1} -> 1
    dlam = np.zeros((3, 4))
    dlam[:, 0] = -1.0
    dlam[0, 1] = dlam[1, 2] = dlam[2, 3] = 1.0
    n = np.empty((nq, 10))
    dn = np.empty((nq, 3, 10))
    n[:, :4] = lam * (2.0 * lam - 1.0)
    dn[:, :, :4] = (4.0 * lam - 1.0)[:, None, :] * dlam[None, :, :]
    a, b = EDGES[:, 0], EDGES[:, 1]
    n[:, 4:] = 4.0 * lam[:, a] * lam[:, b]
    dn[:, :, 4:] = 4.0 * (dlam[None, :, a] * lam[:, None, b] + lam[:, None, a] * dlam[None, :, b])
    return n, dn
