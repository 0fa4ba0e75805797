"""The sensor as 3D Timoshenko beams (``mesh.element: beam``), as the same ``Model``.

The same case file that drives the hex20 model drives this one; the pipeline (modal,
static, harmonic, sensor quantities, outputs) runs on the returned
:class:`fem.model.Model` unchanged. Side view (y out of the page)::

        z                 rigid link                       point mass (ref node)
        ^           o - - - - - - - o===o===o===o===o===o===o==*==o===o   strip beams
        |           |  (column top,  x=0                    x_m   x=L   (axis z = 0)
        +--> x      |   z = t/2)   root                      |
                    |  base column (beams along z,           * rigid offset to
                    |  section Lb x Wb, at x = -Lb/2)          (x_m, y_m, z_m)
                    o  fixed (z = t/2 - H)

* **Strip**: beams along x on the mid-plane axis (y = z = 0), section W x t, orientation
  vector v = +y (local y' across the width, z' through the thickness, see
  :mod:`fem.elements.beam`). Element length ``mesh.size`` (``size_x`` if given); the
  point mass's x is always a node.
* **Point mass**: a 6-DOF reference node at ``point_mass.position`` tied to the strip
  node at the same x by a rigid offset, u_ref = u_node + theta_node x (p - x_node),
  theta_ref = theta_node (a transformation in T, like ``fem.constraints``' rigid
  coupling). It carries the mass and the optional inertia. ``pinball_radius``,
  ``coupling`` and ``surface`` have no meaning on a line model and are ignored: the hex
  model's distributing coupling reads the least-squares rotation of the strip under the
  pinball, which for a beam is the slope at x_m (to O(R^2 w''')).
* **Root**: with no ``geometry.base`` the strip's root node (x = 0) is clamped. With a
  base, the base block is a vertical Timoshenko column at x = -Lb/2, y = 0 from its
  fixed bottom (z = t/2 - H) to its top (z = t/2), section Lb (along x) x Wb (along y),
  ``base_size`` elements, the base material; the strip root hangs on the column top
  through a rigid link. This "flexible root" carries the base's mass and its bending and
  shear compliance, but not the local 3D deformation of the block around the strip's
  joint, nor the plate (anticlastic) stiffening of a wide strip: that is where a hex20
  model differs from this one (docs/beam-and-study.md quantifies it).

Readouts as in the hex model: ``tip_u{x,y,z}`` are the tip node's translations (on the
axis, z = 0; the hex model reads the top surface at z = t/2, which for bending differs
only by the Poisson thickness change and, for u_x, by theta t/2), ``gyro_r*``/``gyro_u*``
the reference node's rotations/translations (the tip node's without a point mass).

Full DOF vector: 6 per mesh node (node-major ``ux uy uz rx ry rz``), then 6 for the
reference node; ``Model.dofs_per_node`` is 6.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from fem.constraints import Reduction, skew
from fem.elements.beam import assemble_beam, rectangle_section
from fem.errors import CaseError, ModelError
from fem.mesh import Mesh
from fem.mesh.structured import edges
from fem.model import AXES, Model, PointMassModel, reduced_matrices

DOFS = 6
STRIP_ORIENTATION = (0.0, 1.0, 0.0)


def _rigid_offset(r: np.ndarray) -> np.ndarray:
    """6 x 6: (u, theta) of a point at offset r from a node = this @ (u, theta) of the node."""
    R = np.eye(6)
    R[:3, 3:] = -skew(np.asarray(r, float))
    return R


def beam_mesh(case) -> Mesh:
    """The line mesh of the strip (and base column) described by ``case``.

    Node sets: ``fixed`` (clamped node), ``root`` (strip node at x = 0), ``tip`` and
    ``tip_centre`` (the tip node), ``mass`` (the strip node at the point mass's x),
    ``strip_all``, and with a base ``base_top``. Cell sets ``strip`` and ``base``.
    """
    spec = case.mesh
    if spec.file is not None:
        raise CaseError(
            "mesh.file",
            "a beam model builds its own line mesh from the geometry; remove mesh.file or "
            "use a solid element (hex20, hex8i, hex8).",
        )
    s = case.geometry.cantilever
    hx = spec.size_x if spec.size_x is not None else spec.size
    fixed_x = () if case.point_mass is None else (case.point_mass.position[0],)
    x = edges(0.0, s.length, hx, fixed=fixed_x)
    n_strip = x.size
    points = [np.column_stack([x, np.zeros_like(x), np.zeros_like(x)])]
    cells = [np.column_stack([np.arange(n_strip - 1), np.arange(1, n_strip)])]
    node_sets = {
        "root": np.array([0]),
        "tip": np.array([n_strip - 1]),
        "tip_centre": np.array([n_strip - 1]),
        "strip_all": np.arange(n_strip),
    }
    if case.point_mass is not None:
        node_sets["mass"] = np.array([int(np.argmin(np.abs(x - case.point_mass.position[0])))])
    cell_sets = {"strip": np.arange(n_strip - 1)}
    b = case.geometry.base
    if b is None:
        node_sets["fixed"] = np.array([0])
    else:
        hb = spec.base_size if spec.base_size is not None else spec.size
        z = edges(s.thickness / 2 - b.height, s.thickness / 2, hb)
        col = np.column_stack([np.full_like(z, -b.length / 2), np.zeros_like(z), z])
        ids = n_strip + np.arange(z.size)
        points.append(col)
        cells.append(np.column_stack([ids[:-1], ids[1:]]))
        cell_sets["base"] = n_strip - 1 + np.arange(z.size - 1)
        node_sets["fixed"] = ids[:1]
        node_sets["base_top"] = ids[-1:]
    return Mesh(
        points=np.concatenate(points),
        cells=np.concatenate(cells).astype(np.int64),
        cell_type="line",
        node_sets={k: np.asarray(v, np.int64) for k, v in node_sets.items()},
        cell_sets={k: np.asarray(v, np.int64) for k, v in cell_sets.items()},
    )


def _reduction(
    n_nodes: int, fixed: np.ndarray, links: list[tuple[int, int, np.ndarray]], n_ref: int
) -> Reduction:
    """T for clamped nodes and rigid links.

    ``links`` are (dependent slot, master node, offset) in dependency order; a slot < n_nodes
    is a mesh node, n_nodes + i is reference node i. Each dependent slot's 6 rows are the
    rigid-offset map times its master's rows (masters are independent, fixed, or earlier
    dependents).
    """
    n_full = DOFS * (n_nodes + n_ref)
    slots = lambda k: DOFS * k + np.arange(DOFS)  # noqa: E731
    fixed_mask = np.zeros(n_full, bool)
    fixed_mask[np.concatenate([slots(k) for k in fixed])] = True
    dep_mask = np.zeros(n_full, bool)
    for dep, _, _ in links:
        dep_mask[slots(dep)] = True
    indep = np.flatnonzero(~fixed_mask & ~dep_mask)
    T = np.zeros((n_full, indep.size))
    T[indep, np.arange(indep.size)] = 1.0
    for dep, master, r in links:  # a handful of links: no hot loop
        T[slots(dep)] = _rigid_offset(r) @ T[slots(master)]
    return Reduction(sp.csr_matrix(T), n_nodes, n_ref)


def _selector(dof: int, n_full: int, T: sp.csr_matrix) -> sp.csr_matrix:
    return (sp.csr_matrix(([1.0], ([0], [dof])), shape=(1, n_full)) @ T).tocsr()


def build_beam_model(case, mesh: Mesh | None = None, lumped: bool = False) -> Model:
    """Assemble and constrain the beam model of the sensor ``case`` (see module doc)."""
    if lumped:
        raise ModelError(
            "a lumped mass matrix is not available for beam elements; use the consistent mass."
        )
    mesh = mesh if mesh is not None else beam_mesh(case)
    s = case.geometry.cantilever
    n_nodes = mesh.n_nodes
    n_cells = mesh.n_cells
    base_cells = mesh.cell_sets.get("base", np.zeros(0, np.int64))
    mat = case.material
    bmat = case.base_material
    is_base = np.zeros(n_cells, bool)
    is_base[base_cells] = True
    E = np.where(is_base, bmat.youngs_modulus, mat.youngs_modulus)
    nu = np.where(is_base, bmat.poisson_ratio, mat.poisson_ratio)
    rho = np.where(is_base, bmat.density, mat.density)
    strip_sec = rectangle_section(s.width, s.thickness, mat.poisson_ratio)
    sections = [strip_sec] * n_cells
    orientation = np.tile(STRIP_ORIENTATION, (n_cells, 1))
    part_masses = {"strip": float(mat.density * strip_sec.area * s.length)}
    b = case.geometry.base
    if b is not None and base_cells.size:
        base_sec = rectangle_section(b.width, b.length, bmat.poisson_ratio)  # y' = y, z' = -x
        for c in base_cells:
            sections[c] = base_sec
        part_masses["base"] = float(bmat.density * b.length * b.width * b.height)
    K, M = assemble_beam(
        mesh.points, mesh.cells, orientation, E, E / (2.0 * (1.0 + nu)), rho, sections
    )

    links: list[tuple[int, int, np.ndarray]] = []
    root = int(mesh.node_sets["root"][0])
    if "base_top" in mesh.node_sets:
        top = int(mesh.node_sets["base_top"][0])
        links.append((root, top, mesh.points[root] - mesh.points[top]))
    pm = None
    n_ref = 0
    m_ref = np.zeros(0)
    if case.point_mass is not None:
        p = case.point_mass
        node = int(mesh.node_sets["mass"][0])
        pos = np.asarray(p.position, float)
        links.append((n_nodes, node, pos - mesh.points[node]))
        inertia = np.zeros(3) if p.inertia is None else np.asarray(p.inertia, float)
        pm = PointMassModel(p.mass, inertia, pos, np.array([node]), "rigid_offset")
        n_ref = 1
        m_ref = np.concatenate([np.full(3, p.mass), inertia])
        part_masses["point_mass"] = p.mass
    reduction = _reduction(n_nodes, mesh.node_sets["fixed"], links, n_ref)
    Kr, Mr = reduced_matrices(reduction, K, M, m_ref)
    M_full = sp.block_diag([M, sp.diags(m_ref)], format="csr") if n_ref else M

    n_full = reduction.n_full
    rigid = np.zeros((n_full, 3))
    for d in range(3):
        rigid[d::DOFS, d] = 1.0  # translations of every node and of the reference node
    Mr_full = M_full @ rigid
    influence = reduction.reduce_vector(Mr_full)
    total_mass = float(rigid[:, 2] @ Mr_full[:, 2])

    T = reduction.T
    tip = int(mesh.node_sets["tip_centre"][0])
    gyro = n_nodes if pm is not None else tip
    readouts = {}
    for ax, d in AXES.items():
        readouts[f"tip_u{ax}"] = _selector(DOFS * tip + d, n_full, T)
        readouts[f"gyro_u{ax}"] = _selector(DOFS * gyro + d, n_full, T)
        readouts[f"gyro_r{ax}"] = _selector(DOFS * gyro + 3 + d, n_full, T)
    return Model(
        mesh=mesh, element="beam", K=Kr, M=Mr, reduction=reduction, influence=influence,
        total_mass=total_mass, part_masses=part_masses, point_mass=pm, readouts=readouts,
        dofs_per_node=DOFS,
    )  # fmt: skip
