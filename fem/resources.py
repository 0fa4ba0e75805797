"""Resource guards: refuse a model that cannot fit before spending minutes on it.

Two checks, both conservative estimates rather than promises:

* ``check_mesh_size`` before meshing: the cell count a generated mesh would have, so a
  typo such as a bare ``length: 35`` (35 m in SI) with ``size: 1 mm`` is refused in
  milliseconds instead of exhausting memory in the mesher.
* ``check_factor_memory`` before the first factorization: the factor of K - sigma M of
  a thin 3-D strip has about ``8 (1 + 0.3 log2(n / 3.1e4))`` times the entries of K's
  upper triangle (measured on the L-35 meshes: 8.0 at 31k DOFs; DESIGN.md's 12-15 GB at
  1.2M DOFs for the nested-dissection backends), SuperLU stores L and U and fills more.
"""

from __future__ import annotations

import math
import os

import numpy as np
import scipy.sparse as sp

from fem.errors import CaseError, ModelError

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


def estimate_cells(case) -> int:
    """Cells of the generated strip (+ base) mesh the case asks for (0 for imported)."""
    spec = case.mesh
    if getattr(spec, "file", None) or spec.element == "beam":
        return 0
    s, b = case.geometry.cantilever, case.geometry.base
    sx, sy = spec.size_x or spec.size, spec.size_y or spec.size
    nx = math.ceil(s.length / sx)
    width = s.width if b is None else max(s.width, b.width)
    ny = math.ceil(width / sy) + 1
    nz = spec.thickness_layers
    cells = nx * ny * nz
    if b is not None:
        below = max(b.height - s.thickness, 0.0)
        nzb = nz + math.ceil(below / (spec.base_size or spec.size))
        cells += math.ceil(b.length / sx) * ny * nzb
    return int(cells)


#: nodes per cell and stiffness nonzeros per DOF of thin-strip meshes (L-35 measurements)
NODES_PER_CELL = {"hex8": 1.7, "hex8i": 1.7, "hex20": 6.0}
NNZ_PER_DOF = {"hex8": 75.0, "hex8i": 75.0, "hex20": 135.0}


def check_mesh_size(case, force: bool = False) -> None:
    """Before meshing: CaseError naming mesh.size when the generated mesh would be absurdly
    large, ModelError when assembling and factoring it would not fit in memory."""
    n = estimate_cells(case)
    if n and not force:
        el = case.mesh.element
        dofs = 3 * NODES_PER_CELL.get(el, 6.0) * n
        nnz = NNZ_PER_DOF.get(el, 135.0) * dofs
        need = 40.0 * nnz + factor_bytes(dofs, nnz, "pardiso")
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
    fill = 8.0 * (1.0 + 0.3 * max(0.0, math.log2(max(n, 1) / 3.1e4)))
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
