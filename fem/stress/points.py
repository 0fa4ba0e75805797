"""Where the stresses are known: the points of a stress field and their tensors."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp


@dataclass(frozen=True)
class StressPoints:
    """Stress tensors of ``m`` load fields at points of the model.

    A point is a mesh node of one material (solids: a node shared by cells of two
    materials appears once per material) or a corner of a beam section at a node.
    ``voigt`` (n_points, 6, m) is in Pa, global frame, Voigt order (xx, yy, zz, yz,
    xz, xy); ``top`` indexes the points on the strip's top face (z = +t/2), whose
    sigma_xx along x is the bending stress a designer reads.
    """

    node: np.ndarray  # (n_points,) the mesh node of each point
    position: np.ndarray  # (n_points, 3) m
    voigt: np.ndarray  # (n_points, 6, m) Pa
    top: np.ndarray  # indices into the points


def average_by_key(keys: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The distinct ``keys`` (sorted) and the mean of ``values`` (len(keys), ...) per key."""
    unique, inverse, counts = np.unique(keys, return_inverse=True, return_counts=True)
    n = keys.size
    mean = sp.csr_matrix((1.0 / counts[inverse], (inverse, np.arange(n))), shape=(unique.size, n))
    flat = values.reshape(n, -1)
    return unique, np.asarray(mean @ flat).reshape((unique.size,) + values.shape[1:])
