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
    """``modes.vtu``'s point vectors: ``mode_1`` ... each scaled to a largest component 1."""
    shapes = model.node_displacements(modal.shapes)  # (n, 3, k)
    fields = {}
    for i in range(shapes.shape[2]):
        u = shapes[:, :, i]
        fields[f"mode_{i + 1}"] = u / max(np.abs(u).max(), 1e-300)
    return fields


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

    def submit(
        self, model, modal, directory: Path, scratch: Path, fields: dict[str, np.ndarray]
    ) -> None:
        """Send the worker its jobs: the first modes of ``fields`` (:func:`mode_fields`),
        into ``directory``, thumbnails into ``scratch``; returns at once."""
        n = mode_count(self.case, modal.frequencies_hz.size)
        mesh = model.mesh
        shared = {
            "points": mesh.points, "cell_type": mesh.cell_type, "cells": mesh.cells,
            "point_data": {f"mode_{i + 1}": fields[f"mode_{i + 1}"] for i in range(n)},
        }  # fmt: skip
        self._pngs = [Path(directory) / f"mode_{i + 1}.png" for i in range(n)]
        jobs = [
            {
                "kind": "mode",
                "mesh": shared,
                "mode": i + 1,
                "png": str(png),
                "frequency_hz": float(modal.frequencies_hz[i]),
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
