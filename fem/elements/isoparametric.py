"""Assembly kernel for displacement-based isoparametric solids (hex8, hex20, tet10).

The element matrices are the textbook ones,

    K_e = sum_q w_q det J_q  B_q^T D B_q,      M_e = sum_q w_q det J_q rho N_q^T N_q,

with the isotropic B^T D B product written in index form (see
``kernels.add_isotropic_stiffness``). Elements are processed colour by colour
(no two elements of one colour share a node), in parallel within a colour, and each
element adds straight into the global CSR data.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from fem.elements.kernels import (
    add_isotropic_stiffness,
    add_isotropic_stress,
    hrz_lump,
    jacobian_inverse,
    physical_gradients,
    scatter_element,
    symmetrize_upper,
)


@njit(parallel=True, cache=True)
def assemble_isoparametric(
    points: np.ndarray,
    cells: np.ndarray,
    color_ptr: np.ndarray,
    color_elems: np.ndarray,
    mat_id: np.ndarray,
    lam: np.ndarray,
    mu: np.ndarray,
    rho: np.ndarray,
    k_dn: np.ndarray,
    k_w: np.ndarray,
    m_n: np.ndarray,
    m_dn: np.ndarray,
    m_w: np.ndarray,
    lumped: bool,
    indptr: np.ndarray,
    indices: np.ndarray,
    kdata: np.ndarray,
    mdata: np.ndarray,
    min_det: np.ndarray,
) -> None:
    """Add K and M of every cell into ``kdata``/``mdata``; record min det J per cell.

    ``k_dn`` (nq, 3, n) and ``k_w`` (nq,) are the stiffness rule's reference shape
    derivatives and weights; ``m_n``, ``m_dn``, ``m_w`` the mass rule's.
    """
    n = cells.shape[1]
    for c in range(color_ptr.shape[0] - 1):
        for t in prange(color_ptr[c], color_ptr[c + 1]):
            e = color_elems[t]
            nodes = cells[e]
            xe = np.empty((n, 3))
            for a in range(n):
                for i in range(3):
                    xe[a, i] = points[nodes[a], i]
            ke = np.zeros((3 * n, 3 * n))
            ms = np.zeros((n, n))
            grad = np.empty((3, n))
            jinv = np.empty((3, 3))
            m = mat_id[e]
            dmin = np.inf
            for q in range(k_w.shape[0]):
                det = jacobian_inverse(k_dn[q], xe, jinv)
                dmin = min(dmin, det)
                physical_gradients(jinv, k_dn[q], grad, 0)
                add_isotropic_stiffness(ke, grad, lam[m], mu[m], k_w[q] * det)
            symmetrize_upper(ke)
            for q in range(m_w.shape[0]):
                det = jacobian_inverse(m_dn[q], xe, jinv)
                dmin = min(dmin, det)
                f = m_w[q] * det * rho[m]
                for a in range(n):
                    fa = f * m_n[q, a]
                    for b in range(n):
                        ms[a, b] += fa * m_n[q, b]
            if lumped:
                hrz_lump(ms)
            min_det[e] = dmin
            scatter_element(nodes, ke, ms, indptr, indices, kdata, mdata)


@njit(parallel=True, cache=True)
def sample_stresses(
    points: np.ndarray,
    cells: np.ndarray,
    mat_id: np.ndarray,
    lam: np.ndarray,
    mu: np.ndarray,
    dn: np.ndarray,
    u: np.ndarray,
    out: np.ndarray,
) -> None:
    """Stresses of ``m`` displacement fields at the sampling points of every cell.

    ``dn`` (ns, 3, n) are the reference shape derivatives at the ns sampling points,
    ``u`` (n_nodes, 3, m) the node displacements; ``out`` (n_cells, ns, 6, m) receives
    sigma = D B u_e in Voigt order (xx, yy, zz, yz, xz, xy).
    """
    n = cells.shape[1]
    m = u.shape[2]
    for e in prange(cells.shape[0]):
        nodes = cells[e]
        xe = np.empty((n, 3))
        for a in range(n):
            for i in range(3):
                xe[a, i] = points[nodes[a], i]
        grad = np.empty((3, n))
        jinv = np.empty((3, 3))
        h = np.empty((3, 3))
        sample = out[e]
        mat = mat_id[e]
        for q in range(dn.shape[0]):
            jacobian_inverse(dn[q], xe, jinv)
            physical_gradients(jinv, dn[q], grad, 0)
            for k in range(m):
                for i in range(3):
                    for j in range(3):
                        s = 0.0
                        for a in range(n):
                            s += u[nodes[a], i, k] * grad[j, a]
                        h[i, j] = s
                add_isotropic_stress(h, lam[mat], mu[mat], sample, q, k)
