"""The cantilever sensor's generated mesh: the strip and its clamping base as one
conforming structured grid (see :func:`sensor_mesh`)."""

from __future__ import annotations

import dataclasses

import numpy as np

from fem.errors import MeshError
from fem.mesh.grid import edges, grid_mesh
from fem.mesh.types import Mesh

__all__ = ["sensor_mesh"]


def _cell_sets_from_mask(keep: np.ndarray, selected: np.ndarray) -> np.ndarray:
    """Indices (in the compacted cell numbering of ``keep``) of kept cells in ``selected``."""
    return np.flatnonzero(selected[keep]).astype(np.int64)


def _nodes_of(cells: np.ndarray) -> np.ndarray:
    return np.unique(cells.ravel()).astype(np.int64)


def sensor_mesh(
    length: float,
    width: float,
    thickness: float,
    base: tuple[float, float, float] | None,
    element: str,
    size: float,
    thickness_layers: int = 1,
    size_x: float | None = None,
    size_y: float | None = None,
    base_size: float | None = None,
) -> Mesh:
    """Mesh of the cantilever strip and its clamping base in the sensor frame.

    Side view (y out of the page) and top view, dimensions in the sensor frame::

                 z                       base               strip
                 ^            +--------------+-----------------------------+ z = +t/2
                 |            |              |                             | z = -t/2
                 +--> x       |              +-----------------------------+
                              |   base       |                             ^
                              |   H          |                             x = L
                              +--------------+ z = t/2 - H  (fixed)
                           x = -Lb          x = 0  (root)

                 y            +--------------+
                 ^            |              +-----------------------------+ y = +W/2
                 |            |   Wb         |           strip  W          |
                 +--> x       |              +-----------------------------+ y = -W/2
                              +--------------+

    The strip is x in [0, L], |y| <= W/2, z in [-t/2, t/2] with ``thickness_layers``
    elements through z. The base ``(Lb, Wb, H)`` (Wb >= W, H >= t) is x in [-Lb, 0],
    |y| <= Wb/2, z in [t/2 - H, t/2]. Both come from one tensor grid over the bounding
    box with breakpoints x = 0, y = 0, +-W/2, z = +-t/2 and a cell mask, so they share
    the nodes of the interface x = 0, |y| <= W/2, |z| <= t/2 (conforming).

    Sizes: ``size_x`` (default ``size``) along x in both parts, ``size_y`` (default
    ``size``) along y, ``base_size`` (default ``size``) for the z-division of the base
    below the strip. y = 0 is always a vertex plane, so ``tip_centre`` exists.

    Node sets (sorted unique int64): ``fixed`` (the base bottom face, or the strip root
    face x = 0 when ``base`` is None), ``strip_top`` (z = +t/2 on the strip, x >= 0),
    ``strip_bottom`` (z = -t/2 on the strip), ``strip_all``, ``root`` (x = 0 on the
    strip), ``tip`` (the face x = L), ``tip_edge`` (x = L, z = +t/2), ``tip_centre`` (one
    node: x = L, y = 0, z = +t/2). Cell sets: ``strip``, ``base`` (empty without base).
    All inputs and coordinates are in metres.
    """
    L, W, t = float(length), float(width), float(thickness)
    for name, v in (("length", L), ("width", W), ("thickness", t), ("size", size)):
        if not (np.isfinite(v) and v > 0.0):
            raise MeshError(f"Sensor mesh {name} must be a positive length, got {v}.")
    layers = int(thickness_layers)
    if layers != thickness_layers or layers < 1:
        raise MeshError(f"thickness_layers must be a positive integer, got {thickness_layers!r}.")
    hx = float(size if size_x is None else size_x)
    hy = float(size if size_y is None else size_y)
    hb = float(size if base_size is None else base_size)

    z_strip = np.linspace(-t / 2, t / 2, layers + 1)
    if base is None:
        x = edges(0.0, L, hx)
        y = edges(-W / 2, W / 2, hy, fixed=(0.0,))
        z = z_strip
    else:
        Lb, Wb, H = (float(v) for v in base)
        for name, v in (("length", Lb), ("width", Wb), ("height", H)):
            if not (np.isfinite(v) and v > 0.0):
                raise MeshError(f"Sensor mesh base {name} must be a positive length, got {v}.")
        scale = max(L + Lb, Wb, H)
        if Wb < W - 1e-9 * scale:
            raise MeshError(f"Base width {Wb} must be at least the strip width {W}.")
        if H < t - 1e-9 * scale:
            raise MeshError(f"Base height {H} must be at least the strip thickness {t}.")
        x = edges(-Lb, L, hx, fixed=(0.0,))
        y = edges(-Wb / 2, Wb / 2, hy, fixed=(-W / 2, 0.0, W / 2))
        if H - t > 1e-9 * scale:
            z = np.concatenate([edges(t / 2 - H, -t / 2, hb)[:-1], z_strip])
        else:
            z = z_strip

    tol = 1e-9 * max(x[-1] - x[0], y[-1] - y[0], z[-1] - z[0])
    xc = 0.5 * (x[:-1] + x[1:])
    yc = 0.5 * (y[:-1] + y[1:])
    zc = 0.5 * (z[:-1] + z[1:])
    X, Y, Z = np.meshgrid(xc, yc, zc, indexing="ij")
    in_strip = (X > 0.0) & (np.abs(Y) < W / 2) & (Z > -t / 2)
    in_base = X < 0.0
    keep = in_strip | in_base

    mesh = grid_mesh(x, y, z, element, keep)
    p = mesh.points
    strip_cells = _cell_sets_from_mask(keep, in_strip)
    base_cells = _cell_sets_from_mask(keep, in_base)

    strip_all = _nodes_of(mesh.cells[strip_cells])
    ps = p[strip_all]
    on_top = np.abs(ps[:, 2] - t / 2) <= tol
    on_bottom = np.abs(ps[:, 2] + t / 2) <= tol
    on_root = np.abs(ps[:, 0]) <= tol
    on_tip = np.abs(ps[:, 0] - L) <= tol
    on_centre = np.abs(ps[:, 1]) <= tol
    root = strip_all[on_root]
    if base is None:
        fixed = root
    else:
        fixed = np.flatnonzero(np.abs(p[:, 2] - (t / 2 - base[2])) <= tol).astype(np.int64)

    node_sets = {
        "fixed": fixed,
        "strip_top": strip_all[on_top],
        "strip_bottom": strip_all[on_bottom],
        "strip_all": strip_all,
        "tip": strip_all[on_tip],
        "tip_edge": strip_all[on_tip & on_top],
        "tip_centre": strip_all[on_tip & on_top & on_centre],
        "root": root,
    }
    cell_sets = {"strip": strip_cells, "base": base_cells}
    return dataclasses.replace(mesh, node_sets=node_sets, cell_sets=cell_sets)
