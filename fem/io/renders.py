"""The mode renderings of a run (``mode_1.png`` ...): which ones a case asks for, and the
renderer child process that makes them (:class:`fem.render.Renderer`).

``jerkfem run`` starts the renderer as soon as the case is read, so that the child's
``import pyvista`` and OpenGL set-up (a second or two) overlap the meshing and solving in
the parent, and hands it the jobs the moment the mode shapes exist (``analyse``'s
``on_modal``), so that it renders while the parent still solves the static and harmonic
problems and writes the tables and figures. The child reads a ``modes.vtu`` written into
its private directory and renders there; :meth:`ModeRenderings.collect` copies the PNGs
into the results directory. A case without renderings starts no child.
"""

from __future__ import annotations

import shutil
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from fem.io.html_report import THUMBNAIL_WIDTH
from fem.render import Renderer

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
    """A run's mode renderings: the renderer child, its jobs and the PNGs it made.

    ``start`` it early; ``submit`` once the modes exist (writes ``modes.vtu`` into the
    child's private directory, the file the results directory gets too: see
    ``modes_vtu``); ``collect`` the PNGs into the results directory; ``close`` (or leave
    the ``with`` block) in any case.
    """

    def __init__(self, case, echo: Echo | None = None):
        self.case = case
        self.echo = echo or (lambda s: None)
        self.renderer = Renderer(warn=lambda msg: self.echo(f"  warning: {msg}"))
        self.modes_vtu: Path | None = None
        self._pngs: list[Path] = []
        self._submitted = False
        #: PNG name -> its thumbnail for report.html, made by the renderer (see collect)
        self.thumbnails: dict[str, Path] = {}

    @classmethod
    def start(cls, case, echo: Echo | None = None) -> ModeRenderings | None:
        """Started renderings when the case asks for them, else ``None``."""
        if mode_count(case) == 0:
            return None
        renderings = cls(case, echo)
        renderings.renderer.start()
        return renderings

    def __enter__(self) -> ModeRenderings:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def submit(self, model, modal) -> None:
        """Write ``modes.vtu`` (all modes) privately and send the child its jobs (once;
        a failure here is a warning line and no renderings, never an error)."""
        from fem.io.files import write_vtu

        if self._submitted:
            return
        self._submitted = True
        vtu = self.renderer.scratch / "modes.vtu"
        try:
            write_vtu(vtu, model.mesh, mode_fields(model, modal))
        except Exception as exc:  # NaN shapes, say: modes.vtu itself will say so
            self.echo(f"  warning: cannot render the mode shapes ({exc}).")
            self.renderer.submit([])
            return
        self.modes_vtu = vtu
        scratch = self.renderer.scratch
        n = mode_count(self.case, modal.frequencies_hz.size)
        self._pngs = [scratch / f"mode_{i + 1}.png" for i in range(n)]
        self.renderer.submit(
            [
                {
                    "kind": "mode",
                    "vtu": self.modes_vtu,
                    "mode": i + 1,
                    "png": png,
                    "frequency_hz": float(modal.frequencies_hz[i]),
                    "thumbnail": {"png": str(_thumb(png)), "width": THUMBNAIL_WIDTH},
                }
                for i, png in enumerate(self._pngs)
            ]
        )

    def collect(self, d: Path) -> list[Path]:
        """Wait for the renderings and copy them into ``d``; the PNGs there (a renderer
        that crashed has said so in one warning line and made none). Their thumbnails
        for report.html stay in the private directory (``thumbnails``) until ``close``."""
        t0 = time.perf_counter()
        results = self.renderer.results()
        made = {Path(r["png"]): r for r in results or () if r.get("ok")}
        done = []
        for png in self._pngs:
            if png in made:
                _copy(png, Path(d) / png.name)
                done.append(Path(d) / png.name)
                if made[png].get("thumbnail"):
                    self.thumbnails[png.name] = Path(made[png]["thumbnail"])
        if self._pngs:
            child = self.renderer.times
            took = f"{child['render_s']:.2f} s in the renderer, " if "render_s" in child else ""
            self.echo(
                f"  render {len(done)} of {len(self._pngs)} mode shapes: {took}waited "
                f"{time.perf_counter() - t0:.2f} s"
            )
        return done

    def close(self) -> None:
        self.renderer.close()


def _thumb(png: Path) -> Path:
    return png.with_name(f"{png.stem}.thumb.png")


def _copy(src: Path, dst: Path) -> None:
    """Copy via a temporary name and a rename (never half a file under ``dst``)."""
    tmp = dst.with_name(f".{dst.name}.tmp")
    shutil.copyfile(src, tmp)
    tmp.replace(dst)


def copy_modes_vtu(renderings: ModeRenderings | None, dst: Path) -> bool:
    """Give ``dst`` the ``modes.vtu`` the renderings wrote, if any; False otherwise."""
    if renderings is None or renderings.modes_vtu is None or not renderings.modes_vtu.is_file():
        return False
    _copy(renderings.modes_vtu, dst)
    return True
