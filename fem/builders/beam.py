"""The sensor as 3D Timoshenko beams (``mesh.element: beam``), as the same ``Model``.

The same case file that drives the hex20 model drives this one; the pipeline (modal,
static, harmonic, sensor quantities, outputs) runs on the returned
:class:`fem.model.Model` unchanged (it is the builder registered for ``beam``). Side
view (y out of the page)::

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
  theta_ref = theta_node (a transformation in T, see
  :func:`fem.constraints.rigid_link_reduction`). It carries the mass and the optional
  inertia. ``pinball_radius``, ``coupling`` and ``surface`` have no meaning on a line
  model and are ignored: the hex model's distributing coupling reads the least-squares
  rotation of the strip under the pinball, which for a beam is the slope at x_m (to O(R^2 w''')).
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

from typing import NamedTuple

import numpy as np
import scipy.sparse as sp

from fem.builders.registry import Division, MeshExtent, register, size_key
from fem.constraints import Reduction, rigid_link_reduction
from fem.elements.beam import DOFS_PER_NODE as DOFS
from fem.elements.beam import BeamSection, assemble_beam, rectangle_section
from fem.errors import CaseError, ModelError
from fem.mesh import Mesh
from fem.mesh.grid import division_count, edges
from fem.model import AXES, Model, point_mass_model, reference_masses

STRIP_ORIENTATION = (0.0, 1.0, 0.0)


def _refuse_mesh_file(case) -> None:
    if case.mesh.file is not None:
        raise CaseError(
            "mesh.file",
            "a beam model builds its own line mesh from the geometry; remove mesh.file or "
            "use a solid element (hex20, hex8i, hex8).",
        )


def beam_mesh(case) -> Mesh:
    """The line mesh of the strip (and base column) described by ``case``.

    Node sets: ``fixed`` (clamped node), ``root`` (strip node at x = 0), ``tip`` and
    ``tip_centre`` (the tip node), ``mass`` (the strip node at the point mass's x),
    ``strip_all``, and with a base ``base_top``. Cell sets ``strip`` and ``base``.
    """
    _refuse_mesh_file(case)
    spec = case.mesh
    strip = case.geometry.cantilever
    hx = spec.size_x if spec.size_x is not None else spec.size
    fixed_x = () if case.point_mass is None else (case.point_mass.position[0],)
    x = edges(0.0, strip.length, hx, fixed=fixed_x)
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
    base = case.geometry.base
    if base is None:
        node_sets["fixed"] = np.array([0])
    else:
        hb = spec.base_size if spec.base_size is not None else spec.size
        z = edges(strip.thickness / 2 - base.height, strip.thickness / 2, hb)
        column = np.column_stack([np.full_like(z, -base.length / 2), np.zeros_like(z), z])
        ids = n_strip + np.arange(z.size)
        points.append(column)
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


class BeamProperties(NamedTuple):
    """Per-element orientation vectors, E, G, density and sections of a beam mesh (the
    arguments of :func:`fem.elements.beam.assemble_beam` after the points and cells)."""

    orientation: np.ndarray
    youngs_modulus: np.ndarray
    shear_modulus: np.ndarray
    density: np.ndarray
    sections: list[BeamSection]


def beam_properties(case, mesh: Mesh) -> BeamProperties:
    """The strip's W x t section and material on the strip cells, the base column's
    Lb x Wb section and the base material on the ``base`` cells."""
    strip = case.geometry.cantilever
    n_cells = mesh.n_cells
    base_cells = mesh.cell_sets.get("base", np.zeros(0, np.int64))
    material, base_material = case.material, case.base_material
    is_base = np.zeros(n_cells, bool)
    is_base[base_cells] = True
    E = np.where(is_base, base_material.youngs_modulus, material.youngs_modulus)
    nu = np.where(is_base, base_material.poisson_ratio, material.poisson_ratio)
    rho = np.where(is_base, base_material.density, material.density)
    sections = [rectangle_section(strip.width, strip.thickness, material.poisson_ratio)] * n_cells
    base = case.geometry.base
    if base is not None and base_cells.size:
        # local y' = y, z' = -x
        base_section = rectangle_section(base.width, base.length, base_material.poisson_ratio)
        for c in base_cells:
            sections[c] = base_section
    orientation = np.tile(STRIP_ORIENTATION, (n_cells, 1))
    return BeamProperties(orientation, E, E / (2.0 * (1.0 + nu)), rho, sections)


def _selector(dof: int, n_full: int, T: sp.csr_matrix) -> sp.csr_matrix:
    return (sp.csr_matrix(([1.0], ([0], [dof])), shape=(1, n_full)) @ T).tocsr()


@register("beam")
class BeamBuilder:
    """3D Timoshenko beams: 6 DOFs per node (see the module docstring)."""

    def estimate_mesh(self, case) -> MeshExtent | None:
        """The line mesh's size as :func:`beam_mesh` divides it, in floating point."""
        _refuse_mesh_file(case)
        spec, strip, base = case.mesh, case.geometry.cantilever, case.geometry.base
        size_x_key = size_key(spec, "size_x")
        fixed_x = () if case.point_mass is None else (case.point_mass.position[0],)
        hx = spec.size_x or spec.size
        n_strip = division_count(0.0, strip.length, hx, fixed_x)
        span = Division(n_strip, size_x_key, hx, "geometry.cantilever.length", strip.length)
        divisions = [span]
        cells = n_strip
        nodes = n_strip + 1
        if base is not None:
            size_z_key = size_key(spec, "base_size")
            hz = spec.base_size or spec.size
            n_base = division_count(strip.thickness / 2 - base.height, strip.thickness / 2, hz)
            divisions.append(Division(n_base, size_z_key, hz, "geometry.base.height", base.height))
            cells += n_base
            nodes += n_base + 1
        divisions.sort(key=lambda division: division.count, reverse=True)
        return MeshExtent(float(cells), float(nodes), tuple(divisions), (span,))

    def build_mesh(self, case) -> Mesh:
        return beam_mesh(case)

    def mesh_warnings(self, case, mesh: Mesh) -> list[str]:
        return []  # a line mesh has no cell shapes to judge

    def build_model(self, case, mesh: Mesh | None = None, lumped: bool = False) -> Model:
        """Assemble and constrain the beam model of the sensor ``case`` (see module doc)."""
        if lumped:
            raise ModelError(
                "a lumped mass matrix is not available for beam elements; use the consistent mass."
            )
        mesh = mesh if mesh is not None else beam_mesh(case)
        strip = case.geometry.cantilever
        n_nodes = mesh.n_nodes
        props = beam_properties(case, mesh)
        material, base_material = case.material, case.base_material
        part_masses = {"strip": float(material.density * props.sections[0].area * strip.length)}
        base = case.geometry.base
        if base is not None and "base" in mesh.cell_sets:
            part_masses["base"] = float(
                base_material.density * base.length * base.width * base.height
            )
        K, M = assemble_beam(mesh.points, mesh.cells, *props)

        links: list[tuple[int, int, np.ndarray]] = []
        root = int(mesh.node_sets["root"][0])
        if "base_top" in mesh.node_sets:
            top = int(mesh.node_sets["base_top"][0])
            links.append((root, top, mesh.points[root] - mesh.points[top]))
        point_mass = None
        if case.point_mass is not None:
            node = int(mesh.node_sets["mass"][0])
            point_mass = point_mass_model(case.point_mass, np.array([node]), "rigid_offset")
            links.append((n_nodes, node, point_mass.position - mesh.points[node]))
            part_masses["point_mass"] = point_mass.mass
        masses = reference_masses(point_mass)
        n_reference = 0 if point_mass is None else 1
        reduction: Reduction = rigid_link_reduction(
            n_nodes, mesh.node_sets["fixed"], links, n_reference
        )
        K_reduced, M_reduced = reduction.reduced_matrices(K, M, masses)
        influence, total_mass = reduction.rigid_translation_loads(M, masses)

        T, n_full = reduction.T, reduction.n_full
        tip = int(mesh.node_sets["tip_centre"][0])
        gyro = n_nodes if point_mass is not None else tip
        readouts = {}
        for name, d in AXES.items():
            readouts[f"tip_u{name}"] = _selector(DOFS * tip + d, n_full, T)
            readouts[f"gyro_u{name}"] = _selector(DOFS * gyro + d, n_full, T)
            readouts[f"gyro_r{name}"] = _selector(DOFS * gyro + 3 + d, n_full, T)
        return Model(
            mesh=mesh, element="beam", K=K_reduced, M=M_reduced, reduction=reduction,
            influence=influence, total_mass=total_mass, part_masses=part_masses,
            point_mass=point_mass, readouts=readouts,
        )  # fmt: skip
