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

Command line (used by :func:`render_safely`)::

    python -m fem.render JOBS.json      # JOBS.json: a list of job dicts, see render_jobs
"""

from __future__ import annotations

import csv
import json
import os
import re
import subprocess
import sys
import tempfile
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


def _plot(
    grid,
    displacement: np.ndarray,
    colour: np.ndarray,
    colour_label: str,
    title: str,
    png: str | os.PathLike,
    scale: float | None,
    camera: str | None,
    note: Callable[[float, float], str],
) -> float:
    """Draw ``grid`` deformed by ``scale * displacement`` coloured by ``colour``; write
    ``png`` (atomically). ``note(scale, largest drawn displacement in m)`` is the line
    about the scale in the upper right corner. Returns the scale used."""
    import pyvista as pv

    pv.OFF_SCREEN = True
    camera = camera or "iso"
    if camera not in CAMERAS:
        raise ValueError(f"camera must be one of {', '.join(CAMERAS)}, got {camera!r}")
    size = float(np.linalg.norm(np.ptp(grid.points, axis=0))) or 1.0
    umax = float(np.linalg.norm(displacement, axis=1).max())
    if scale is None:
        scale = DEFORMATION_FRACTION * size / umax if umax > 0 else 1.0
    grid = grid.copy()
    grid.point_data["_u"] = displacement
    grid.point_data[colour_label] = colour
    if _is_volume(grid):
        undeformed = grid.extract_surface(nonlinear_subdivision=2)
        outline = undeformed.extract_feature_edges(
            feature_angle=30, boundary_edges=True, non_manifold_edges=False,
            manifold_edges=False,
        )  # fmt: skip
        deformed = grid.warp_by_vector("_u", factor=scale).extract_surface(nonlinear_subdivision=2)
    else:  # a line (beam) mesh: the undeformed lines and the deformed axis as a tube
        outline = grid.extract_geometry()
        deformed = (
            grid.warp_by_vector("_u", factor=scale).extract_geometry().tube(radius=0.004 * size)
        )

    plotter = pv.Plotter(off_screen=True, window_size=WINDOW)
    try:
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
        png = Path(png)
        tmp = png.with_name(f".{png.stem}.tmp.png")
        plotter.screenshot(str(tmp))
        tmp.replace(png)
    finally:
        plotter.close()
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
) -> float:
    """Render mode ``mode`` (1-based) of ``modes.vtu`` into ``png``; returns the scale.

    ``scale`` multiplies the stored (max-normalised) shape; by default the largest
    displacement is drawn as 12 % of the model size. The frequency in the title comes from
    ``frequency_hz`` or the ``modes.csv`` next to the VTU file. Renders in this process:
    use :func:`render_safely` where a missing OpenGL could crash it.
    """
    import pyvista as pv

    grid = pv.read(str(vtu_path))
    name = f"mode_{mode}"
    if name not in grid.point_data:
        have = sorted(int(k.split("_")[1]) for k in grid.point_data if re.fullmatch(r"mode_\d+", k))
        raise KeyError(f"no {name} in {vtu_path}; it has modes {have}")
    u = np.asarray(grid.point_data[name], dtype=float)
    f = frequency_hz if frequency_hz is not None else mode_frequencies(vtu_path).get(mode)
    title = f"Mode {mode}" + (f": {f:.2f} Hz" if f is not None else "")
    return _plot(
        grid, u, np.linalg.norm(u, axis=1), "displacement (normalised)", title, png, scale,
        camera, lambda s, drawn: f"largest displacement drawn as {drawn * 1e3:.3g} mm",
    )  # fmt: skip


def render_probe(
    vtu_path: str | os.PathLike,
    frequency_hz: float,
    png: str | os.PathLike,
    scale: float | None = None,
    camera: str | None = None,
) -> float:
    """Render the harmonic response at the probe frequency nearest ``frequency_hz``.

    The shape is the real displacement at the phase of its largest norm; the colour is the
    amplitude in mm per G of base acceleration. Returns the scale used.
    """
    import pyvista as pv

    grid = pv.read(str(vtu_path))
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
        lambda s, drawn: f"displacement per G magnified {s:.3g} times",
    )  # fmt: skip


def render_jobs(jobs: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Run render jobs in this process; one result dict per job (``ok``, ``error``).

    A job is ``{"kind": "mode", "vtu": PATH, "mode": N, "png": PATH, "scale": S|None,
    "camera": C|None, "frequency_hz": F|None}`` or ``{"kind": "probe", "vtu": PATH,
    "frequency_hz": F, "png": PATH, "scale": ..., "camera": ...}``.
    """
    results = []
    for job in jobs:
        try:
            if job["kind"] == "mode":
                s = render_mode(
                    job["vtu"], int(job["mode"]), job["png"], job.get("scale"),
                    job.get("camera"), job.get("frequency_hz"),
                )  # fmt: skip
            else:
                s = render_probe(
                    job["vtu"], float(job["frequency_hz"]), job["png"], job.get("scale"),
                    job.get("camera"),
                )  # fmt: skip
            results.append({"ok": True, "png": str(job["png"]), "scale": s})
        except Exception as exc:  # reported to the parent, one line per job
            results.append({"ok": False, "png": str(job.get("png")), "error": _line(exc)})
    return results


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
    warn = warn or (lambda s: None)
    fix = (
        "on a machine without a display install Mesa's EGL (apt-get install -y libegl1 "
        "libegl-mesa0 libgl1-mesa-dri), see docs/meshes-and-rendering.md"
    )
    jobs = [dict(j, vtu=str(j["vtu"]), png=str(j["png"])) for j in jobs]
    if not jobs:
        return []
    with tempfile.TemporaryDirectory(prefix="jerkfem-render-") as tmp:
        spec = Path(tmp) / "jobs.json"
        out = Path(tmp) / "results.json"
        spec.write_text(json.dumps({"jobs": jobs, "results": str(out)}), encoding="utf-8")
        try:
            proc = subprocess.run(
                _child_command(spec),
                env=headless_environment(),
                capture_output=True,
                text=True,
                timeout=timeout,
                check=False,
            )
        except subprocess.TimeoutExpired:
            warn(f"rendering timed out after {timeout:g} s; no PNG renderings ({fix}).")
            return None
        except OSError as exc:
            warn(f"cannot start the renderer ({_line(exc)}); no PNG renderings.")
            return None
        if proc.returncode != 0 or not out.is_file():
            why = _exit_reason(proc.returncode)
            last = _last_line(proc.stderr)
            warn(
                f"the renderer {why}{f' ({last})' if last else ''}; no PNG renderings "
                f"were made: {fix}."
            )
            return None
        results = json.loads(out.read_text(encoding="utf-8"))
    for r in results:
        if not r.get("ok"):
            warn(f"could not render {Path(r['png']).name}: {r.get('error')}.")
    return results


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


def _main(argv: Sequence[str]) -> int:
    spec = json.loads(Path(argv[0]).read_text(encoding="utf-8"))
    results = render_jobs(spec["jobs"])
    Path(spec["results"]).write_text(json.dumps(results), encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(_main(sys.argv[1:]))
