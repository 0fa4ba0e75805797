"""The mode renderings of a run (``mode_1.png`` ...): which ones a case asks for, and the
renderer child process that makes them (:class:`fem.render.Renderer`).

``jerkfem run`` starts the renderer as soon as the case is read, so that the child's
``import pyvista`` and OpenGL set-up (a second or two) overlap the meshing and solving in
the parent; :func:`submit_modes` sends it the jobs once ``modes.vtu`` exists and
:func:`collect_modes` waits for the PNGs. A case without renderings starts no child.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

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


def start_renderer(case, echo: Echo | None = None) -> Renderer | None:
    """A started renderer when the case asks for renderings, else ``None``; its warnings
    go to ``echo`` as ``  warning: ...`` lines."""
    if mode_count(case) == 0:
        return None
    echo = echo or (lambda s: None)
    return Renderer(warn=lambda msg: echo(f"  warning: {msg}")).start()


def submit_modes(renderer: Renderer, an, d: Path) -> int:
    """Send the jobs for ``d/mode_1.png`` ...; returns how many. Renders from
    ``d/modes.vtu``, or from a private copy when the case writes no VTU files."""
    from fem.io.files import write_vtu

    n = mode_count(an.case, an.modal.frequencies_hz.size)
    if n == 0:
        renderer.submit([])
        return 0
    vtu = d / "modes.vtu"
    if not vtu.is_file():  # output.vtu is off: a copy that lives as long as the renderer
        vtu = renderer.scratch / "modes.vtu"
        shapes = an.model.node_displacements(an.modal.shapes[:, :n])
        fields = {
            f"mode_{i + 1}": shapes[:, :, i] / max(np.abs(shapes[:, :, i]).max(), 1e-300)
            for i in range(n)
        }
        write_vtu(vtu, an.model.mesh, fields)
    jobs = [
        {"kind": "mode", "vtu": vtu, "mode": i + 1, "png": d / f"mode_{i + 1}.png",
         "frequency_hz": float(an.modal.frequencies_hz[i])}
        for i in range(n)
    ]  # fmt: skip
    renderer.submit(jobs)
    return n


def collect_modes(renderer: Renderer, n: int, echo: Echo | None = None) -> list[Path]:
    """Wait for the renderings :func:`submit_modes` asked for; the PNGs made (a renderer
    that crashed has said so in one warning line and made none)."""
    echo = echo or (lambda s: None)
    t0 = time.perf_counter()
    results = renderer.results()
    done = [Path(r["png"]) for r in results or () if r.get("ok")]
    if n:
        child = renderer.times
        made = f"{child['render_s']:.2f} s in the renderer, " if "render_s" in child else ""
        echo(
            f"  render {len(done)} of {n} mode shapes: {made}waited "
            f"{time.perf_counter() - t0:.2f} s"
        )
    return done
