"""The sensor model: mesh + materials + point mass + supports -> reduced K, M and readouts.

Everything downstream (static, modal, harmonic, sensor post-processing) works on the
``Model``: reduced matrices, the influence vectors of base excitation, and sparse
readout rows that turn a reduced displacement vector into the quantities the sensor
designer asks for (tip deflection, gyroscope rotation).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from fem.assembly import assemble
from fem.constraints import Coupling, Reduction, build_reduction, distributing_map
from fem.errors import CaseError, MeshError, ModelError
from fem.material import IsotropicMaterial
from fem.mesh import Mesh
from fem.mesh.quality import cell_volumes
from fem.mesh.structured import boundary_nodes, sensor_mesh
from fem.solve.lowrank import SparsePlusLowRank

AXES = {"x": 0, "y": 1, "z": 2}


@dataclass(frozen=True)
class PointMassModel:
    mass: float
    inertia: np.ndarray  # (3,) about the mass point, kg m^2
    position: np.ndarray  # (3,)
    coupled_nodes: np.ndarray
    coupling: str


@dataclass(frozen=True)
class Model:
    """A constrained, assembled model ready for solving (all SI)."""

    mesh: Mesh
    element: str
    K: sp.csr_matrix  # reduced stiffness
    M: sp.csr_matrix | SparsePlusLowRank  # reduced mass (a distributing mass: factored term)
    reduction: Reduction
    influence: np.ndarray  # (n_reduced, 3): T^T M_full r_d for unit translations d = x, y, z
    total_mass: float
    part_masses: dict[str, float]
    point_mass: PointMassModel | None
    readouts: dict[str, sp.csr_matrix] = field(default_factory=dict)  # name -> (1, n_red)
    dofs_per_node: int = 3  # full-vector DOFs per mesh node: 3 (solids) or 6 (beams)

    @property
    def n_dofs(self) -> int:
        return int(self.reduction.n_reduced)

    def node_displacements(self, q: np.ndarray) -> np.ndarray:
        """(n_nodes, 3[, m]) mesh displacements from reduced DOFs ``q`` (n_red[, m]).

        Only the three translations per node (beam rotations are dropped)."""
        full = self.reduction.expand(q)
        n, k = self.mesh.n_nodes, self.dofs_per_node
        return full[: k * n].reshape((n, k) + full.shape[1:])[:, :3]

    def read(self, name: str, q: np.ndarray) -> np.ndarray:
        """Apply readout ``name`` to reduced vectors ``q`` (n_red,) or (n_red, m)."""
        out = self.readouts[name] @ q
        return out[0] if out.ndim else out


def _dof_selector(dofs: np.ndarray, weights: np.ndarray, n_full: int) -> sp.csr_matrix:
    return sp.csr_matrix((weights, (np.zeros(dofs.size, dtype=int), dofs)), shape=(1, n_full))


def pinball_nodes(mesh: Mesh, candidates: np.ndarray, position: np.ndarray, radius: float):
    """Candidate nodes within ``radius`` of ``position``."""
    d = np.linalg.norm(mesh.points[candidates] - position, axis=1)
    return candidates[d <= radius * (1 + 1e-9)]


def coupling_candidates(mesh: Mesh, surface: str) -> np.ndarray:
    """Strip nodes a point mass may couple to: its top face, bottom face, or whole surface."""
    if surface == "top":
        return mesh.node_sets["strip_top"]
    if surface == "bottom":
        return mesh.node_sets["strip_bottom"]
    return np.intersect1d(boundary_nodes(mesh), mesh.node_sets["strip_all"])


def mesh_file_path(case) -> Path:
    """``mesh.file`` as an absolute path; a relative one is relative to the case file's
    folder (messages then show where it was looked for)."""
    path = Path(case.mesh.file).expanduser()
    if not path.is_absolute():
        path = Path(str(case.source)).parent.absolute() / path
    return Path(os.path.normpath(path))


def build_mesh(case) -> Mesh:
    """The mesh the case asks for: the structured strip (+ base), or ``mesh.file``.

    An imported mesh carries only the sets ``mesh.sets`` selects: node sets ``fixed``,
    ``coupling`` (default: the boundary nodes) and ``tip``, cell sets ``strip`` and
    ``base`` (see :func:`fem.mesh.roles.resolve_roles`).
    """
    if getattr(case.mesh, "file", None) is not None:
        from fem.mesh.read import CellTypeError, read_mesh
        from fem.mesh.roles import SelectionError, resolve_roles

        try:
            mesh = read_mesh(mesh_file_path(case), case.mesh.element, scale=case.mesh.unit)
            return resolve_roles(mesh, dict(case.mesh.sets), source=repr(case.mesh.file))
        except SelectionError as exc:
            raise CaseError(exc.key, exc.message) from None
        except CellTypeError as exc:
            raise CaseError("mesh.element", str(exc)) from None
        except MeshError as exc:
            raise CaseError("mesh.file", str(exc)) from None
    geo = case.geometry
    s = geo.cantilever
    base = None if geo.base is None else (geo.base.length, geo.base.width, geo.base.height)
    spec = case.mesh
    cell = "hex20" if spec.element == "hex20" else "hex8"
    return sensor_mesh(
        s.length, s.width, s.thickness, base, cell, spec.size,
        thickness_layers=spec.thickness_layers, size_x=spec.size_x, size_y=spec.size_y,
        base_size=spec.base_size,
    )  # fmt: skip


def reduced_matrices(
    reduction: Reduction, K: sp.spmatrix, M: sp.spmatrix, m_ref: np.ndarray
) -> tuple[sp.csr_matrix, sp.csr_matrix | SparsePlusLowRank]:
    """T^T K_full T and T^T M_full T for mesh matrices K, M and reference-node masses
    ``m_ref`` (6 per reference node: m, m, m, Ixx, Iyy, Izz; no stiffness there).

    The reference rows of T are the coupling maps, so the point mass adds
    ``U diag(m_ref) U^T`` (U = the reference rows of T, transposed), a dense block over
    the DOFs U touches. A rigid coupling (unit rows) or a beam's offset link touches at
    most one node's 6 DOFs: that block is added. A distributing coupling touches every
    coupled DOF, and its term is kept factored (:mod:`fem.solve.lowrank`)."""
    n_mesh = K.shape[0]
    T_mesh = reduction.T[:n_mesh]
    T_mesh_t = T_mesh.T.tocsr()
    Kr = (T_mesh_t @ K @ T_mesh).tocsr()
    Ms = (T_mesh_t @ M @ T_mesh).tocsr()
    if not m_ref.size:
        return Kr, Ms
    U = reduction.T[n_mesh:].T.tocsc()
    keep = m_ref != 0.0
    U, d = U[:, keep], m_ref[keep]
    if np.unique(U.indices).size <= 6:  # at most a 6 x 6 block: add it
        return Kr, (Ms + U @ sp.diags(d) @ U.T).tocsr()
    return Kr, SparsePlusLowRank(Ms, U, d)


def build_model(case, mesh: Mesh | None = None, lumped: bool = False) -> Model:
    """Assemble and constrain the sensor model described by ``case``."""
    if case.mesh.element == "beam":
        from fem.beam_model import build_beam_model

        return build_beam_model(case, mesh, lumped)
    mesh = mesh if mesh is not None else build_mesh(case)
    element = case.mesh.element
    imported = "coupling" in mesh.node_sets  # a mesh file's roles (fem.mesh.roles)
    mats = [
        IsotropicMaterial(m.youngs_modulus, m.poisson_ratio, m.density)
        for m in (case.material, case.base_material)
    ]
    material_id = np.zeros(mesh.n_cells, dtype=np.int64)
    if "base" in mesh.cell_sets:
        material_id[mesh.cell_sets["base"]] = 1
    try:
        K, M = assemble(mesh, element, mats, material_id, lumped=lumped)
    except MeshError as exc:  # inverted or degenerate cells of the user's file
        if not imported:
            raise
        raise CaseError("mesh.file", f"{case.mesh.file!r}: {exc}") from None
    n_nodes = mesh.n_nodes

    pm = None
    couplings = []
    n_ref = 0
    m_ref = np.zeros(0)
    if case.point_mass is not None:
        p = case.point_mass
        pos = np.asarray(p.position, float)
        if imported:
            candidates, where = mesh.node_sets["coupling"], "mesh.sets.coupling"
        else:
            candidates = coupling_candidates(mesh, p.surface)
            where = f"the strip's {p.surface} face"
        nodes = pinball_nodes(mesh, candidates, pos, p.pinball_radius)
        if nodes.size == 0:
            raise CaseError(
                "point_mass.pinball_radius",
                f"the pinball of radius {p.pinball_radius * 1e3:g} mm around "
                f"{tuple(round(v * 1e3, 4) for v in pos)} mm catches no node of "
                f"{where}; enlarge the radius or move point_mass.position.",
            )
        inertia = np.zeros(3) if p.inertia is None else np.asarray(p.inertia, float)
        pm = PointMassModel(p.mass, inertia, pos, nodes, p.coupling)
        couplings.append(Coupling(0, pos, nodes, p.coupling))
        n_ref = 1
        m_ref = np.concatenate([np.full(3, p.mass), inertia])

    fixed_nodes = mesh.node_sets["fixed"]
    fixed_dofs = (3 * fixed_nodes[:, None] + np.arange(3)).ravel()
    try:
        reduction = build_reduction(mesh.points, fixed_dofs, couplings, n_ref)
    except ModelError as exc:
        raise CaseError("point_mass.pinball_radius", str(exc)) from None
    n_full = reduction.n_full
    Kr, Mr = reduced_matrices(reduction, K, M, m_ref)
    # influence vectors T^T M_full r_d of unit rigid translations (mesh nodes and the
    # reference node move together)
    T = reduction.T
    rigid_nodes = np.zeros((3 * n_nodes, 3))
    for d in range(3):
        rigid_nodes[d::3, d] = 1.0
    M_rigid = M @ rigid_nodes
    influence = T[: 3 * n_nodes].T @ M_rigid
    total_mass = float(M_rigid[:, 2].sum())
    if n_ref:
        influence += T[3 * n_nodes : 3 * n_nodes + 3].T @ (m_ref[:3, None] * np.eye(3))
        total_mass += float(m_ref[2])
    influence = np.asarray(influence)
    volumes = cell_volumes(mesh)
    part_masses = {
        name: float(mats[i].density * volumes[mesh.cell_sets[name]].sum())
        for i, name in enumerate(("strip", "base"))
        if name in mesh.cell_sets
    }
    if pm is not None:
        part_masses["point_mass"] = pm.mass

    readouts: dict[str, sp.csr_matrix] = {}
    tip = mesh.node_sets.get("tip_centre", np.zeros(0, dtype=np.int64))
    if imported:  # mesh.sets.tip: the mean displacement of its nodes
        tip = mesh.node_sets["tip"]
    if tip.size:
        sel = tip if imported else tip[:1]
        for ax, d in AXES.items():
            readouts[f"tip_u{ax}"] = (
                _dof_selector(3 * sel + d, np.full(sel.size, 1.0 / sel.size), n_full) @ T
            ).tocsr()
    if pm is not None:
        for ax, d in AXES.items():
            sel = _dof_selector(np.array([3 * n_nodes + 3 + d]), np.ones(1), n_full)
            readouts[f"gyro_r{ax}"] = (sel @ T).tocsr()
            sel = _dof_selector(np.array([3 * n_nodes + d]), np.ones(1), n_full)
            readouts[f"gyro_u{ax}"] = (sel @ T).tocsr()
    else:
        face = mesh.node_sets["tip"]
        try:
            G = distributing_map(mesh.points[face], mesh.points[face].mean(axis=0))
        except ModelError:
            if not imported:
                raise
            raise CaseError(
                "mesh.sets.tip",
                "without a point mass the gyroscope reads the rotation of the tip set, which "
                "needs three or more nodes not on one line; select a face such as "
                "{plane: 'x = 35 mm'}.",
            ) from None
        dofs = (3 * face[:, None] + np.arange(3)).ravel()
        for ax, d in AXES.items():
            readouts[f"gyro_r{ax}"] = (_dof_selector(dofs, G[3 + d], n_full) @ T).tocsr()
            readouts[f"gyro_u{ax}"] = (_dof_selector(dofs, G[d], n_full) @ T).tocsr()
    return Model(
        mesh=mesh, element=element, K=Kr, M=Mr, reduction=reduction, influence=influence,
        total_mass=total_mass, part_masses=part_masses, point_mass=pm, readouts=readouts,
    )  # fmt: skip
