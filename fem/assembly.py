"""Global sparse K and M from a mesh: symbolic pattern, element colouring, numba kernels.

How it works (no Python loop over elements or DOF pairs anywhere):

1. The node-level sparsity pattern is that of ``B^T B`` (B the cell-node incidence
   matrix): the nodes of each node's cells, each once, sorted (a numba pass). Nodes
   numbered -1 (fixed ones, when only the kept nodes are assembled) are left out.
2. It is expanded to the DOF level (3 DOFs a node) in a numba kernel; every node block
   is a dense 3x3 block of the CSR rows (see ``fem.elements.kernels``).
3. The cells are cut into chunks of consecutive cells (neighbours in the mesh's order),
   greedily coloured so that no two chunks of one colour share a node; the element
   kernel runs in parallel over the chunks of each colour, cell after cell within a
   chunk, and adds every element matrix directly into the preallocated CSR data. (Cells
   coloured one by one share no node with the cell before them, so every element's rows
   came from memory: twice the time of the chunks' cache hits.)
4. The kernel also returns what the model needs from the same integrals: the cells'
   volumes, the min det J per cell (the Jacobian check) and M's row sums per node
   (:class:`Assembled`).

Compared with filling COO triplets (the textbook way), this needs only the final
``nnz`` values: a hex20 element has 3600 triplets, so 2e5 hex20 cells would need ~17 GB
of COO arrays (values and two index arrays, K and M) before the duplicate sum.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from numba import njit, prange

from fem.constraints import principal_submatrix
from fem.elements import hex8, hex8i, hex20, tet10
from fem.elements.hex8i import assemble_hex8i
from fem.elements.isoparametric import assemble_isoparametric
from fem.elements.quadrature import gauss_legendre_hex
from fem.errors import MeshError
from fem.material import IsotropicMaterial
from fem.mesh import Mesh
from fem.mesh.quality import (
    DEGENERATE_DET,
    cell_volumes,
    degenerate_cells,
    name_cells,
)

SOLID_ELEMENTS = {"hex8": hex8, "hex8i": hex8i, "hex20": hex20, "tet10": tet10}
#: corner nodes (the first ones) of each cell type: a cell's extent is theirs
CORNERS = {"hexahedron": 8, "hexahedron20": 8, "tetra10": 4}


@dataclass(frozen=True)
class Pattern:
    """Node-level CSR pattern (sorted) and its DOF-level expansions: full 3x3 node blocks
    for K, and only the block diagonals for M (an isotropic mass couples u_i with u_i
    only), so M stores a third of K's entries and has index arrays of its own."""

    node_indptr: np.ndarray
    node_indices: np.ndarray
    indptr: np.ndarray
    indices: np.ndarray
    n_dofs: int
    m_indptr: np.ndarray
    m_indices: np.ndarray


@njit(cache=True)
def _node_cells(cells: np.ndarray, n_nodes: int) -> tuple[np.ndarray, np.ndarray]:
    """The cells of each node as CSR (``ptr``, ``cell``), cells in increasing order
    (entries -1 of ``cells``, dropped nodes, are skipped)."""
    n_cells, nen = cells.shape
    ptr = np.zeros(n_nodes + 1, dtype=np.int64)
    for e in range(n_cells):
        for a in range(nen):
            if cells[e, a] >= 0:
                ptr[cells[e, a] + 1] += 1
    for v in range(n_nodes):
        ptr[v + 1] += ptr[v]
    fill = ptr[:-1].copy()
    node_cells = np.empty(ptr[-1], dtype=np.int64)
    for e in range(n_cells):
        for a in range(nen):
            v = cells[e, a]
            if v >= 0:
                node_cells[fill[v]] = e
                fill[v] += 1
    return ptr, node_cells


@njit(cache=True)
def _node_adjacency(cells: np.ndarray, n_nodes: int) -> tuple[np.ndarray, np.ndarray]:
    """Sorted CSR of the nodes sharing a cell with each node (itself included): the
    nodes of its cells, each once (a stamp array), then sorted per row."""
    ptr, node_cells = _node_cells(cells, n_nodes)
    nen = cells.shape[1]
    stamp = np.full(n_nodes, -1, dtype=np.int64)
    indptr = np.zeros(n_nodes + 1, dtype=np.int64)
    for v in range(n_nodes):
        count = 0
        for t in range(ptr[v], ptr[v + 1]):
            e = node_cells[t]
            for a in range(nen):
                w = cells[e, a]
                if w >= 0 and stamp[w] != v:
                    stamp[w] = v
                    count += 1
        indptr[v + 1] = indptr[v] + count
    indices = np.empty(indptr[-1], dtype=np.int64)
    stamp[:] = -1
    for v in range(n_nodes):
        k = indptr[v]
        for t in range(ptr[v], ptr[v + 1]):
            e = node_cells[t]
            for a in range(nen):
                w = cells[e, a]
                if w >= 0 and stamp[w] != v:
                    stamp[w] = v
                    indices[k] = w
                    k += 1
        indices[indptr[v] : k].sort()
    return indptr, indices


def node_pattern(cells: np.ndarray, n_nodes: int) -> tuple[np.ndarray, np.ndarray]:
    """Sorted CSR pattern of the node adjacency (nodes sharing a cell); a node numbered
    -1 in ``cells`` is dropped (no row, no column)."""
    return _node_adjacency(np.ascontiguousarray(cells, dtype=np.int64), n_nodes)


@njit(cache=True, parallel=True)
def _expand_mass_pattern(node_indptr, node_indices, indptr, indices):
    """Row 3r+i holds columns 3c+i of r's neighbours c, at 3 p_r + i n_r + k."""
    n_nodes = node_indptr.shape[0] - 1
    indptr[0] = 0
    for r in prange(n_nodes):
        p = node_indptr[r]
        nr = node_indptr[r + 1] - p
        for i in range(3):
            start = 3 * p + i * nr
            indptr[3 * r + i + 1] = start + nr
            for k in range(nr):
                indices[start + k] = 3 * node_indices[p + k] + i


@njit(cache=True, parallel=True)
def _expand_pattern(node_indptr, node_indices, indptr, indices):
    """Row 3r+i holds columns 3c+j of r's neighbours c, at 9 p_r + 3 i n_r + 3 k + j."""
    n_nodes = node_indptr.shape[0] - 1
    indptr[0] = 0
    for r in prange(n_nodes):
        p = node_indptr[r]
        nr = node_indptr[r + 1] - p
        for i in range(3):
            start = 9 * p + 3 * i * nr
            indptr[3 * r + i + 1] = start + 3 * nr
            for k in range(nr):
                c = 3 * node_indices[p + k]
                for j in range(3):
                    indices[start + 3 * k + j] = c + j


def build_pattern(cells: np.ndarray, n_nodes: int) -> Pattern:
    """Node and DOF CSR patterns for 3 DOFs a node (DOF indices int32 when they fit)."""
    node_indptr, node_indices = node_pattern(cells, n_nodes)
    nnz = 9 * int(node_indptr[-1])
    dtype = np.int32 if nnz < np.iinfo(np.int32).max else np.int64
    indptr, indices = np.empty(3 * n_nodes + 1, dtype), np.empty(nnz, dtype)
    _expand_pattern(node_indptr, node_indices, indptr, indices)
    m_indptr, m_indices = np.empty(3 * n_nodes + 1, dtype), np.empty(nnz // 3, dtype)
    _expand_mass_pattern(node_indptr, node_indices, m_indptr, m_indices)
    return Pattern(node_indptr, node_indices, indptr, indices, 3 * n_nodes, m_indptr, m_indices)


#: cells a thread assembles in a row, in the mesh's order: neighbours in that order share
#: nodes, so their rows of K and M are still in cache (cells of one colour share none)
CHUNK_CELLS = 32


@njit(cache=True)
def _greedy_colors(cells: np.ndarray, n_nodes: int, chunk: int):
    """Colour the chunks of ``chunk`` consecutive cells greedily: no two chunks of one
    colour share a node. Returns (color_ptr, chunks by colour, chunks in order)."""
    n_cells, nen = cells.shape
    count, node_cells = _node_cells(cells, n_nodes)
    n_chunks = (n_cells + chunk - 1) // chunk
    color = -np.ones(n_chunks, dtype=np.int64)
    # a chunk has at most chunk * nen * (max cells per node) neighbours: fewer colours
    max_valence = 0
    for v in range(n_nodes):
        max_valence = max(max_valence, count[v + 1] - count[v])
    stamp = -np.ones(chunk * nen * max_valence + 1, dtype=np.int64)
    n_colors = 0
    for g in range(n_chunks):
        for e in range(g * chunk, min((g + 1) * chunk, n_cells)):
            for a in range(nen):
                v = cells[e, a]
                for t in range(count[v], count[v + 1]):
                    c = color[node_cells[t] // chunk]
                    if c >= 0:
                        stamp[c] = g
        c = 0
        while stamp[c] == g:
            c += 1
        color[g] = c
        n_colors = max(n_colors, c + 1)
    order = np.argsort(color, kind="mergesort")
    ptr = np.zeros(n_colors + 1, dtype=np.int64)
    for g in range(n_chunks):
        ptr[color[g] + 1] += 1
    for c in range(n_colors):
        ptr[c + 1] += ptr[c]
    return ptr, order


def color_chunks(
    cells: np.ndarray, n_nodes: int, chunk: int = CHUNK_CELLS
) -> tuple[np.ndarray, np.ndarray]:
    """``(color_ptr, chunks_by_color)``: chunk g is cells ``g * chunk`` to
    ``(g + 1) * chunk - 1``; the chunks of one colour share no node, so threads assemble
    them at once. The order does not depend on the number of threads, so neither do the
    bits of K and M."""
    return _greedy_colors(np.ascontiguousarray(cells, dtype=np.int64), n_nodes, chunk)


def material_arrays(
    materials: Sequence[IsotropicMaterial],
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    lame = np.array([m.lame for m in materials], dtype=float).reshape(-1, 2)
    rho = np.array([m.density for m in materials], dtype=float)
    return np.ascontiguousarray(lame[:, 0]), np.ascontiguousarray(lame[:, 1]), rho


def _reference_data(module, order: int):
    """Quadrature points, shape values/derivatives and weights of an element's rule.

    The rule comes from the element module's ``quadrature(order)`` when it has one
    (tet10: ``order`` is the polynomial degree); hexahedra use the Gauss–Legendre
    product rule with ``order`` points per direction.
    """
    rule = getattr(module, "quadrature", gauss_legendre_hex)
    xi, w = rule(order)
    n, dn = module.shape_functions(xi)
    return xi, np.ascontiguousarray(n), np.ascontiguousarray(dn), w


def _check_jacobians(mesh: Mesh, *dn: np.ndarray) -> None:
    """Refuse cells whose det J is not positive at the kernel's reference points (before
    the kernel runs: hex8i inverts J at the centre, which fails inside numba)."""
    _refuse(mesh, degenerate_cells(mesh, np.concatenate(dn, axis=0)))


def _check_min_det(mesh: Mesh, min_det: np.ndarray) -> None:
    """The check of :func:`_check_jacobians` on the smallest det J per cell that the
    isoparametric kernel computed anyway (its 1 / det J is guarded, so a bad cell gives
    garbage entries, never a crash): the same criterion at the same points."""
    corners = mesh.points[mesh.cells[:, : CORNERS[mesh.cell_type]]]
    extent = (corners.max(axis=1) - corners.min(axis=1)).max(axis=1)
    with np.errstate(invalid="ignore"):
        ok = min_det > DEGENERATE_DET * extent**3  # NaN (non-finite nodes): not ok
    _refuse(mesh, np.flatnonzero(~ok))


def _refuse(mesh: Mesh, bad: np.ndarray) -> None:
    if bad.size:
        raise MeshError(
            f"{bad.size} cell(s) have a non-positive Jacobian (inverted or degenerate), "
            f"{name_cells(mesh, bad, limit=10)}; fix the node order or the geometry of those "
            "cells."
        )


@dataclass(frozen=True)
class Assembled:
    """Global K and M (CSR, 3 DOFs a node, node-major; only the kept nodes' DOFs when
    :func:`assemble_system` was given ``kept_nodes``), the cells' volumes (m^3, by the
    mass rule's quadrature of det J: the integrals the kernel already sums), and M's row
    sums per mesh node (M times a rigid translation, fixed nodes' columns included)."""

    K: sp.csr_matrix
    M: sp.csr_matrix
    cell_volumes: np.ndarray
    mass_row_sums: np.ndarray  # (n_nodes,) sum_b M_(a d)(b d) over all nodes b, any d


def assemble(
    mesh: Mesh,
    element: str,
    materials: Sequence[IsotropicMaterial],
    material_id: np.ndarray | None = None,
    lumped: bool = False,
    reduced: bool = False,
    pattern: Pattern | None = None,
) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    """Assemble the global stiffness K and mass M (CSR, 3 DOFs a node, node-major).

    ``materials[material_id[e]]`` is cell e's material (default: all cells material 0).
    ``lumped`` gives an HRZ-lumped diagonal mass; ``reduced`` selects 2x2x2 stiffness
    integration for hex20. Raises MeshError naming cells with a non-positive Jacobian at
    any integration point (checked before the element kernel runs).
    """
    system = assemble_system(mesh, element, materials, material_id, lumped, reduced, pattern)
    return system.K, system.M


def assemble_system(
    mesh: Mesh,
    element: str,
    materials: Sequence[IsotropicMaterial],
    material_id: np.ndarray | None = None,
    lumped: bool = False,
    reduced: bool = False,
    pattern: Pattern | None = None,
    kept_nodes: np.ndarray | None = None,
) -> Assembled:
    """:func:`assemble`, the cell volumes and M's row sums the kernel integrates on the
    way. ``kept_nodes`` (ascending): K and M of these nodes' DOFs only, entry for entry
    :func:`fem.constraints.principal_submatrix` of the full matrices (exact zeros
    dropped), assembled directly (the other nodes are fixed; their rows and columns are
    never stored); ``pattern`` must then be that of the kept nodes."""
    if element not in SOLID_ELEMENTS:
        raise ValueError(
            f"unknown solid element {element!r}; expected one of {sorted(SOLID_ELEMENTS)}"
        )
    module = SOLID_ELEMENTS[element]
    if mesh.cell_type != module.CELL_TYPE:
        raise MeshError(
            f"mesh cells are {mesh.cell_type!r} but element {element!r} needs {module.CELL_TYPE!r}."
        )
    cells = np.ascontiguousarray(mesh.cells, dtype=np.int64)
    points = np.ascontiguousarray(mesh.points, dtype=float)
    n_cells = cells.shape[0]
    mat = (
        np.zeros(n_cells, dtype=np.int64)
        if material_id is None
        else np.ascontiguousarray(material_id, dtype=np.int64)
    )
    lam, mu, rho = material_arrays(materials)
    if element == "hex8i":  # its kernel assembles every node: select afterwards
        system = _assemble_hex8i(mesh, cells, points, mat, lam, mu, rho, lumped, pattern)
        if kept_nodes is None:
            return system
        kept = (3 * np.asarray(kept_nodes)[:, None] + np.arange(3)).ravel()
        K, M = principal_submatrix(system.K, kept), principal_submatrix(system.M, kept)
        return Assembled(K, M, system.cell_volumes, system.mass_row_sums)
    pattern_cells, n_pattern = cells, mesh.n_nodes
    if kept_nodes is not None:
        number = np.full(mesh.n_nodes, -1, dtype=np.int64)
        number[kept_nodes] = np.arange(len(kept_nodes))
        pattern_cells, n_pattern = number[cells], len(kept_nodes)
    shared_pattern = pattern is not None  # the caller's: K and M must not edit its arrays
    pattern = pattern or build_pattern(pattern_cells, n_pattern)
    color_ptr, color_chunks_ = color_chunks(cells, mesh.n_nodes)
    kdata, mdata = _zeroed(pattern.indices.size), _zeroed(pattern.m_indices.size)
    min_det = np.empty(n_cells)  # checked after the kernel (_check_min_det)
    k_order = (
        module.REDUCED_STIFFNESS_ORDER
        if (reduced and element == "hex20")
        else (module.STIFFNESS_ORDER)
    )
    _, _, k_dn, k_w = _reference_data(module, k_order)
    _, m_n, m_dn, m_w = _reference_data(module, module.MASS_ORDER)
    same_rule = k_w.shape == m_w.shape and np.array_equal(k_dn, m_dn)
    volumes = np.empty(n_cells)
    mass_row_sums = np.zeros(mesh.n_nodes)
    assemble_isoparametric(
        points, cells, pattern_cells, CHUNK_CELLS, color_ptr, color_chunks_, mat, lam, mu, rho,
        k_dn, np.ascontiguousarray(k_w), m_n, m_dn, np.ascontiguousarray(m_w), same_rule,
        lumped, pattern.node_indptr, pattern.node_indices, kdata, mdata, min_det, volumes,
        mass_row_sums,
    )  # fmt: skip
    _check_min_det(mesh, min_det)
    shape = (pattern.n_dofs, pattern.n_dofs)
    K = _csr(kdata, pattern.indices, pattern.indptr, shape)
    M = _csr(mdata, pattern.m_indices, pattern.m_indptr, shape)
    if lumped:
        M = sp.csr_matrix(sp.diags(M.diagonal()))
    if kept_nodes is not None:  # as principal_submatrix: exact zeros dropped (in place)
        if shared_pattern:
            K.indices, M.indices = K.indices.copy(), M.indices.copy()
            K.indptr, M.indptr = K.indptr.copy(), M.indptr.copy()
        K.eliminate_zeros()
        M.eliminate_zeros()
    return Assembled(K, M, volumes, mass_row_sums)


def _zeroed(n: int) -> np.ndarray:
    """``np.zeros(n)`` whose pages this thread has written, in order, before a parallel
    kernel scatters into them. ``np.zeros`` maps pages that are not there yet, and the
    kernel's threads would then fault them in one by one in scattered order: at 0.5 mm
    (K and M data, ~700 MB) 1.8 s of system time against 0.16 s, and build_model 1.4 s
    against 0.5 s (benchmarks/build_model.py; benchmarks/README.md, "Fresh memory")."""
    out = np.empty(n)
    out.fill(0.0)
    return out


def _assemble_hex8i(mesh, cells, points, mat, lam, mu, rho, lumped, pattern) -> Assembled:
    pattern = pattern or build_pattern(cells, mesh.n_nodes)
    color_ptr, color_chunks_ = color_chunks(cells, mesh.n_nodes)
    kdata, mdata = _zeroed(pattern.indices.size), _zeroed(pattern.m_indices.size)
    min_det = np.empty(cells.shape[0])
    xi, n, dn, w = _reference_data(hex8, hex8i.STIFFNESS_ORDER)
    _, dn0 = hex8.shape_functions(np.zeros((1, 3)))
    _check_jacobians(mesh, dn, dn0)
    assemble_hex8i(
        points, cells, CHUNK_CELLS, color_ptr, color_chunks_, mat, lam, mu, rho,
        np.ascontiguousarray(xi), n, dn, w, np.ascontiguousarray(dn0[0]), lumped,
        pattern.node_indptr, pattern.node_indices, kdata, mdata, min_det,
    )  # fmt: skip
    shape = (pattern.n_dofs, pattern.n_dofs)
    K = _csr(kdata, pattern.indices, pattern.indptr, shape)
    M = _csr(mdata, pattern.m_indices, pattern.m_indptr, shape)
    if lumped:
        M = sp.csr_matrix(sp.diags(M.diagonal()))
    mass_row_sums = np.asarray(M.sum(axis=1)).ravel()[0::3]
    return Assembled(K, M, cell_volumes(mesh), mass_row_sums)


def _csr(data: np.ndarray, indices: np.ndarray, indptr: np.ndarray, shape) -> sp.csr_matrix:
    """A CSR matrix on the pattern's arrays (sorted rows, no duplicates), not copied."""
    A = sp.csr_matrix((data, indices, indptr), shape=shape, copy=False)
    A.has_sorted_indices = True
    return A
