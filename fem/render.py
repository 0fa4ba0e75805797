"""Off-screen renderings of mode shapes and harmonic responses (pyvista / VTK).

Each picture is the deformed mesh coloured by the displacement magnitude, the undeformed
shape as a grey outline (its feature edges), and a title with the mode number and
frequency (or the probe frequency). The inputs are the files a run writes:
``modes.vtu`` (point vectors ``mode_1``, ``mode_2``, ...; ``modes.csv`` next to it gives
the frequencies) and ``harmonic.vtu`` (``u_per_G_<f>Hz_real``/``_imag``/...).

Headless use. VTK needs an OpenGL context even off screen. The PyPI ``vtk`` wheel (9.4
and later) picks one at run time: X11 (GLX) when there is a display, else EGL, else
OSMesa. On a machine without a display it therefore needs Mesa's EGL libraries (Debian:
``apt-get install -y libegl1 libegl-mesa0 libgl1-mesa-dri``) or OSMesa
(``libosmesa6``); with neither, VTK crashes the process with a segmentation fault rather
than raising. So :func:`render_safely` renders in a child process, which sets
``VTK_DEFAULT_OPENGL_WINDOW=vtkEGLRenderWindow`` when there is no ``DISPLAY`` (skipping the
failing X11 attempt and its warning), and turns any failure into ``False`` and one line
of warning: a run never dies because of graphics. See docs/meshes-and-rendering.md.

Command line::

    python -m fem.render JOBS.json      # JOBS.json: {"jobs": [...], "results": PATH}
    python -m fem.render -              # the serving child of Renderer (render_safely)
"""

from __future__ import annotations

import contextlib
import csv
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

CAMERAS = ("iso", "xy", "xz", "yz")
WINDOW = (1200, 800)
BACKGROUND = "white"
#: the largest displacement is drawn as this fraction of the model's bounding-box diagonal
DEFORMATION_FRACTION = 0.12
_PROBE_FIELD = re.compile(r"u_per_G_(.+)Hz_real$")

__all__ = [
    "CAMERAS",
    "headless_environment",
    "mode_frequencies",
    "probe_fields",
    "render_jobs",
    "render_mode",
    "render_probe",
    "render_safely",
]


# --------------------------------------------------------------------------- inputs


def mode_frequencies(vtu_path: str | os.PathLike) -> dict[int, float]:
    """Mode number -> frequency (Hz) from the ``modes.csv`` next to ``modes.vtu`` ({} if
    there is none)."""
    path = Path(vtu_path).with_name("modes.csv")
    if not path.is_file():
        return {}
    out = {}
    with path.open(newline="", encoding="utf-8") as fh:
        for row in csv.DictReader(fh):
            try:
                out[int(row["mode"])] = float(row["frequency_hz"])
            except (KeyError, ValueError):
                continue
    return out


def probe_fields(names: Sequence[str]) -> dict[float, str]:
    """Probe frequency (Hz) -> field tag (``u_per_G_<f>Hz``) among point-data names."""
    out = {}
    for name in names:
        m = _PROBE_FIELD.match(name)
        if m:
            try:
                out[float(m.group(1))] = name[: -len("_real")]
            except ValueError:
                continue
    return out


def _peak_phase(u: np.ndarray) -> np.ndarray:
    """The real displacement Re(U e^{i phi}) at the phase phi where its norm is largest."""
    a, b = u.real, u.imag
    aa, bb, ab = float((a * a).sum()), float((b * b).sum()), float((a * b).sum())
    phi = 0.5 * np.arctan2(-2.0 * ab, aa - bb)
    return a * np.cos(phi) - b * np.sin(phi)


# --------------------------------------------------------------------------- drawing


class _Canvas:
    """One off-screen plotter for many pictures: one OpenGL context and one set of
    compiled shaders instead of one each (about 0.3 s a picture with Mesa's llvmpipe)."""

    def __init__(self) -> None:
        import pyvista as pv

        pv.OFF_SCREEN = True
        self.plotter = pv.Plotter(off_screen=True, window_size=WINDOW)
        self.used = False
        self._outlines: dict[int, tuple[Any, Any]] = {}

    def fresh(self):
        """The plotter, emptied of the previous picture: no actors or scalar bars and a new
        camera (``zoom`` and parallel projection would otherwise carry over)."""
        import pyvista as pv

        if self.used:  # (not plotter.clear(): that removes the lights too)
            for title in list(self.plotter.scalar_bars.keys()):
                self.plotter.remove_scalar_bar(title, render=False)
            self.plotter.clear_actors()
            self.plotter.camera = pv.Camera(self.plotter.renderer)
            self.plotter.camera_set = False
        self.used = True
        return self.plotter

    def outline(self, grid):
        """The undeformed shape's feature edges (of a solid) or lines (of a beam mesh),
        kept for the next picture of the same grid."""
        key = id(grid)
        if key not in self._outlines:
            shape = type(grid)()
            shape.copy_structure(grid)
            if _is_volume(shape):
                edges = shape.extract_surface(nonlinear_subdivision=2).extract_feature_edges(
                    feature_angle=30, boundary_edges=True, non_manifold_edges=False,
                    manifold_edges=False,
                )  # fmt: skip
            else:
                edges = shape.extract_geometry()
            self._outlines = {key: (grid, edges)}  # the grid is kept: its id stays unique
        return self._outlines[key][1]

    def close(self) -> None:
        self.plotter.close()


def _plot(
    grid,
    displacement: np.ndarray,
    colour: np.ndarray,
    colour_label: str,
    title: str,
    png: str | os.PathLike | None,
    scale: float | None,
    camera: str | None,
    note: Callable[[float, float], str],
    canvas: _Canvas | None = None,
) -> float:
    """Draw ``grid`` deformed by ``scale * displacement`` coloured by ``colour``; write
    ``png`` (atomically; ``None``: none, a warm-up). ``note(scale, largest drawn displacement
    in m)`` is the line about the scale in the upper right corner. Returns the scale used.

    ``canvas`` is reused and left open; without one a plotter is made for this picture
    and closed."""
    camera = camera or "iso"
    if camera not in CAMERAS:
        raise ValueError(f"camera must be one of {', '.join(CAMERAS)}, got {camera!r}")
    size = float(np.linalg.norm(np.ptp(grid.points, axis=0))) or 1.0
    umax = float(np.linalg.norm(displacement, axis=1).max())
    if scale is None:
        scale = DEFORMATION_FRACTION * size / umax if umax > 0 else 1.0
    own = canvas is None
    canvas = _Canvas() if own else canvas
    try:
        outline = canvas.outline(grid)
        shape = type(grid)()
        shape.copy_structure(grid)  # points and cells only: the filters carry no other arrays
        shape.point_data["_u"] = displacement
        shape.point_data[colour_label] = colour
        if _is_volume(grid):
            deformed = shape.warp_by_vector("_u", factor=scale).extract_surface(
                nonlinear_subdivision=2
            )
        else:  # a line (beam) mesh: the deformed axis as a tube
            deformed = (
                shape.warp_by_vector("_u", factor=scale)
                .extract_geometry()
                .tube(radius=0.004 * size)
            )
        plotter = canvas.fresh()
        plotter.suppress_rendering = True  # one frame per picture, at the screenshot
        plotter.set_background(BACKGROUND)
        plotter.add_mesh(outline, color="#737373", line_width=1.5)
        plotter.add_mesh(
            deformed,
            scalars=colour_label,
            cmap="viridis",
            clim=(0.0, float(np.max(colour)) or 1.0),
            smooth_shading=True,
            show_scalar_bar=True,
            scalar_bar_args={
                "title": colour_label, "color": "black", "vertical": False,
                "position_x": 0.3, "position_y": 0.03, "width": 0.4, "height": 0.06,
                "title_font_size": 16, "label_font_size": 14, "fmt": "%.3g",
            },
        )  # fmt: skip
        plotter.add_text(title, position="upper_left", font_size=12, color="black")
        plotter.add_text(
            note(scale, scale * umax), position="upper_right", font_size=9, color="#4d4d4d"
        )
        if camera == "iso":  # from the -y side, x to the right, a little from above
            plotter.view_vector((0.55, -1.4, 0.85), viewup=(0.0, 0.0, 1.0))
        else:  # along an axis: a parallel projection, like a drawing
            getattr(plotter, f"view_{camera}")()
            plotter.enable_parallel_projection()
        plotter.reset_camera()
        plotter.camera.zoom(1.15)
        plotter.suppress_rendering = False
        plotter.render()
        if png is None:  # a warm-up: the picture stays in memory
            plotter.screenshot(None, return_img=True)
        else:
            png = Path(png)
            tmp = png.with_name(f".{png.stem}.tmp.png")
            plotter.screenshot(str(tmp))
            tmp.replace(png)
    finally:
        if own:
            canvas.close()
    return scale


def _is_volume(grid) -> bool:
    """True if the grid has 3D cells (solids), False for lines or surfaces only."""
    import pyvista as pv

    dims = {pv.CellType(int(t)).name for t in np.unique(grid.celltypes)}
    return any(n.endswith(("TETRA", "HEXAHEDRON", "WEDGE", "PYRAMID")) for n in dims)


def render_mode(
    vtu_path: str | os.PathLike,
    mode: int,
    png: str | os.PathLike,
    scale: float | None = None,
    camera: str | None = None,
    frequency_hz: float | None = None,
    *,
    canvas: _Canvas | None = None,
    grids: dict[str, Any] | None = None,
) -> float:
    """Render mode ``mode`` (1-based) of ``modes.vtu`` into ``png``; returns the scale.

    ``scale`` multiplies the stored (max-normalised) shape; by default the largest
    displacement is drawn as 12 % of the model size. The frequency in the title comes from
    ``frequency_hz`` or the ``modes.csv`` next to the VTU file. Renders in this process:
    use :func:`render_safely` where a missing OpenGL could crash it. ``canvas`` and
    ``grids`` (a cache of the meshes read, by path) let many calls share one plotter.
    """
    grid = _read(vtu_path, grids)
    name = f"mode_{mode}"
    if name not in grid.point_data:
        have = sorted(int(k.split("_")[1]) for k in grid.point_data if re.fullmatch(r"mode_\d+", k))
        raise KeyError(f"no {name} in {vtu_path}; it has modes {have}")
    u = np.asarray(grid.point_data[name], dtype=float)
    f = frequency_hz if frequency_hz is not None else mode_frequencies(vtu_path).get(mode)
    title = f"Mode {mode}" + (f": {f:.2f} Hz" if f is not None else "")
    return _plot(
        grid, u, np.linalg.norm(u, axis=1), "displacement (normalised)", title, png, scale,
        camera, lambda s, drawn: f"largest displacement drawn as {drawn * 1e3:.3g} mm", canvas,
    )  # fmt: skip


def render_probe(
    vtu_path: str | os.PathLike,
    frequency_hz: float,
    png: str | os.PathLike,
    scale: float | None = None,
    camera: str | None = None,
    *,
    canvas: _Canvas | None = None,
    grids: dict[str, Any] | None = None,
) -> float:
    """Render the harmonic response at the probe frequency nearest ``frequency_hz``.

    The shape is the real displacement at the phase of its largest norm; the colour is the
    amplitude in mm per G of base acceleration. Returns the scale used. ``canvas`` and
    ``grids`` as for :func:`render_mode`.
    """
    grid = _read(vtu_path, grids)
    fields = probe_fields(list(grid.point_data))
    if not fields:
        raise KeyError(f"{vtu_path} holds no probe fields (u_per_G_<f>Hz_real)")
    f = min(fields, key=lambda x: abs(x - frequency_hz))
    tag = fields[f]
    u = np.asarray(grid.point_data[f"{tag}_real"], float) + 1j * np.asarray(
        grid.point_data[f"{tag}_imag"], float
    )
    shape = _peak_phase(u)
    amplitude_mm = np.linalg.norm(np.abs(u), axis=1) * 1e3
    title = f"Harmonic response at {f:.4g} Hz (peak phase), per 1 G base acceleration"
    return _plot(
        grid, shape, amplitude_mm, "amplitude (mm per G)", title, png, scale, camera,
        lambda s, drawn: f"displacement per G magnified {s:.3g} times", canvas,
    )  # fmt: skip


def _read(vtu_path: str | os.PathLike, grids: dict[str, Any] | None):
    """The mesh of a VTU file, from ``grids`` when it was read before (or into it)."""
    import pyvista as pv

    key = str(vtu_path)
    if grids is None:
        return pv.read(key)
    if key not in grids:
        grids[key] = pv.read(key)
    return grids[key]


def render_jobs(
    jobs: Sequence[dict[str, Any]], canvas: _Canvas | None = None
) -> list[dict[str, Any]]:
    """Run render jobs in this process, all on one plotter (``canvas``, or one made for
    them); one result dict per job (``ok``, ``error``).

    A job is ``{"kind": "mode", "vtu": PATH, "mode": N, "png": PATH, "scale": S|None,
    "camera": C|None, "frequency_hz": F|None}`` or ``{"kind": "probe", "vtu": PATH,
    "frequency_hz": F, "png": PATH, "scale": ..., "camera": ...}``; either may ask for
    ``"thumbnail": {"png": PATH, "width": W}`` too (see :func:`thumbnail_png`).
    """
    results = []
    grids: dict[str, Any] = {}
    own = canvas is None and len(jobs) > 0
    try:
        for job in jobs:
            try:
                if canvas is None:
                    canvas = _Canvas()
                shared = {"canvas": canvas, "grids": grids}
                if job["kind"] == "mode":
                    s = render_mode(
                        job["vtu"], int(job["mode"]), job["png"], job.get("scale"),
                        job.get("camera"), job.get("frequency_hz"), **shared,
                    )  # fmt: skip
                else:
                    s = render_probe(
                        job["vtu"], float(job["frequency_hz"]), job["png"], job.get("scale"),
                        job.get("camera"), **shared,
                    )  # fmt: skip
                result = {"ok": True, "png": str(job["png"]), "scale": s}
                with contextlib.suppress(Exception):  # the parent makes it if need be
                    result["thumbnail"] = _thumbnail(job)
                results.append(result)
            except Exception as exc:  # reported to the parent, one line per job
                results.append({"ok": False, "png": str(job.get("png")), "error": _line(exc)})
    finally:
        if own and canvas is not None:
            canvas.close()
    return results


def thumbnail_png(raw: bytes, width: int) -> bytes:
    """A PNG (bytes) scaled down to ``width`` pixels wide (RGB, optimised), or ``raw``
    itself when it is that narrow already, or unreadable, or Pillow is missing."""
    import io

    try:
        from PIL import Image

        with Image.open(io.BytesIO(raw)) as im:
            if im.width <= width:
                return raw
            im = im.convert("RGB")
            im.thumbnail((width, width * im.height // im.width))
            buf = io.BytesIO()
            im.save(buf, format="PNG", optimize=True)
            return buf.getvalue()
    except Exception:  # no Pillow or an unreadable PNG: use it as it is
        return raw


def _thumbnail(job: dict[str, Any]) -> str | None:
    """Write the thumbnail a job asks for (``{"png": PATH, "width": W}``); its path."""
    spec = job.get("thumbnail")
    if not spec:
        return None
    out = Path(spec["png"])
    out.write_bytes(thumbnail_png(Path(job["png"]).read_bytes(), int(spec["width"])))
    return str(out)


def _line(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {' '.join(str(exc).split())}"[:300]


# --------------------------------------------------------------------------- safe wrapper


def headless_environment(env: dict[str, str] | None = None) -> dict[str, str]:
    """The environment for a rendering child process: without a ``DISPLAY`` (and unless
    the user chose a window class), ask VTK for EGL first."""
    env = dict(os.environ if env is None else env)
    if not env.get("DISPLAY") and not env.get("WAYLAND_DISPLAY"):
        env.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
    return env


_FIX = (
    "on a machine without a display install Mesa's EGL (apt-get install -y libegl1 "
    "libegl-mesa0 libgl1-mesa-dri), see docs/meshes-and-rendering.md"
)
#: environment of a serving renderer: the parent it dies with, and the parent's private
#: directory, which it removes when the parent dies first
_PARENT_ENV = "JERKFEM_RENDER_PARENT"
_SCRATCH_ENV = "JERKFEM_RENDER_SCRATCH"
#: the file in that directory that hands a serving renderer its jobs
_JOBS = "jobs.json"


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(path)


class Renderer:
    """A rendering child process started ahead of its jobs.

    :meth:`start` launches ``python -m fem.render -``: the child imports pyvista, opens its
    OpenGL context and draws one small warm-up picture (compiling the shaders) while the
    parent goes on, for instance meshing and solving; :meth:`submit` hands it the jobs (a
    ``jobs.json`` in the private directory ``scratch``, which the child polls for) and
    :meth:`results` waits for its ``results.json``. As with
    :func:`render_safely`, a child that crashes or hangs costs one warning line through
    ``warn`` and no PNGs, never an error. The child stays until :meth:`close` (also on
    leaving a ``with`` block, so on any exception or Ctrl-C) kills it; a parent killed
    outright takes the child with it (``PR_SET_PDEATHSIG`` on Linux, else within 0.2 s),
    which then removes the parent's private directory.
    ``times`` holds the child's own ``startup_s`` and ``render_s`` once it has finished.
    """

    def __init__(self, warn: Callable[[str], None] | None = None, timeout: float = 300.0):
        self.warn = warn or (lambda s: None)
        self.timeout = timeout
        self.times: dict[str, float] = {}
        self._proc: subprocess.Popen | None = None
        self._tmp: tempfile.TemporaryDirectory | None = None
        self._stderr = None
        self._jobs: list[dict[str, Any]] | None = None
        self._failed = False
        self._deadline = 0.0

    def __enter__(self) -> Renderer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def scratch(self) -> Path:
        """A private directory that lives until :meth:`close` (for files the jobs read)."""
        if self._tmp is None:
            self._tmp = tempfile.TemporaryDirectory(prefix="jerkfem-render-")
        return Path(self._tmp.name)

    def start(self) -> Renderer:
        """Launch the child (a failure to launch is a warning, at :meth:`results`)."""
        self._stderr = tempfile.TemporaryFile(dir=self.scratch)
        env = headless_environment()
        env[_PARENT_ENV] = str(os.getpid())
        env[_SCRATCH_ENV] = str(self.scratch)
        try:
            self._proc = subprocess.Popen(
                _child_command(Path("-")), stdin=subprocess.DEVNULL,
                stdout=subprocess.DEVNULL, stderr=self._stderr, env=env,
            )  # fmt: skip
        except OSError as exc:
            self._fail(f"cannot start the renderer ({_line(exc)}); no PNG renderings.")
        return self

    def submit(self, jobs: Sequence[dict[str, Any]]) -> None:
        """Send the jobs (see :func:`render_jobs`); returns at once."""
        if self._proc is None and not self._failed:
            self.start()
        self._jobs = [dict(j, vtu=str(j["vtu"]), png=str(j["png"])) for j in jobs]
        self._deadline = time.monotonic() + self.timeout
        if self._proc is None:
            return
        # a file, not a pipe: writing to the pipe of a crashed child would raise SIGPIPE,
        # which kills a host process that does not ignore it (gmsh resets it, say)
        message = {"jobs": self._jobs, "results": str(self._results_path())}
        _write_atomic(self.scratch / _JOBS, json.dumps(message))

    def results(self) -> list[dict[str, Any]] | None:
        """Wait for the submitted jobs; the per-job results, or ``None`` (with one warning
        line) when the child crashed, failed or timed out."""
        if self._jobs is None:
            self.submit([])
        if self._failed:
            return None
        if not self._jobs:
            return []
        proc, out = self._proc, self._results_path()
        while not out.is_file() and proc.poll() is None:  # the child stays once it is done
            if time.monotonic() > self._deadline:
                self.close()
                return self._fail(
                    f"rendering timed out after {self.timeout:g} s; no PNG renderings ({_FIX})."
                )
            time.sleep(0.01)
        if not out.is_file():
            why = _exit_reason(proc.returncode)
            last = _last_line(self._read_stderr())
            return self._fail(
                f"the renderer {why}{f' ({last})' if last else ''}; no PNG renderings "
                f"were made: {_FIX}."
            )
        reply = json.loads(out.read_text(encoding="utf-8"))
        self.times = dict(reply.get("times", {}))
        results = reply["results"]
        for r in results:
            if not r.get("ok"):
                self.warn(f"could not render {Path(r['png']).name}: {r.get('error')}.")
        return results

    def close(self) -> None:
        """Kill the child if it still runs, and remove its temporary files."""
        proc, self._proc = self._proc, None
        if proc is not None:
            if proc.poll() is None:
                proc.kill()
            proc.wait()
        if self._stderr is not None:
            self._stderr.close()
            self._stderr = None
        if self._tmp is not None:
            self._tmp.cleanup()
            self._tmp = None

    def _results_path(self) -> Path:
        return self.scratch / "results.json"

    def _read_stderr(self) -> str:
        if self._stderr is None:
            return ""
        self._stderr.seek(0)
        return self._stderr.read().decode("utf-8", "replace")

    def _fail(self, message: str) -> None:
        self._failed = True
        self.warn(message)
        return None


def render_safely(
    jobs: Sequence[dict[str, Any]],
    warn: Callable[[str], None] | None = None,
    timeout: float = 300.0,
) -> list[dict[str, Any]] | None:
    """Run :func:`render_jobs` in a child process that may crash without harming us.

    Returns the per-job results, or ``None`` when rendering is impossible (the child
    crashed, for instance with SIGSEGV for want of an OpenGL library, or timed out); in
    that case, and for each failed job, ``warn`` gets one line.
    """
    if not jobs:
        return []
    with Renderer(warn, timeout) as renderer:
        renderer.start()
        renderer.submit(jobs)
        return renderer.results()


def _child_command(spec: Path) -> list[str]:
    """The renderer's command line (a seam for tests that simulate a crash)."""
    return [sys.executable, "-m", "fem.render", str(spec)]


def _exit_reason(code: int) -> str:
    if code < 0:
        import signal

        try:
            name = signal.Signals(-code).name
        except ValueError:
            name = f"signal {-code}"
        return f"crashed ({name})"
    return f"failed (exit status {code})"


def _last_line(text: str) -> str:
    """The last informative stderr line (VTK warnings are wrapped in colour codes)."""
    clean = re.sub(r"\x1b\[[0-9;]*m", "", text or "")
    lines = [ln.strip() for ln in clean.splitlines() if ln.strip()]
    if not lines:
        return ""
    line = lines[-1]
    m = re.search(r"(WARN|ERR)\|\s*(.*)", line)
    return (m.group(2) if m else line)[:200]


def _follow_parent() -> int | None:
    """Make this serving child end when the parent that started it is gone: on Linux at
    once, by ``PR_SET_PDEATHSIG`` (SIGUSR1, which nothing else sends it: the child removes
    the parent's private directory and exits); elsewhere by polling its parent. The death
    signal comes when the parent's *thread* that started the child ends, which is why a
    :class:`Renderer` must be started by a thread that outlives it. Returns the parent's
    pid."""
    import signal

    def parent_died(signum, frame):
        signal.signal(signum, signal.SIG_IGN)  # once: the way out must not be cut short
        _remove_scratch()
        sys.exit(0)

    parent = os.environ.get(_PARENT_ENV)
    pid = int(parent) if parent else None
    signal.signal(signal.SIGUSR1, parent_died)
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGUSR1)  # 1: PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass
    if _orphaned(pid):  # it died before prctl took effect
        _remove_scratch()
        sys.exit(0)
    return pid


def _remove_scratch() -> None:
    """Remove the dead parent's private directory (nobody else will)."""
    scratch = os.environ.get(_SCRATCH_ENV)
    if scratch:
        shutil.rmtree(scratch, ignore_errors=True)


def _orphaned(parent: int | None) -> bool:
    return parent is not None and os.getppid() != parent


def _wait_for_jobs(parent: int | None) -> dict[str, Any] | None:
    """The parent's jobs message, once it is written (see :meth:`Renderer.submit`);
    ``None`` when the parent dies first."""
    path = Path(os.environ.get(_SCRATCH_ENV, ".")) / _JOBS
    while not path.is_file():
        if _orphaned(parent) or parent is None:
            return None
        time.sleep(0.01)
    return json.loads(path.read_text(encoding="utf-8"))


def _outlive(parent: int | None) -> None:
    """Wait until the parent kills this child (it has read the results and may still need
    the files in its private directory) or dies (then remove that directory)."""
    while parent is not None and not _orphaned(parent):
        time.sleep(0.2)  # the death signal, where there is one, ends this at once
    if parent is not None:
        _remove_scratch()


def _warm_up(canvas: _Canvas) -> None:
    """Draw one tiny picture like the real ones (into memory): the OpenGL context is made
    and the shaders are compiled while the parent still works on the model."""
    import pyvista as pv

    x, y, z = np.meshgrid([0.0, 1.0, 2.0], [0.0, 1.0], [0.0, 0.1], indexing="ij")
    points = np.column_stack([x.ravel(), y.ravel(), z.ravel()])  # node (i, j, k): 4i + 2j + k
    hexes = [[n, n + 4, n + 6, n + 2, n + 1, n + 5, n + 7, n + 3] for n in (0, 4)]
    grid = pv.UnstructuredGrid({pv.CellType.HEXAHEDRON: np.array(hexes)}, points)
    u = np.zeros((grid.n_points, 3))
    u[:, 2] = grid.points[:, 0]
    _plot(
        grid, u, np.abs(u[:, 2]), "warm-up", "warm-up", None, None, None, lambda s, d: "",
        canvas,
    )  # fmt: skip


def _cpu() -> float:
    """User plus system CPU seconds of this process so far."""
    t = os.times()
    return t.user + t.system


def _serve() -> int:
    """``python -m fem.render -``: warm up, then render the jobs the parent sends."""
    t0 = time.perf_counter()
    parent = _follow_parent()
    canvas = None
    try:
        try:
            canvas = _Canvas()
            _warm_up(canvas)
        except Exception:  # then each job reports the error it meets
            canvas = None
        startup = time.perf_counter() - t0
        spec = _wait_for_jobs(parent)
        if spec is None:  # the parent died first
            _remove_scratch()
            return 0
        if not spec["jobs"]:  # the parent needs no pictures after all
            return 0
        t1 = time.perf_counter()
        results = render_jobs(spec["jobs"], canvas)
        times = {"startup_s": startup, "render_s": time.perf_counter() - t1, "cpu_s": _cpu()}
        _write_atomic(Path(spec["results"]), json.dumps({"results": results, "times": times}))
        _outlive(parent)  # the parent waits for that file, then kills us; or we clean up
    except KeyboardInterrupt:  # Ctrl-C reaches the whole process group: the parent reports
        return 130
    finally:
        if _orphaned(parent):
            _remove_scratch()
        if canvas is not None:
            canvas.close()
    return 0


def _main(argv: Sequence[str]) -> int:
    if list(argv) == ["-"]:
        return _serve()
    spec = json.loads(Path(argv[0]).read_text(encoding="utf-8"))
    results = render_jobs(spec["jobs"])
    Path(spec["results"]).write_text(json.dumps(results), encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(_main(sys.argv[1:]))
