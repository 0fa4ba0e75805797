"""beam: the two-node 3D Timoshenko beam (12 DOF), exact static stiffness, consistent mass.

Node diagram and local axes::

                 y' (in the plane of x' and the orientation vector v)
                 ^
                 |      v
                 |     /
        node 0   |    /                      node 1
           o=====+===/=========================o ----> x' (node 0 -> node 1)
                /
               /
              z' = x' cross v / |x' cross v|,    y' = z' cross x'

DOFs per node, in this order, in the global frame: ``ux, uy, uz, rx, ry, rz``
(translations, then rotations by the right-hand rule); element DOFs are node 0's six
followed by node 1's six. Global matrices are ``T^T k T`` with ``T = diag(Λ, Λ, Λ, Λ)``
and the rows of ``Λ`` the local unit vectors x', y', z' in global coordinates.

**Orientation**: the explicit vector ``v`` (one per element, any length) lies in the
local x'-y' plane (the NASTRAN CBAR / Abaqus-n1 style convention). For the sensor strip
along x with ``v = (0, 1, 0)``: y' = global y (across the width W), z' = global z
(through the thickness t). ``v`` parallel to the axis is an error.

Section (a W x t rectangle, W along y', t along z')::

    A  = W t
    Iy = W t^3 / 12          bending about y' (deflection w along z': the strip's weak axis)
    Iz = t W^3 / 12          bending about z' (deflection v along y')
    J  = W t^3 / 3 (1 - 0.63 r + 0.0525 r^5),  r = t / W <= 1     (St Venant torsion)
    k  = 10 (1 + nu) / (12 + 11 nu)                               (shear correction)

J is Roark's series for a solid rectangle (Young & Budynas, *Roark's Formulas for Stress
and Strain*, 7th ed., Table 10.7 case 4: K = a b^3 [16/3 - 3.36 (b/a)(1 - b^4/(12 a^4))]
with a = W/2, b = t/2), exact to < 0.5 % for every aspect ratio. k is Cowper's (1966)
value for a rectangle, J. Appl. Mech. 33, 335-340.

Local stiffness (Przemieniecki, *Theory of Matrix Structural Analysis*, 1968, sec. 5.6,
Eq. 5.116; also Cook et al., *Concepts and Applications of FEA*, 4th ed., sec. 2.6).
With ``Phi_y = 12 E Iz / (k G A L^2)`` and ``Phi_z = 12 E Iy / (k G A L^2)``:

* axial (u1, u2): ``EA/L [[1, -1], [-1, 1]]``; torsion (rx1, rx2): ``GJ/L [[1, -1], [-1, 1]]``;
* bending in x'-y' (v1, rz1, v2, rz2), with rz = dv/dx for Phi -> 0::

      E Iz / ((1 + Phi) L^3) [[ 12,  6L,           -12,  6L          ],
                              [ 6L,  (4 + Phi) L^2, -6L,  (2 - Phi) L^2],
                              [-12, -6L,            12, -6L          ],
                              [ 6L,  (2 - Phi) L^2, -6L,  (4 + Phi) L^2]]     (Phi = Phi_y)

* bending in x'-z' (w1, ry1, w2, ry2): the same with Iz -> Iy, Phi -> Phi_z and the signs
  of the translation-rotation terms flipped (ry = -dw/dx), i.e. ``S k S`` with
  ``S = diag(1, -1, 1, -1)``.

This is the exact stiffness of a uniform Timoshenko beam under end loads: a cantilever
of any number of elements gives the exact static tip deflection
``P L^3 / (3 EI) + P L / (k G A)``.

Local consistent mass (Przemieniecki 1968, sec. 11.6, Eqs. 11.41-11.42; Yokoyama 1990,
"Vibrations of a hanging Timoshenko beam under gravity", J. Sound Vib. 141, 245-258;
the same matrices follow from the exact "interdependent interpolation" shape functions
of Friedman & Kosmatka 1993, Comput. Struct. 47, 473-481, which tests/test_beam.py
integrates to check them). For bending in x'-y' (v1, rz1, v2, rz2), translational
inertia plus rotary inertia::

      rho A L / (1 + Phi)^2 [[m11, m12, m13, m14], [m12, m22, -m14, m24],
                             [m13, -m14, m11, -m12], [m14, m24, -m12, m22]]
      m11 = 13/35 + 7/10 Phi + 1/3 Phi^2        m12 = (11/210 + 11/120 Phi + 1/24 Phi^2) L
      m13 = 9/70 + 3/10 Phi + 1/6 Phi^2         m14 = -(13/420 + 3/40 Phi + 1/24 Phi^2) L
      m22 = (1/105 + 1/60 Phi + 1/120 Phi^2) L^2
      m24 = -(1/140 + 1/60 Phi + 1/120 Phi^2) L^2

    + rho Iz / ((1 + Phi)^2 L) [[r11, r12, -r11, r12], [r12, r22, -r12, r24],
                                [-r11, -r12, r11, -r12], [r12, r24, -r12, r22]]
      r11 = 6/5    r12 = (1/10 - 1/2 Phi) L    r22 = (2/15 + 1/6 Phi + 1/3 Phi^2) L^2
      r24 = (-1/30 - 1/6 Phi + 1/6 Phi^2) L^2

and in x'-z' the same with Iz -> Iy, Phi -> Phi_z and ``S m S``. Axial:
``rho A L / 6 [[2, 1], [1, 2]]``; torsion: ``rho (Iy + Iz) L / 6 [[2, 1], [1, 2]]``
(the polar moment of the section carries the torsional inertia).

Assembly: one numba kernel, parallel over elements, writes the 144 global-frame values
of K and M of every element into preallocated COO value arrays; the row/column indices
are built once with numpy and scipy sums the duplicates in the COO -> CSR conversion.
Beam meshes are small (tens to thousands of elements), so COO costs nothing here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from numba import njit, prange

from fem.elements import ELEMENTS
from fem.errors import MeshError

CELL_TYPE = ELEMENTS["beam"].cell_type  # the facts are declared in fem.elements
N_NODES = ELEMENTS["beam"].nodes_per_cell
DOFS_PER_NODE = ELEMENTS["beam"].dofs_per_node


@dataclass(frozen=True)
class BeamSection:
    """Cross-section constants (SI): area, second moments, torsion constant, shear factors."""

    area: float
    iy: float  # about local y' (deflection along z')
    iz: float  # about local z' (deflection along y')
    j: float  # St Venant torsion constant
    ky: float  # shear correction for shear along y'
    kz: float  # shear correction for shear along z'


def cowper_rectangle(poisson_ratio: float) -> float:
    """Cowper's shear correction factor of a solid rectangle, 10 (1 + nu) / (12 + 11 nu)."""
    nu = float(poisson_ratio)
    return 10.0 * (1.0 + nu) / (12.0 + 11.0 * nu)


def rectangle_torsion_constant(width: float, thickness: float) -> float:
    """St Venant torsion constant of a solid W x t rectangle (Roark Table 10.7 case 4).

    ``J = b t^3 / 3 (1 - 0.63 r + 0.0525 r^5)`` with b the longer side, t the shorter
    and r = t / b.
    """
    b, t = max(width, thickness), min(width, thickness)
    r = t / b
    return b * t**3 / 3.0 * (1.0 - 0.63 * r + 0.0525 * r**5)


def rectangle_section(width: float, thickness: float, poisson_ratio: float) -> BeamSection:
    """Section constants of a W x t rectangle (W along local y', t along local z')."""
    k = cowper_rectangle(poisson_ratio)
    return BeamSection(
        area=width * thickness,
        iy=width * thickness**3 / 12.0,
        iz=thickness * width**3 / 12.0,
        j=rectangle_torsion_constant(width, thickness),
        ky=k,
        kz=k,
    )


def local_frames(points: np.ndarray, cells: np.ndarray, orientation: np.ndarray) -> np.ndarray:
    """Rotation matrices Λ (n_el, 3, 3): rows are x', y', z' in global coordinates.

    ``orientation`` (n_el, 3) or (3,) is the vector v in the local x'-y' plane.
    Raises MeshError for zero-length elements or v parallel to an element's axis.
    """
    p = np.asarray(points, float)
    c = np.asarray(cells, np.int64)
    d = p[c[:, 1]] - p[c[:, 0]]
    length = np.linalg.norm(d, axis=1)
    bad = np.flatnonzero(~(length > 0.0))
    if bad.size:
        raise MeshError(f"beam element(s) {bad[:10].tolist()} have zero length; fix the mesh.")
    ex = d / length[:, None]
    v = np.broadcast_to(np.asarray(orientation, float), ex.shape)
    ez = np.cross(ex, v)
    nz = np.linalg.norm(ez, axis=1)
    vn = np.linalg.norm(v, axis=1)
    bad = np.flatnonzero(~(nz > 1e-8 * np.maximum(vn, np.finfo(float).tiny)))
    if bad.size:
        raise MeshError(
            f"the orientation vector of beam element(s) {bad[:10].tolist()} is zero or "
            "parallel to the element axis; give a vector v in the local x'-y' plane."
        )
    ez /= nz[:, None]
    ey = np.cross(ez, ex)
    return np.stack([ex, ey, ez], axis=1)


@njit(cache=True)
def local_matrices(
    length: float,
    E: float,
    G: float,
    rho: float,
    A: float,
    Iy: float,
    Iz: float,
    J: float,
    ky: float,
    kz: float,
    K: np.ndarray,
    M: np.ndarray,
) -> None:
    """Fill the 12 x 12 local stiffness ``K`` and consistent mass ``M`` (see module doc)."""
    L = length
    for i in range(12):
        for j in range(12):
            K[i, j] = 0.0
            M[i, j] = 0.0
    # axial (0, 6) and torsion (3, 9)
    ka = E * A / L
    kt = G * J / L
    K[0, 0] = ka
    K[6, 6] = ka
    K[0, 6] = -ka
    K[6, 0] = -ka
    K[3, 3] = kt
    K[9, 9] = kt
    K[3, 9] = -kt
    K[9, 3] = -kt
    ma = rho * A * L / 6.0
    mt = rho * (Iy + Iz) * L / 6.0
    M[0, 0] = 2.0 * ma
    M[6, 6] = 2.0 * ma
    M[0, 6] = ma
    M[6, 0] = ma
    M[3, 3] = 2.0 * mt
    M[9, 9] = 2.0 * mt
    M[3, 9] = mt
    M[9, 3] = mt
    kb = np.empty((4, 4))
    mb = np.empty((4, 4))
    for plane in range(2):
        if plane == 0:  # x'-y': v (1, 7), rz (5, 11); rz = +dv/dx
            inertia = Iz
            kshear = ky
            idx = (1, 5, 7, 11)
            sgn = (1.0, 1.0, 1.0, 1.0)
        else:  # x'-z': w (2, 8), ry (4, 10); ry = -dw/dx
            inertia = Iy
            kshear = kz
            idx = (2, 4, 8, 10)
            sgn = (1.0, -1.0, 1.0, -1.0)
        P = 12.0 * E * inertia / (kshear * G * A * L * L)
        c = E * inertia / ((1.0 + P) * L**3)
        kb[0, 0] = 12.0
        kb[0, 1] = 6.0 * L
        kb[0, 2] = -12.0
        kb[0, 3] = 6.0 * L
        kb[1, 1] = (4.0 + P) * L * L
        kb[1, 2] = -6.0 * L
        kb[1, 3] = (2.0 - P) * L * L
        kb[2, 2] = 12.0
        kb[2, 3] = -6.0 * L
        kb[3, 3] = (4.0 + P) * L * L
        q = 1.0 / (1.0 + P) ** 2
        cm = rho * A * L * q
        cr = rho * inertia / L * q
        m11 = 13.0 / 35.0 + 7.0 / 10.0 * P + P * P / 3.0
        m12 = (11.0 / 210.0 + 11.0 / 120.0 * P + P * P / 24.0) * L
        m13 = 9.0 / 70.0 + 3.0 / 10.0 * P + P * P / 6.0
        m14 = -(13.0 / 420.0 + 3.0 / 40.0 * P + P * P / 24.0) * L
        m22 = (1.0 / 105.0 + P / 60.0 + P * P / 120.0) * L * L
        m24 = -(1.0 / 140.0 + P / 60.0 + P * P / 120.0) * L * L
        r11 = 6.0 / 5.0
        r12 = (1.0 / 10.0 - P / 2.0) * L
        r22 = (2.0 / 15.0 + P / 6.0 + P * P / 3.0) * L * L
        r24 = (-1.0 / 30.0 - P / 6.0 + P * P / 6.0) * L * L
        mb[0, 0] = cm * m11 + cr * r11
        mb[0, 1] = cm * m12 + cr * r12
        mb[0, 2] = cm * m13 - cr * r11
        mb[0, 3] = cm * m14 + cr * r12
        mb[1, 1] = cm * m22 + cr * r22
        mb[1, 2] = -cm * m14 - cr * r12
        mb[1, 3] = cm * m24 + cr * r24
        mb[2, 2] = cm * m11 + cr * r11
        mb[2, 3] = -cm * m12 - cr * r12
        mb[3, 3] = cm * m22 + cr * r22
        for a in range(4):
            for b in range(a, 4):
                s = sgn[a] * sgn[b]
                K[idx[a], idx[b]] = c * kb[a, b] * s
                K[idx[b], idx[a]] = c * kb[a, b] * s
                M[idx[a], idx[b]] = mb[a, b] * s
                M[idx[b], idx[a]] = mb[a, b] * s


@njit(cache=True)
def _rotate(A: np.ndarray, lam: np.ndarray, out: np.ndarray) -> None:
    """out = T^T A T with T = diag(lam, lam, lam, lam) (12 x 12), blockwise."""
    tmp = np.empty((3, 3))
    for bi in range(4):
        for bj in range(4):
            # tmp = A_block(bi, bj) @ lam
            for i in range(3):
                for j in range(3):
                    s = 0.0
                    for k in range(3):
                        s += A[3 * bi + i, 3 * bj + k] * lam[k, j]
                    tmp[i, j] = s
            # out_block = lam^T @ tmp
            for i in range(3):
                for j in range(3):
                    s = 0.0
                    for k in range(3):
                        s += lam[k, i] * tmp[k, j]
                    out[3 * bi + i, 3 * bj + j] = s


@njit(parallel=True, cache=True)
def beam_values(
    points: np.ndarray,
    cells: np.ndarray,
    frames: np.ndarray,
    E: np.ndarray,
    G: np.ndarray,
    rho: np.ndarray,
    A: np.ndarray,
    Iy: np.ndarray,
    Iz: np.ndarray,
    J: np.ndarray,
    ky: np.ndarray,
    kz: np.ndarray,
    kvals: np.ndarray,
    mvals: np.ndarray,
) -> None:
    """Global-frame K and M values of every element into ``kvals``/``mvals`` (n_el * 144).

    Element e's values are rows-major 12 x 12 at ``[144 e, 144 (e + 1))``; all property
    arrays are per element.
    """
    n_el = cells.shape[0]
    for e in prange(n_el):
        a, b = cells[e, 0], cells[e, 1]
        dx = points[b, 0] - points[a, 0]
        dy = points[b, 1] - points[a, 1]
        dz = points[b, 2] - points[a, 2]
        L = np.sqrt(dx * dx + dy * dy + dz * dz)
        Kl = np.empty((12, 12))
        Ml = np.empty((12, 12))
        local_matrices(L, E[e], G[e], rho[e], A[e], Iy[e], Iz[e], J[e], ky[e], kz[e], Kl, Ml)
        Kg = np.empty((12, 12))
        Mg = np.empty((12, 12))
        _rotate(Kl, frames[e], Kg)
        _rotate(Ml, frames[e], Mg)
        base = 144 * e
        for i in range(12):
            for j in range(12):
                kvals[base + 12 * i + j] = Kg[i, j]
                mvals[base + 12 * i + j] = Mg[i, j]


def element_dofs(cells: np.ndarray) -> np.ndarray:
    """(n_el, 12) global DOF numbers (6 per node, node-major)."""
    c = np.asarray(cells, np.int64)
    return (DOFS_PER_NODE * c[:, :, None] + np.arange(DOFS_PER_NODE)).reshape(c.shape[0], 12)


def _per_element(value, n: int) -> np.ndarray:
    return np.ascontiguousarray(np.broadcast_to(np.asarray(value, float), (n,)))


def element_matrices(
    points: np.ndarray,
    cells: np.ndarray,
    orientation: np.ndarray,
    youngs_modulus,
    shear_modulus,
    density,
    sections: BeamSection | list[BeamSection],
) -> tuple[np.ndarray, np.ndarray]:
    """Global-frame element stiffness and mass matrices (n_el, 12, 12) of a beam mesh
    (arguments as :func:`assemble_beam`)."""
    points = np.ascontiguousarray(points, float)
    cells = np.ascontiguousarray(cells, np.int64)
    n_el = cells.shape[0]
    frames = np.ascontiguousarray(local_frames(points, cells, orientation))
    secs = [sections] * n_el if isinstance(sections, BeamSection) else list(sections)
    if len(secs) != n_el:
        raise MeshError(f"got {len(secs)} beam sections for {n_el} elements; give one each.")
    props = {
        name: np.ascontiguousarray([getattr(s, name) for s in secs], dtype=float)
        for name in ("area", "iy", "iz", "j", "ky", "kz")
    }
    kvals = np.empty(144 * n_el)
    mvals = np.empty(144 * n_el)
    beam_values(
        points, cells, frames, _per_element(youngs_modulus, n_el),
        _per_element(shear_modulus, n_el), _per_element(density, n_el),
        props["area"], props["iy"], props["iz"], props["j"], props["ky"], props["kz"],
        kvals, mvals,
    )  # fmt: skip
    return kvals.reshape(n_el, 12, 12), mvals.reshape(n_el, 12, 12)


def assemble_beam(
    points: np.ndarray,
    cells: np.ndarray,
    orientation: np.ndarray,
    youngs_modulus,
    shear_modulus,
    density,
    sections: BeamSection | list[BeamSection],
) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    """Global K and M (CSR, 6 DOFs a node, node-major) of a mesh of 2-node beams.

    Material values may be scalars or per-element arrays; ``sections`` one BeamSection
    or one per element; ``orientation`` (3,) or (n_el, 3) (see :func:`local_frames`).
    """
    Ke, Me = element_matrices(
        points, cells, orientation, youngs_modulus, shear_modulus, density, sections
    )
    dofs = element_dofs(cells)
    rows = np.repeat(dofs, 12, axis=1).ravel()
    cols = np.tile(dofs, (1, 12)).ravel()
    n = DOFS_PER_NODE * np.asarray(points).shape[0]
    K = sp.coo_matrix((Ke.ravel(), (rows, cols)), shape=(n, n)).tocsr()
    M = sp.coo_matrix((Me.ravel(), (rows, cols)), shape=(n, n)).tocsr()
    return K, M


def section_forces(
    frames: np.ndarray,
    Ke: np.ndarray,
    Me: np.ndarray,
    ue: np.ndarray,
    omega: float,
    accel_dir: np.ndarray,
) -> np.ndarray:
    """Section forces (n_el, 2, 6, m) at both ends of every element, in the local frame.

    ``ue`` (n_el, 12, m) are the element DOFs (global frame) of ``m`` fields per unit
    base acceleration along ``accel_dir`` (3,), harmonic at ``omega`` (0: static). The
    forces the nodes apply to an element balance its elastic, inertial and base-
    acceleration loads, f = (K_e - omega^2 M_e) u_e + M_e r; the section force at node
    0 is -f (its outward normal is -x'), at node 1 +f. Components per end: N, Vy, Vz,
    T, My, Mz (My = int sigma z' dA, so sigma_x'x' = N/A + My z'/Iy - Mz y'/Iz).
    """
    r = np.zeros(12)
    r[0:3] = r[6:9] = accel_dir
    f = np.einsum("eij,ejm->eim", Ke - omega**2 * Me, ue) + (Me @ r)[:, :, None]
    lam = frames  # rows x', y', z'
    f_local = np.stack(
        [np.einsum("eij,ejm->eim", lam, f[:, 3 * b : 3 * b + 3]) for b in range(4)], axis=1
    )  # (n_el, 4 blocks, 3, m)
    out = np.empty((f.shape[0], 2, 6, f.shape[2]), dtype=f.dtype)
    out[:, 0, :3], out[:, 0, 3:] = -f_local[:, 0], -f_local[:, 1]
    out[:, 1, :3], out[:, 1, 3:] = f_local[:, 2], f_local[:, 3]
    return out
