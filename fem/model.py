"""The sensor model: mesh + materials + point mass + supports -> reduced K, M and readouts.

Everything downstream (static, modal, harmonic, sensor post-processing) works on the
``Model``: reduced matrices, the influence vectors of base excitation, and sparse
readout rows that turn a reduced displacement vector into the quantities the sensor
designer asks for (tip deflection, gyroscope rotation).

This module holds the product only; the builders that make it from a case live in
:mod:`fem.builders`, one per element family, registered under their element names.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from fem.constraints import Reduction
from fem.mesh import Mesh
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

    @property
    def n_dofs(self) -> int:
        return int(self.reduction.n_reduced)

    @property
    def dofs_per_node(self) -> int:
        """Full-vector DOFs per mesh node: 3 (solids) or 6 (beams)."""
        return self.reduction.dofs_per_node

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


def dof_selector(dofs: np.ndarray, weights: np.ndarray, n_full: int) -> sp.csr_matrix:
    """A (1, n_full) row reading sum_i weights_i u_full[dofs_i]."""
    return sp.csr_matrix((weights, (np.zeros(dofs.size, dtype=int), dofs)), shape=(1, n_full))


def point_mass_model(spec, coupled_nodes: np.ndarray, coupling: str) -> PointMassModel:
    """The model's point mass for the case's ``point_mass`` block."""
    inertia = np.zeros(3) if spec.inertia is None else np.asarray(spec.inertia, float)
    return PointMassModel(
        spec.mass, inertia, np.asarray(spec.position, float), coupled_nodes, coupling
    )


def reference_masses(point_mass: PointMassModel | None) -> np.ndarray:
    """The 6 masses (m, m, m, Ixx, Iyy, Izz) of the point mass's reference node, or none."""
    if point_mass is None:
        return np.zeros(0)
    return np.concatenate([np.full(3, point_mass.mass), point_mass.inertia])
