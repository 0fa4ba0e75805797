"""Resource guards: refuse a model that cannot fit before spending minutes on it.

Conservative estimates rather than promises, all in floating point (a count becomes an
integer only after it has passed its guard):

* ``check_mesh_size`` before meshing: the cell count a generated mesh would have, so a
  typo such as a bare ``length: 35`` (35 m in SI) with ``size: 1 mm`` is refused in
  milliseconds instead of exhausting memory in the mesher; the generated mesh's size comes
  from the element's builder (:mod:`fem.builders`), its density from
  :data:`fem.elements.ELEMENTS`.
* ``check_factor_memory`` before the first factorization: PARDISO's peak memory for the
  factor of K - sigma M of the L-35 meshes is ``9.5 (1 + 0.05 log2(n / 3.1e4))`` x 12 bytes
  per entry of K's upper triangle (its own reports, iparm[14..16]: 9.7 at 31k DOFs and
  10.5 at 165k with the variable-block storage; 13.2 at 165k and 14.0 at 1.26M DOFs
  without it); SuperLU stores L and U and fills more.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from fem.builders import MeshExtent, builder_for
from fem.elements import ELEMENTS
from fem.errors import CaseError, ModelError

MAX_CELLS = 20_000_000  # beyond this even the mesh arrays alone are several GB
#: a length (m) no sensor part has: beyond it a size guard blames the length's unit
IMPLAUSIBLE_LENGTH = 100.0


def available_memory_bytes() -> int:
    """Memory the OS can give this process now (psutil; /proc/meminfo as a fallback)."""
    try:
        import psutil

        return int(psutil.virtual_memory().available)
    except ImportError:  # pragma: no cover - psutil comes with dask.distributed
        with open("/proc/meminfo") as fh:
            info = dict(line.split(":", 1) for line in fh)
        return int(info["MemAvailable"].split()[0]) * 1024


def estimate_mesh(case) -> MeshExtent | None:
    """The generated mesh's size (floats, no arrays), by the element's builder; None for a
    mesh file."""
    return builder_for(case.mesh.element).estimate_mesh(case)


def estimate_cells(case) -> float:
    """Cells of the generated mesh the case asks for (0 for a mesh file)."""
    extent = estimate_mesh(case)
    return 0.0 if extent is None else extent.cells


def estimate_nodes(case) -> float:
    """Nodes of the generated mesh: corner nodes of each block, plus the edge midside nodes
    for hex20 (the blocks' shared face counted twice: a slight overestimate)."""
    extent = estimate_mesh(case)
    return 0.0 if extent is None else extent.nodes


#: bytes per stored entry of K held while factoring: K, K - sigma M, its upper triangle
#: for PARDISO and M's sparse part (measured peak: ~36)
MODEL_BYTES_PER_NNZ = 36.0


def _mm(length_m: float) -> str:
    return f"{length_m * 1e3:.3g} mm"


def check_mesh_size(case, force: bool = False) -> MeshExtent | None:
    """Before meshing, in floating point: CaseError naming the element-size key when an
    element is larger than the strip it divides, CaseError naming the size key (or the
    length key, when the length itself is implausible) when the generated mesh would be
    absurdly large, ModelError when assembling and factoring it would not fit in memory.
    Returns the estimate (None for a mesh file)."""
    extent = estimate_mesh(case)
    if extent is None:
        return None
    for span in extent.spans:
        if span.size > span.length * (1 + 1e-9):
            raise CaseError(
                span.size_key,
                f"an element size of {_mm(span.size)} is larger than the "
                f"{_mm(span.length)} {span.length_key} it divides; use a size of at most "
                f"a quarter of it (a bare number is metres).",
            )
    if not extent.cells <= MAX_CELLS:  # also catches inf and nan
        worst = extent.divisions[0]
        blame_length = not worst.length <= IMPLAUSIBLE_LENGTH
        key = worst.length_key if blame_length else worst.size_key
        fix = (
            f"check the unit of {worst.length_key} (a bare number is metres; no sensor part "
            f"is longer than {IMPLAUSIBLE_LENGTH:g} m)"
            if blame_length
            else f"coarsen {worst.size_key}, or check the unit of {worst.length_key} (a bare "
            "number is metres)"
        )
        raise CaseError(
            key,
            f"elements of {_mm(worst.size)} along the {_mm(worst.length)} "
            f"{worst.length_key} make a mesh of about {extent.cells:.3g} elements (limit "
            f"{MAX_CELLS:.0e}); {fix}.",
        )
    if force:
        return extent
    dofs, nnz = model_size_estimate(case, extent)
    need = MODEL_BYTES_PER_NNZ * nnz + factor_bytes(dofs, nnz, "pardiso")
    free = available_memory_bytes()
    if need > 0.85 * free:
        raise ModelError(
            f"this mesh ({extent.cells:.3g} {case.mesh.element} elements, about {dofs:.3g} "
            f"DOFs) needs about {need / 2**30:.1f} GB to assemble and factor but only "
            f"{free / 2**30:.1f} GB are free; use a coarser mesh.size, fewer "
            "mesh.thickness_layers, hex8i instead of hex20, or --force to try anyway."
        )
    return extent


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


# --------------------------------------------------------------------------- the sweep

#: measured on the L-35 model (2 busy cores, 400,000 points): a modal-superposition
#: sweep with its outputs costs 0.1 ms per grid point (2 s sweep, 27 s frf.csv and the
#: other tables, 10 s figures), 1.4 KB of memory and 390 bytes of frf.csv
MODAL_SECONDS_PER_POINT = 1.0e-4
MODAL_BYTES_PER_POINT = 1.4e3
OUTPUT_BYTES_PER_POINT = 400.0
#: a full (direct) complex solve: 2.4-2.7 s per frequency on the 1 mm L-35 hex20 model
#: (31k DOFs, 0.39 GB of complex factor; 2 busy cores; benchmarks/README.md section 10;
#: 3 s with a margin); other models scale with their factor size
FULL_SECONDS_PER_SOLVE = 3.0
FULL_REFERENCE_BYTES = 0.39e9
#: the Krylov full method (fem.solve.krylov), measured on the 1 mm L-35 (31k DOFs, 2 busy
#: cores; ``benchmarks/harmonic.py`` and README section 10): the modal solve's factor of
#: K - sigma M is the first expansion point; the basis of 14 vectors took 8 solves on it
#: and no new factorization; each frequency then costs a projected solve and its true
#: residual (products with K V and M V): 2.0 ms per frequency (715 frequencies: 2.35 s,
#: 315: 1.55 s), 4.6e-9 s per frequency, vector and DOF. The estimate allows one real
#: factorization (0.8 s, a further expansion point) and scales it and the solves (0.1 s
#: each) with the factor's size as the direct solves are
KRYLOV_FACTORIZATIONS = 1
KRYLOV_FACTOR_SECONDS = 1.0
KRYLOV_SOLVES = 8
KRYLOV_SECONDS_PER_SOLVE = 0.1
KRYLOV_VECTORS = 14
KRYLOV_SECONDS_PER_ENTRY = 5e-9
#: refused unless --force: a sweep longer than an hour, or result files beyond 1 GB
MAX_SWEEP_SECONDS = 3600.0
MAX_OUTPUT_BYTES = 2.0**30
#: the band grid of every method, the extra log-spaced Bode points, and the
#: frequencies packed around each mode in range (fem.solve.harmonic.frequency_grid)
BAND_POINTS, BODE_POINTS, CLUSTER_POINTS_PER_MODE = 400, 300, 13


@dataclass(frozen=True)
class SweepCost:
    """The estimated cost of a harmonic sweep and its outputs (floats: estimates)."""

    method: str
    frequencies: float  # frequencies of the sweep grid (harmonic.points + clustered ones)
    solves: float  # full complex solves (the full method), 0 for modal superposition
    seconds: float  # the sweep and writing its tables and figures
    bytes: float  # memory held
    output_bytes: float  # result files (frf.csv dominates)

    def describe(self) -> str:
        if self.method == "full":
            what = (
                f"{self.frequencies:.3g} frequencies by a Krylov reduced model of the full "
                f"system (at most {self.solves:.3g} new factorization(s), "
                f"{KRYLOV_SOLVES} solves, then a projected solve per frequency)"
            )
        elif self.solves:
            what = f"{self.solves:.3g} full complex solves"
        else:
            what = f"{self.frequencies:.3g} frequencies by modal superposition"
        return (
            f"{what}, {_duration(self.seconds)}, {_size(self.bytes)} of memory and "
            f"{_size(self.output_bytes)} of files"
        )


def _size(n_bytes: float) -> str:
    if n_bytes < 2**20:
        return f"{n_bytes / 2**10:.0f} KB"
    if n_bytes < 2**30:
        return f"{n_bytes / 2**20:.0f} MB"
    return f"{n_bytes / 2**30:.3g} GB"


def _duration(seconds: float) -> str:
    if seconds < 1:
        return "under a second"
    if seconds < 120:
        return f"about {seconds:.0f} s"
    if seconds < 7200:
        return f"about {seconds / 60:.0f} min"
    return f"about {seconds / 3600:.3g} h"


def estimate_sweep_cost(case, n_dofs: float, nnz: float) -> SweepCost | None:
    """The cost of ``case.harmonic`` on a model of ``n_dofs`` free DOFs and ``nnz`` stiffness
    entries, before it starts (None: no sweep). Floats throughout: the counts may be
    absurd."""
    spec = case.harmonic
    if spec is None:
        return None
    grid = float(spec.points) + len(spec.probes)  # the probes are points of the grid
    if spec.cluster:
        grid += CLUSTER_POINTS_PER_MODE * case.modal.modes
    output = OUTPUT_BYTES_PER_POINT * grid
    if spec.method == "modal":
        return SweepCost(
            "modal", grid, 0.0, MODAL_SECONDS_PER_POINT * grid, MODAL_BYTES_PER_POINT * grid,
            output,
        )  # fmt: skip
    # the full methods solve the grid, the band statistics' own frequencies
    # (fem.pipeline.band_frequencies) and the calibration's
    solves = grid + BAND_POINTS + len(case.calibration.frequencies_hz)
    factor = factor_bytes(n_dofs, nnz, "pardiso", complex_values=True)
    scale = max(factor / FULL_REFERENCE_BYTES, 0.05)
    if spec.method == "full":  # Krylov: a factorization, basis solves, projected solves
        seconds = scale * (
            KRYLOV_FACTOR_SECONDS * KRYLOV_FACTORIZATIONS + KRYLOV_SECONDS_PER_SOLVE * KRYLOV_SOLVES
        )
        seconds += KRYLOV_SECONDS_PER_ENTRY * solves * KRYLOV_VECTORS * n_dofs
        held = 8.0 * n_dofs * 3 * KRYLOV_VECTORS + 16.0 * solves * KRYLOV_VECTORS
        return SweepCost("full", solves, KRYLOV_FACTORIZATIONS, seconds, held + factor, output)
    seconds = FULL_SECONDS_PER_SOLVE * scale * solves
    held = 16.0 * n_dofs * solves  # every solved response is kept until the end
    return SweepCost("full-direct", grid, solves, seconds, held + factor, output)


def check_sweep_cost(case, n_dofs: float, nnz: float, force: bool = False) -> SweepCost | None:
    """CaseError naming harmonic.points when the sweep would take longer than
    :data:`MAX_SWEEP_SECONDS`, need more memory than is free or write more than
    :data:`MAX_OUTPUT_BYTES` (unless ``force``)."""
    cost = estimate_sweep_cost(case, n_dofs, nnz)
    if cost is None or force or os.environ.get("JERKFEM_FORCE"):
        return cost
    free = available_memory_bytes()
    if not cost.seconds <= MAX_SWEEP_SECONDS:
        limit = f"longer than the {MAX_SWEEP_SECONDS / 60:.0f} min allowed"
    elif not cost.bytes <= 0.85 * free:
        limit = f"more memory than the {_size(free)} free"
    elif not cost.output_bytes <= MAX_OUTPUT_BYTES:
        limit = f"more than the {_size(MAX_OUTPUT_BYTES)} of result files allowed"
    else:
        return cost
    fix = "use fewer harmonic.points"
    if cost.method != "modal":
        fix += " or harmonic.method: modal"
    raise CaseError(
        "harmonic.points",
        f"{case.harmonic.points:.3g} points make a sweep of {cost.describe()}, {limit}; "
        f"{fix}, or --force to run it anyway.",
    )


def model_size_estimate(case, extent: MeshExtent) -> tuple[float, float]:
    """(free DOFs, stiffness nonzeros) of the model on a generated mesh, upper bounds."""
    facts = ELEMENTS[case.mesh.element]
    dofs = facts.dofs_per_node * extent.nodes
    return dofs, facts.nnz_per_dof * dofs


#: transient costs (measured on the L-35, 2 shared cores): modal superposition per step
#: and mode, Newmark per step and DOF (a solve and two products with the reduced matrices)
TRANSIENT_MODAL_SECONDS_PER_STEP_MODE = 2e-7
TRANSIENT_FULL_SECONDS_PER_STEP_DOF = 1.2e-6
MAX_TRANSIENT_SECONDS = 1800.0


@dataclass(frozen=True)
class TransientCost:
    """The transient analysis' record and its estimated cost (at least: the integration
    step, set by the first mode, is at most the record's own)."""

    record: object  # fem.transient.records.Record, read and checked
    steps: float  # integration steps, at least
    seconds: float

    def describe(self) -> str:
        r = self.record
        return (
            f"record of {r.accel.size} samples at {1 / r.time_step:g} Hz ({r.duration:g} s), "
            f"at least {self.steps:.3g} steps (the step follows mode 1), "
            f"{_duration(self.seconds)} (a lower bound)"
        )


def read_transient_record(case):
    """The transient section's record, read and checked before anything else (a bad
    record is a RecordError naming the file); None without a transient section."""
    spec = case.transient
    if spec is None:
        return None
    if case.harmonic is None:
        raise CaseError(
            "transient",
            "needs a harmonic section: the jerk estimate divides the rotation rate by the "
            "calibration's S_j and uses the harmonic damping; add harmonic: {range: [0 Hz, "
            "300 Hz], damping: {ratio: 0.02}}.",
        )
    from fem.transient.analysis import case_record_path
    from fem.transient.records import read_record

    return read_record(case_record_path(case), spec.component)


def check_transient_steps(
    method: str, steps: float, n_dofs: float, modes: int, force: bool = False, least: str = ""
) -> float:
    """The estimated seconds of a transient integration of ``steps`` steps; CaseError
    naming transient.method when the full method would take longer than
    :data:`MAX_TRANSIENT_SECONDS` (unless ``force``). ``least`` qualifies the estimate."""
    if method == "full":
        seconds = TRANSIENT_FULL_SECONDS_PER_STEP_DOF * steps * n_dofs
    else:
        seconds = TRANSIENT_MODAL_SECONDS_PER_STEP_MODE * steps * modes
    if seconds > MAX_TRANSIENT_SECONDS and not (force or os.environ.get("JERKFEM_FORCE")):
        raise CaseError(
            "transient.method",
            f"the full method takes {steps:.3g} steps of a {n_dofs:.3g}-DOF model for this "
            f"record, {_duration(seconds)}{least}; use transient.method: modal (the same "
            "answer within 0.5% on the L-35), a shorter record, or --force.",
        )
    return seconds


def check_transient_cost(case, record, n_dofs: float, force: bool = False) -> TransientCost | None:
    """The cost of the transient analysis of ``record`` (read by
    :func:`read_transient_record`) before any solve: its steps are at least its samples."""
    if case.transient is None:
        return None
    steps = float(record.accel.size)
    seconds = check_transient_steps(
        case.transient.method, steps, n_dofs, case.modal.modes, force, " at least"
    )
    return TransientCost(record, steps, seconds)
