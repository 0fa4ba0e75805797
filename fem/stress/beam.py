"""Fibre stresses of the Timoshenko beam model (``mesh.element: beam``).

From each element's end section forces (:func:`fem.elements.beam.section_forces`:
the elastic, inertial and base-acceleration loads of the element in balance) the
normal stress of beam theory at the four corners of the W x t rectangle,

    sigma_x'x' = N / A + My z' / Iy - Mz y' / Iz,     y' = +-W/2, z' = +-t/2,

is the largest normal stress of the section (it is linear over the section). At the
corners the transverse shear (parabolic, zero on the faces) and the St Venant torsion
shear of a rectangle (zero at its corners) vanish, so the corner von Mises stress is
|sigma_x'x'|; shear stresses elsewhere in the section are not included. On the top face
(z' = +t/2) the mean of the two corners is N / A + My t / (2 Iy), the bending stress
M c / I of the strip (N is zero under a transverse load). The values at a node are the
mean of its elements' end values within one part (strip or base column).
"""

from __future__ import annotations

import numpy as np

from fem.builders.beam import beam_properties
from fem.elements.beam import element_dofs, element_matrices, local_frames, section_forces
from fem.mesh import Mesh
from fem.stress.points import StressPoints, average_by_key

#: the section corners (sign of y', sign of z'); the first two are on the top face
CORNERS = np.array([[-1.0, 1.0], [1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])


def beam_stress_points(
    case, mesh: Mesh, full: np.ndarray, omegas: np.ndarray, accel_dir: np.ndarray
) -> StressPoints:
    """Corner stresses of ``m`` fields: ``full`` (n_full, m) are full DOF vectors (6 per
    node) per unit base acceleration along ``accel_dir`` times a scale, ``omegas`` (m,)
    their angular frequencies (0: static). Points: (node, part, corner)."""
    props = beam_properties(case, mesh)
    frames = local_frames(mesh.points, mesh.cells, props.orientation)
    Ke, Me = element_matrices(mesh.points, mesh.cells, *props)
    ue = full[element_dofs(mesh.cells)]  # (n_el, 12, m)
    forces = np.empty((mesh.n_cells, 2, 6, full.shape[1]))
    for w in np.unique(omegas):  # one element balance per frequency
        cols = np.flatnonzero(omegas == w)
        forces[..., cols] = section_forces(frames, Ke, Me, ue[:, :, cols], float(w), accel_dir)
    area = np.array([s.area for s in props.sections])
    iy = np.array([s.iy for s in props.sections])
    iz = np.array([s.iz for s in props.sections])
    half_t = np.sqrt(3.0 * iy / area)  # the section's z' half-depth (I = A t^2 / 12)
    half_w = np.sqrt(3.0 * iz / area)
    y_fibre = CORNERS[None, :, 0] * half_w[:, None]  # (n_el, 4)
    z_fibre = CORNERS[None, :, 1] * half_t[:, None]
    n_, my, mz = forces[:, :, 0], forces[:, :, 4], forces[:, :, 5]  # (n_el, 2, m)
    sigma = (
        (n_ / area[:, None, None])[:, :, None]
        + my[:, :, None] * (z_fibre / iy[:, None])[:, None, :, None]
        - mz[:, :, None] * (y_fibre / iz[:, None])[:, None, :, None]
    )  # (n_el, 2 ends, 4 corners, m)
    ex = frames[:, 0]  # x' in global coordinates: sigma e_x' (x) e_x' in Voigt order
    direction = np.column_stack(
        [ex[:, 0] ** 2, ex[:, 1] ** 2, ex[:, 2] ** 2,
         ex[:, 1] * ex[:, 2], ex[:, 0] * ex[:, 2], ex[:, 0] * ex[:, 1]]
    )  # fmt: skip
    voigt = sigma[:, :, :, None, :] * direction[:, None, None, :, None]  # (n_el,2,4,6,m)
    offset = (
        y_fibre[:, :, None] * frames[:, None, 1] + z_fibre[:, :, None] * frames[:, None, 2]
    )  # (n_el, 4, 3)
    position = mesh.points[mesh.cells][:, :, None, :] + offset[:, None]  # (n_el, 2, 4, 3)
    part = np.zeros(mesh.n_cells, np.int64)
    part[mesh.cell_sets.get("base", np.zeros(0, np.int64))] = 1
    n = mesh.n_nodes
    keys = ((part[:, None] * n + mesh.cells)[:, :, None] * 4 + np.arange(4)).ravel()
    unique, values = average_by_key(
        keys, np.concatenate([voigt.reshape(keys.size, -1), position.reshape(keys.size, 3)], 1)
    )
    m = full.shape[1]
    node = (unique // 4) % n
    strip_top = (unique // (4 * n) == 0) & (unique % 4 < 2)
    return StressPoints(
        node=node,
        position=values[:, 6 * m :],
        voigt=values[:, : 6 * m].reshape(unique.size, 6, m),
        top=np.flatnonzero(strip_top),
    )
