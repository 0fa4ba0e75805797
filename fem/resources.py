"""Resource guards: refuse a model that cannot fit before spending minutes on it.

Two checks, both conservative estimates rather than promises:

* ``check_mesh_size`` before meshing: the cell count a generated mesh would have, so a
  typo such as a bare ``length: 35`` (35 m in SI) with ``size: 1 mm`` is refused in
  milliseconds instead of exhausting memory in the mesher.
* ``check_factor_memory`` before the first factorization: PARDISO's peak memory for the
  factor of K - sigma M of the L-35 meshes is ``9.5 (1 + 0.05 log2(n / 3.1e4))`` x 12 bytes
  per entry of K's upper triangle (its own reports, iparm[14..16]: 9.7 at 31k DOFs and
  10.5 at 165k with the variable-block storage; 13.2 at 165k and 14.0 at 1.26M DOFs
  without it); SuperLU stores L and U and fills more.
"""

from __future__ import annotations

import math
import os

import numpy as np
import scipy.sparse as sp

from fem.errors import CaseError, ModelError
from fem.mesh.structured import division_count

MAX_CELLS = 20_000_000  # beyond this even the mesh arrays alone are several GB


def available_memory_bytes() -> int:
    """Memory the OS can give this process now (psutil; /proc/meminfo as a fallback)."""
    try:
        import psutil

        return int(psutil.virtual_memory().available)
    except ImportError:  # pragma: no cover - psutil comes with dask.distributed
        with open("/proc/meminfo") as fh:
            info = dict(line.split(":", 1) for line in fh)
        return int(info["MemAvailable"].split()[0]) * 1024


def mesh_blocks(case) -> list[tuple[int, int, int]]:
    """(nx, ny, nz) cell counts of the generated strip and base blocks, as
    :func:`fem.mesh.structured.sensor_mesh` divides them; [] for imported meshes and
    beams. Counts only: no arrays, so an absurd size costs nothing."""
    spec = case.mesh
    if getattr(spec, "file", None) or spec.element == "beam":
        return []
    s, b = case.geometry.cantilever, case.geometry.base
    L, W, t = s.length, s.width, s.thickness
    hx, hy = spec.size_x or spec.size, spec.size_y or spec.size
    nz = spec.thickness_layers
    if b is None:
        return [(division_count(0.0, L, hx), division_count(-W / 2, W / 2, hy, (0.0,)), nz)]
    ny_strip = division_count(-W / 2, W / 2, hy, (0.0,))
    ny_base = ny_strip
    if b.width > W * (1 + 1e-9):
        ny_base += 2 * division_count(W / 2, b.width / 2, hy)
    below = b.height - t
    nz_below = (
        division_count(-b.height + t / 2, -t / 2, spec.base_size or spec.size)
        if below > 1e-9 * b.height
        else 0
    )
    return [
        (division_count(0.0, L, hx), ny_strip, nz),
        (division_count(-b.length, 0.0, hx), ny_base, nz + nz_below),
    ]


def estimate_cells(case) -> int:
    """Cells of the generated strip (+ base) mesh the case asks for (0 for imported)."""
    return int(sum(a * b * c for a, b, c in mesh_blocks(case)))


def estimate_nodes(case) -> int:
    """Nodes of the generated mesh: corner nodes of each block, plus the edge midside nodes
    for hex20 (the blocks' shared face counted twice: a slight overestimate)."""
    quadratic = case.mesh.element == "hex20"
    total = 0
    for a, b, c in mesh_blocks(case):
        total += (a + 1) * (b + 1) * (c + 1)
        if quadratic:
            total += a * (b + 1) * (c + 1) + (a + 1) * b * (c + 1) + (a + 1) * (b + 1) * c
    return int(total)


#: stiffness nonzeros per free DOF, an upper bound (L-35 hex20: 132 with one layer, 145 with two)
NNZ_PER_DOF = {"hex8": 75.0, "hex8i": 75.0, "hex20": 150.0}
#: bytes per stored entry of K held while factoring: K, K - sigma M, its upper triangle
#: for PARDISO and M's sparse part (measured peak: ~36)
MODEL_BYTES_PER_NNZ = 36.0


def check_mesh_size(case, force: bool = False) -> None:
    """Before meshing: CaseError naming mesh.size when the generated mesh would be absurdly
    large, ModelError when assembling and factoring it would not fit in memory."""
    n = estimate_cells(case)
    if n and not force:
        el = case.mesh.element
        dofs = 3 * estimate_nodes(case)
        nnz = NNZ_PER_DOF.get(el, 150.0) * dofs
        need = MODEL_BYTES_PER_NNZ * nnz + factor_bytes(dofs, nnz, "pardiso")
        free = available_memory_bytes()
        if need > 0.85 * free and n <= MAX_CELLS:
            raise ModelError(
                f"this mesh ({n:.3g} {el} elements, about {dofs:.3g} DOFs) needs about "
                f"{need / 2**30:.1f} GB to assemble and factor but only {free / 2**30:.1f} "
                "GB are free; use a coarser mesh.size, fewer mesh.thickness_layers, hex8i "
                "instead of hex20, or --force to try anyway."
            )
    if n > MAX_CELLS:
        s = case.geometry.cantilever
        raise CaseError(
            "mesh.size",
            f"a {case.mesh.size * 1e3:g} mm mesh of a {s.length * 1e3:g} x {s.width * 1e3:g} x "
            f"{s.thickness * 1e3:g} mm strip would have about {n:.3g} elements (limit "
            f"{MAX_CELLS:.0e}); coarsen mesh.size, or check the geometry's units (a bare "
            "number is metres).",
        )


def estimate_factor_bytes(A: sp.spmatrix, backend: str, complex_values: bool = False) -> float:
    """Bytes the factor of the symmetric matrix A is expected to need with ``backend``."""
    return factor_bytes(A.shape[0], A.nnz, backend, complex_values)


def factor_bytes(n: float, nnz: float, backend: str, complex_values: bool = False) -> float:
    """Factor bytes of an n x n symmetric matrix with nnz stored entries (both triangles)."""
    upper = (nnz + n) / 2
    fill = 9.5 * (1.0 + 0.05 * max(0.0, math.log2(max(n, 1) / 3.1e4)))
    entries = upper * fill
    value_bytes = 16 if complex_values else 8
    if backend == "superlu":
        entries *= 2.0 * 1.3  # L and U, and a column ordering that fills more
    return entries * (value_bytes + 4)


def check_factor_memory(
    A: sp.spmatrix, backend: str, force: bool = False, complex_values: bool = False
) -> float:
    """ModelError when the factorization would not fit in the available memory."""
    need = estimate_factor_bytes(A, backend, complex_values)
    free = available_memory_bytes()
    if need > 0.85 * free and not force and not os.environ.get("JERKFEM_FORCE"):
        raise ModelError(
            f"factoring this {A.shape[0]}-DOF model with {backend} needs about "
            f"{need / 2**30:.1f} GB but only {free / 2**30:.1f} GB are free; use a coarser "
            "mesh.size, fewer mesh.thickness_layers, hex8i instead of hex20, another "
            "linear-solver backend (JERKFEM_LINEAR_SOLVER), or --force to try anyway."
        )
    return need


def rigid_body_modes(eigenvalues: np.ndarray, K: sp.spmatrix, M: sp.spmatrix) -> np.ndarray:
    """Indices of modes with (numerically) zero stiffness: rigid-body motions or
    mechanisms. Zero is judged against the model's own scale, the median of
    diag(K)/diag(M), so it does not depend on units or mesh size."""
    kd, md = K.diagonal(), M.diagonal()
    ok = md > 0
    scale = float(np.median(kd[ok] / md[ok])) if ok.any() else 1.0
    return np.flatnonzero(np.asarray(eigenvalues) < 1e-12 * scale)
