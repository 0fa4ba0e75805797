"""The mode renderings of a run (``mode_1.png`` ...): which ones a case asks for, and the
renderer worker that makes them (:class:`fem.io.render_pool.RenderPool`).

``jerkfem run`` starts the worker as soon as the case is read, so that its ``import
pyvista`` and OpenGL set-up (a second or two) overlap the meshing and solving in the
parent. Once ``analyse`` has returned, :func:`fem.io.outputs.write_outputs` submits the
jobs with the mesh and the mode arrays (pickled; no scratch file), writes the other files
while the worker renders straight into the results (staging) directory, then collects.
A case without renderings starts no worker.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from concurrent.futures import Future
from pathlib import Path

import numpy as np

from fem.io.html_report import THUMBNAIL_WIDTH
from fem.io.render_pool import RenderPool

Echo = Callable[[str], None]


def mode_count(case, modes: int | None = None) -> int:
    """How many mode shapes the case asks to render (0: none, and no renderer): the
    first ``output.render_modes`` of the ``modes`` computed (default: ``modal.modes``)."""
    out = case.output
    if not (out.plots and getattr(out, "render", True)):
        return 0
    available = case.modal.modes if modes is None else modes
    return max(min(int(getattr(out, "render_modes", 3)), int(available)), 0)


def mode_fields(model, modal) -> dict[str, np.ndarray]:
    """``modes.vtu``'s point vectors: ``mode_1`` ... each scaled to a largest component 1;
    for a beam model (6 DOFs per node) ``rotation_1`` ... too, the nodes' rotations (rad)
    on the same scale as their mode's translations."""
    k = model.dofs_per_node
    full = model.reduction.expand(modal.shapes)
    nodal = full[: k * model.mesh.n_nodes].reshape(model.mesh.n_nodes, k, -1)
    factors = 1.0 / np.maximum(np.abs(nodal[:, :3]).max(axis=(0, 1)), 1e-300)
    fields = {f"mode_{i + 1}": nodal[:, :3, i] * f for i, f in enumerate(factors)}
    if k == 6:
        fields.update({f"rotation_{i + 1}": nodal[:, 3:6, i] * f for i, f in enumerate(factors)})
    return fields


def mode_field_data(model, modal, case=None) -> dict[str, np.ndarray]:
    """``modes.vtu``'s field data: ``frequencies_hz``; with a point mass
    ``gyroscope_mass_kg``, ``gyroscope_position_m`` (3) and ``gyroscope_displacements``
    (modes x 3, each on the scale of its ``mode_N`` vector of :func:`mode_fields`), from
    which ``jerkfem render`` marks the gyroscope; for a beam model (with ``case``)
    ``beam_section_half_sizes_m`` (cells x 2, along local y', z') and ``beam_orientation``
    (3), from which it draws the swept sections (:func:`fem.render.swept_sections`)."""
    out = {"frequencies_hz": np.asarray(modal.frequencies_hz, float)}
    if case is not None and model.dofs_per_node == 6 and model.mesh.cell_type == "line":
        from fem.builders.beam import STRIP_ORIENTATION

        out["beam_section_half_sizes_m"] = beam_half_sections(case, model.mesh)
        out["beam_orientation"] = np.asarray(STRIP_ORIENTATION, float)
    pm = model.point_mass
    if pm is not None:
        shapes = model.node_displacements(modal.shapes)  # (n, 3, k)
        factor = 1.0 / np.maximum(np.abs(shapes).max(axis=(0, 1)), 1e-300)
        ref = np.array([model.read(f"gyro_u{a}", modal.shapes) for a in "xyz"]).reshape(3, -1)
        out["gyroscope_mass_kg"] = np.array([pm.mass])
        out["gyroscope_position_m"] = np.asarray(pm.position, float)
        out["gyroscope_displacements"] = (ref * factor).T
    return out


def marker_from_field_data(field_data) -> dict | None:
    """The gyroscope's marker (:func:`fem.render.render_mode`) from a modes.vtu's field
    data (:func:`mode_field_data`; None when it has none)."""
    if "gyroscope_position_m" not in field_data or "gyroscope_displacements" not in field_data:
        return None
    moved = np.asarray(field_data["gyroscope_displacements"], float).reshape(-1, 3)
    mass = np.asarray(field_data.get("gyroscope_mass_kg", []), float).ravel()
    return {
        "position": np.asarray(field_data["gyroscope_position_m"], float).ravel()[:3],
        "label": _gyroscope_label(float(mass[0]) if mass.size else None),
        "displacements": {f"mode_{i + 1}": u for i, u in enumerate(moved)},
    }


def _gyroscope_label(mass_kg: float | None) -> str:
    return "gyroscope" if mass_kg is None else f"gyroscope ({mass_kg * 1e3:.3g} g)"


def picture_mesh(case, model, modal, n: int) -> tuple[dict, dict | None]:
    """What the renderer draws for the first ``n`` modes: the mesh as arrays with the mode
    vectors (the arguments of :func:`fem.render.grid_from_arrays`) and the gyroscope's
    marker (:func:`fem.render.render_mode`; None without a point mass).

    A solid model is its mesh with :func:`mode_fields`. A beam model is drawn as the
    solid it stands for (:func:`fem.render.swept_sections`): the strip's W x t section and
    the base column's Lb x Wb section swept along their axes and moved by the nodes'
    translations and rotations, so the base block is drawn with the strip attached to it
    and a twist shows as a twist. Each mode is scaled to a largest displacement of 1, the
    marker's with the same factor."""
    full = model.reduction.expand(modal.shapes[:, :n])
    k = model.dofs_per_node
    nodal = full[: k * model.mesh.n_nodes].reshape(model.mesh.n_nodes, k, n)
    mesh = model.mesh
    names = [f"mode_{i + 1}" for i in range(n)]
    if k == 6 and mesh.cell_type == "line":
        points, cells, moved = _beam_solid(case, mesh, nodal, names)
        arrays = {"points": points, "cell_type": "hexahedron", "cells": cells}
    else:
        arrays = {"points": mesh.points, "cell_type": mesh.cell_type, "cells": mesh.cells}
        moved = {name: nodal[:, :3, i] for i, name in enumerate(names)}
    factors = {name: 1.0 / max(float(np.abs(u).max()), 1e-300) for name, u in moved.items()}
    arrays["point_data"] = {name: u * factors[name] for name, u in moved.items()}
    marker = None
    pm = model.point_mass
    if pm is not None:
        ref = np.array([model.read(f"gyro_u{a}", modal.shapes[:, :n]) for a in "xyz"])
        ref = ref.reshape(3, n)
        marker = {
            "position": np.asarray(pm.position, float),
            "label": _gyroscope_label(pm.mass),
            "displacements": {name: ref[:, i] * factors[name] for i, name in enumerate(names)},
        }
    return arrays, marker


def _beam_solid(case, mesh, nodal: np.ndarray, names: list[str]):
    """The beam model's swept solid: half sections (W/2, t/2) for the strip's cells and
    (Wb/2, Lb/2) for the base column's (its local y' = y, z' = -x), the builder's
    orientation vector for the frames."""
    from fem.builders.beam import STRIP_ORIENTATION
    from fem.render import swept_sections

    fields = {name: (nodal[:, :3, i], nodal[:, 3:6, i]) for i, name in enumerate(names)}
    half = beam_half_sections(case, mesh)
    return swept_sections(mesh.points, mesh.cells, STRIP_ORIENTATION, half, fields)


def beam_half_sections(case, mesh) -> np.ndarray:
    """(n_cells, 2) half sections of the beam model's cells along local y', z': the
    strip's (W/2, t/2), the base column's (Wb/2, Lb/2) (see :mod:`fem.builders.beam`)."""
    strip = case.geometry.cantilever
    half = np.tile([strip.width / 2, strip.thickness / 2], (mesh.n_cells, 1))
    base_cells = mesh.cell_sets.get("base", np.zeros(0, np.int64))
    if base_cells.size and case.geometry.base is not None:
        half[base_cells] = [case.geometry.base.width / 2, case.geometry.base.length / 2]
    return half


class ModeRenderings:
    """A run's mode renderings: the worker, its jobs and the PNGs it made.

    ``start`` it early; ``submit`` once the modes exist (the PNGs go into the results
    directory, their thumbnails for report.html into a scratch directory there);
    ``collect`` waits for them; ``close`` (or leave the ``with`` block) in any case.
    """

    def __init__(self, case, echo: Echo | None = None, cleanup: Path | None = None):
        self.case = case
        self.echo = echo or (lambda s: None)
        self.pool = RenderPool(warn=lambda msg: self.echo(f"  warning: {msg}"), cleanup=cleanup)
        self._pngs: list[Path] = []
        self._future: Future | None = None
        #: PNG name -> its thumbnail for report.html, made by the worker (see collect)
        self.thumbnails: dict[str, Path] = {}

    @classmethod
    def start(
        cls, case, echo: Echo | None = None, cleanup: Path | None = None
    ) -> ModeRenderings | None:
        """Started renderings when the case asks for them, else ``None``. ``cleanup``:
        the staging directory the worker removes should the parent be killed."""
        if mode_count(case) == 0:
            return None
        return cls(case, echo, cleanup)

    def __enter__(self) -> ModeRenderings:
        return self

    def __exit__(self, exc_type, *exc) -> None:
        self.pool.close(abort=exc_type is not None)

    def submit(self, model, modal, directory: Path, scratch: Path) -> None:
        """Send the worker its jobs: the first modes as :func:`picture_mesh` draws them,
        into ``directory``, thumbnails into ``scratch``; returns at once."""
        n = mode_count(self.case, modal.frequencies_hz.size)
        shared, marker = picture_mesh(self.case, model, modal, n)
        self._pngs = [Path(directory) / f"mode_{i + 1}.png" for i in range(n)]
        jobs = [
            {
                "kind": "mode",
                "mesh": shared,
                "mode": i + 1,
                "png": str(png),
                "frequency_hz": float(modal.frequencies_hz[i]),
                "marker": marker,
                "thumbnail": {"png": str(Path(scratch) / png.name), "width": THUMBNAIL_WIDTH},
            }
            for i, png in enumerate(self._pngs)
        ]
        self._future = self.pool.render(jobs)

    def collect(self) -> list[Path]:
        """Wait for the renderings; the PNGs made (a worker that crashed has said so in
        one warning line and made none). Then the worker ends."""
        if self._future is None:
            return []
        t0 = time.perf_counter()
        results = self.pool.results(self._future)
        made = {Path(r["png"]): r for r in results or () if r.get("ok")}
        done = []
        for png in self._pngs:
            if png in made:
                done.append(png)
                if made[png].get("thumbnail"):
                    self.thumbnails[png.name] = Path(made[png]["thumbnail"])
            else:
                png.unlink(missing_ok=True)  # half a picture of a crashed worker
        self.pool.close()
        times = self.pool.times
        took = f"{times['render_s']:.2f} s in the renderer, " if "render_s" in times else ""
        self.echo(
            f"  render {len(done)} of {len(self._pngs)} mode shapes: {took}waited "
            f"{time.perf_counter() - t0:.2f} s"
        )
        return done
