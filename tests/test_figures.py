"""The figure worker (fem/io/figures.py): it draws the same pixels as the main process
from only what the figures read, a run's timings.json names the overlapping stages, and a
worker that crashed, was gone before its job or timed out is one warning line and the
figures drawn by the main process; a case without figures starts no worker, and no
worker outlives its figures."""

from __future__ import annotations

import contextlib
import faulthandler
import json
import os
import pickle
import signal
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import SMALL_CASE

from fem.case import load_case
from fem.cli import main
from fem.io import figures as figures_module
from fem.io.figures import FigureDrawing, figure_inputs
from fem.io.render_pool import RenderPool, WarmWorker, _ready
from fem.pipeline import analyse

plot = pytest.importorskip("fem.plot")

BEAM = ["mesh.element=beam", "output.render=false"]


class Segfault:
    """Unpickled in the worker, it crashes it (a real SIGSEGV)."""

    def __reduce__(self):
        return (faulthandler._sigsegv, ())


class Stall:
    """Unpickled in the worker, it holds it up for a minute."""

    def __reduce__(self):
        return (time.sleep, (60.0,))


@pytest.fixture(scope="module")
def beam():
    return analyse(load_case("cases/l35.yaml", BEAM), progress=False)


@pytest.fixture(scope="module")
def drawn_here(beam, tmp_path_factory) -> Path:
    """The figures drawn by this process, as a run drew them before the figure worker."""
    d = tmp_path_factory.mktemp("here")
    assert plot.figures(d, beam) == list(plot.FIGURES)
    return d


def pixels(png: Path) -> np.ndarray:
    from PIL import Image

    with Image.open(png) as im:
        return np.asarray(im.convert("RGBA"))


def assert_same_figures(a: Path, b: Path) -> None:
    for name in plot.FIGURES:
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
        assert np.array_equal(pixels(a / name), pixels(b / name)), name


def _worker_processes(drawing: FigureDrawing) -> list:
    return list(drawing.worker._executor._processes.values())


def test_the_figure_worker_draws_the_same_pixels(beam, drawn_here, tmp_path) -> None:
    echoed: list[str] = []
    with FigureDrawing(echo=echoed.append) as drawing:
        drawing.submit(beam, tmp_path)
        processes = _worker_processes(drawing)
        assert drawing.collect() == list(plot.FIGURES)
    assert_same_figures(drawn_here, tmp_path)
    assert set(drawing.stages) == {"figures wait"}  # nothing drawn by this process
    assert drawing.times["draw_s"] > 0 and drawing.times["startup_s"] > 0
    assert drawing.times["cpu_s"] >= 0.5 * drawing.times["draw_s"]
    assert [m for m in echoed if "figure worker" in m and "waited" in m] and not [
        m for m in echoed if "warning" in m
    ]
    assert processes and not any(p.is_alive() for p in processes)  # ended with the figures


def test_the_worker_gets_only_what_the_figures_read(beam, tmp_path) -> None:
    """No probe fields, no Model; and nothing whose unpickling imports the solver stack
    (fem.pipeline, scipy: a second of the worker's time after the job arrives)."""
    import subprocess
    import sys

    inputs = figure_inputs(beam)
    assert not hasattr(inputs.harmonic, "probe_fields")
    np.testing.assert_array_equal(inputs.harmonic.freq_hz, beam.harmonic.freq_hz)
    assert inputs.harmonic.calibration is beam.harmonic.calibration
    np.testing.assert_array_equal(inputs.modal_hz, beam.modal.frequencies_hz)
    assert inputs.band_hz == (0.1, 40.0)
    assert inputs.gyro_range_deg_s == pytest.approx(250.0, rel=1e-12)
    assert inputs.frequency_axis == "log"
    sent = pickle.dumps(inputs)
    assert len(sent) < 200_000
    (tmp_path / "inputs.pkl").write_bytes(sent)
    code = (
        "import pickle, sys; pickle.loads(open(sys.argv[1], 'rb').read()); "
        "print(sorted(m for m in ('fem.pipeline', 'scipy', 'numba') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code, str(tmp_path / "inputs.pkl")],
                         capture_output=True, text=True, check=True).stdout  # fmt: skip
    assert out.strip() == "[]"


def _ended(proc, timeout_s: float = 60.0) -> bool:
    """Whether ``proc`` ends within ``timeout_s``. ``join`` alone can return with
    ``is_alive()`` still true: the pool's own thread reaps the same child, and until it
    has recorded the exit status, this thread's ``waitpid`` finds no child and reports
    it running (measured: 1 run in 4 on an idle machine)."""
    deadline = time.monotonic() + timeout_s
    proc.join(timeout=timeout_s)
    while proc.is_alive() and time.monotonic() < deadline:
        time.sleep(0.02)
    return not proc.is_alive()


def _crashing(monkeypatch, bomb) -> None:
    """The figure worker's job carries ``bomb`` (unpickled there before the call)."""
    submit = WarmWorker.submit

    def with_bomb(worker, fn, *args):
        if fn is figures_module.draw_in_worker:
            args = (*args, bomb)
        return submit(worker, fn, *args)

    monkeypatch.setattr(WarmWorker, "submit", with_bomb)


def test_a_crashing_figure_worker_is_one_warning_and_the_figures_drawn_here(
    beam, drawn_here, tmp_path, monkeypatch
) -> None:
    _crashing(monkeypatch, Segfault())
    echoed: list[str] = []
    with FigureDrawing(echo=echoed.append) as drawing:
        drawing.submit(beam, tmp_path)
        assert drawing.collect() == list(plot.FIGURES)
    warnings = [m for m in echoed if "warning" in m]
    assert len(warnings) == 1 and "the figure worker crashed" in warnings[0]
    assert_same_figures(drawn_here, tmp_path)
    assert {"figures wait", "import matplotlib", "write figures"} == set(drawing.stages)
    assert drawing.times == {}


def test_a_figure_worker_gone_before_its_job_is_one_warning(beam, drawn_here, tmp_path) -> None:
    echoed: list[str] = []
    with FigureDrawing(echo=echoed.append) as drawing:
        drawing.worker._executor.submit(_ready).result(timeout=120)
        (proc,) = _worker_processes(drawing)
        os.kill(proc.pid, signal.SIGKILL)
        proc.join(timeout=30)
        t0 = time.time()  # the pool notices the death
        while not drawing.worker._executor._broken and time.time() - t0 < 30:
            time.sleep(0.02)
        drawing.submit(beam, tmp_path)
        assert drawing.collect() == list(plot.FIGURES)
    assert len([m for m in echoed if "warning" in m]) == 1
    assert_same_figures(drawn_here, tmp_path)


def test_a_renderer_gone_before_its_jobs_is_one_warning_and_no_pngs(tmp_path) -> None:
    warned: list[str] = []
    with RenderPool(warn=warned.append) as pool:
        pool._executor.submit(_ready).result(timeout=120)
        (proc,) = pool._executor._processes.values()
        os.kill(proc.pid, signal.SIGKILL)
        proc.join(timeout=30)
        t0 = time.time()
        while not pool._executor._broken and time.time() - t0 < 30:
            time.sleep(0.02)
        job = {"kind": "mode", "png": str(tmp_path / "x.png")}
        assert pool.results(pool.render([job])) is None
    assert len(warned) == 1 and "the renderer crashed" in warned[0]
    assert not (tmp_path / "x.png").exists()


def test_a_stalled_figure_worker_is_ended_and_the_figures_drawn_here(
    beam, drawn_here, tmp_path, monkeypatch
) -> None:
    _crashing(monkeypatch, Stall())
    monkeypatch.setattr(FigureDrawing, "TIMEOUT_S", 1.0)
    echoed: list[str] = []
    with FigureDrawing(echo=echoed.append) as drawing:
        drawing.submit(beam, tmp_path)
        processes = _worker_processes(drawing)
        t0 = time.perf_counter()
        assert drawing.collect() == list(plot.FIGURES)
        assert time.perf_counter() - t0 < 30  # not the stall's minute
    warnings = [m for m in echoed if "warning" in m]
    assert len(warnings) == 1 and "no reply in 1 s" in warnings[0]
    assert not any(p.is_alive() for p in processes)
    assert_same_figures(drawn_here, tmp_path)


def _recording_workers(monkeypatch) -> list:
    """The worker processes started from now on (figure workers and renderers)."""
    started: list[WarmWorker] = []
    init = WarmWorker.__init__

    def recorded(self, *args, **kwargs) -> None:
        started.append(self)
        init(self, *args, **kwargs)

    monkeypatch.setattr(WarmWorker, "__init__", recorded)
    return started


def test_a_case_without_figures_starts_no_figure_worker(tmp_path, monkeypatch) -> None:
    started = _recording_workers(monkeypatch)
    for overrides in (["output.plots=false"], ["harmonic=null"]):
        case = load_case("cases/l35.yaml", [*BEAM, *overrides])
        assert FigureDrawing.start(case) is None
    case = tmp_path / "c.yaml"
    case.write_text(SMALL_CASE.replace("output: {plots: true}", "output: {plots: false}"))
    assert main(["run", str(case), "--out", str(tmp_path / "out")]) == 0
    assert started == []  # neither a figure worker nor a renderer
    record = json.loads((tmp_path / "out" / "timings.json").read_text())
    assert "figures_s" not in record and "figures wait" not in record["stages_s"]


def test_a_run_times_the_figure_worker_apart(tmp_path, monkeypatch, capsys) -> None:
    """timings.json: the parent's wait (``figures wait``) among its stages, the worker's
    own start-up, drawing and CPU under ``figures_s``; nothing drawn by the parent."""
    case = tmp_path / "c.yaml"
    case.write_text(SMALL_CASE.replace("output: {plots: true}", "output: {render: false}"))
    out = tmp_path / "out"
    assert main(["run", str(case), "--out", str(out)]) == 0
    assert "warning" not in capsys.readouterr().err
    record = json.loads((out / "timings.json").read_text())
    stages, worker = record["stages_s"], record["figures_s"]
    assert "figures wait" in stages and "write figures" not in stages
    assert "import matplotlib" not in stages
    assert set(worker) == {"startup_s", "draw_s", "cpu_s"} and worker["draw_s"] > 0
    for name in plot.FIGURES:
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
    html = (out / "report.html").read_text(encoding="utf-8")
    assert html.count("data:image/png;base64,") >= len(plot.FIGURES)


def test_write_outputs_without_a_worker_draws_the_figures_itself(
    beam, drawn_here, tmp_path, monkeypatch
) -> None:
    from fem.io.outputs import write_outputs

    started = _recording_workers(monkeypatch)
    write_outputs(beam, tmp_path, "0" * 64)
    assert started == []
    assert_same_figures(drawn_here, tmp_path)
    record = json.loads((tmp_path / "timings.json").read_text())
    assert {"import matplotlib", "write figures"} <= set(record["stages_s"])
    assert "figures wait" not in record["stages_s"] and "figures_s" not in record


# --------------------------------------------------------------------------- beside renderings


def test_figures_drawn_beside_the_renderings_are_the_same_pixels(beam, drawn_here, tmp_path):
    """In the renderer's worker (a thread of its own), the figures are the main process's
    pixels; the worker is the renderings' to end."""
    echoed: list[str] = []
    with RenderPool(warn=echoed.append) as pool:
        with FigureDrawing(echo=echoed.append, worker=pool) as drawing:
            drawing.submit(beam, tmp_path)
            assert drawing.collect() == list(plot.FIGURES)
        assert pool.results(pool.render([])) == []  # still up after the figures
        (proc,) = pool._executor._processes.values()
    assert _ended(proc)  # by the pool's close (SIGTERM)
    assert_same_figures(drawn_here, tmp_path)
    assert set(drawing.stages) == {"figures wait"}
    assert drawing.times["draw_s"] > 0 and drawing.times["startup_s"] > 0
    assert [m for m in echoed if "by the renderer" in m] and not [
        m for m in echoed if "warning" in m
    ]


def test_a_crashing_renderer_draws_the_figures_here_with_a_line_each(beam, drawn_here, tmp_path):
    echoed: list[str] = []
    with RenderPool(warn=lambda m: echoed.append(f"  warning: {m}")) as pool:
        with FigureDrawing(echo=echoed.append, worker=pool) as drawing:
            drawing.submit(beam, tmp_path)
            job = {"kind": "mode", "png": str(tmp_path / "x.png"), "crash": Segfault()}
            rendered = pool.render([job])
            assert drawing.collect() == list(plot.FIGURES)
        assert pool.results(rendered) is None
    warnings = [m for m in echoed if "warning" in m]
    assert len(warnings) == 2, warnings
    assert "the figures' worker (the renderer's) crashed" in warnings[0]
    assert "the renderer crashed" in warnings[1] and "libegl1" in warnings[1]
    assert_same_figures(drawn_here, tmp_path)
    assert {"figures wait", "import matplotlib", "write figures"} == set(drawing.stages)


def test_a_run_with_renderings_draws_its_figures_in_the_renderers_worker(
    tmp_path, monkeypatch, capsys
) -> None:
    started = _recording_workers(monkeypatch)
    case = tmp_path / "c.yaml"
    case.write_text(SMALL_CASE.replace("points: 61", "points: 11"))
    out = tmp_path / "out"
    assert main(["run", str(case), "--out", str(out)]) == 0
    assert "warning" not in capsys.readouterr().err
    assert len(started) == 1  # the renderer, drawing the figures too
    record = json.loads((out / "timings.json").read_text())
    assert record["figures_s"]["draw_s"] > 0 and record["renderer_s"]["render_s"] > 0
    assert "figures wait" in record["stages_s"] and "write figures" not in record["stages_s"]
    for name in [*plot.FIGURES, "mode_1.png"]:
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name


def test_a_staging_directory_is_removed_while_a_thread_still_writes_into_it(tmp_path) -> None:
    """The worker's clean-up after its parent's death (render_pool.remove_staging) while
    its render and figure threads still write files there."""
    import threading

    from fem.io.render_pool import remove_staging

    stage = tmp_path / ".jerkfem-staging-res-x"
    (stage / ".jerkfem-thumbnails").mkdir(parents=True)
    stop = threading.Event()

    def write() -> None:
        i = 0
        while not stop.is_set():
            with contextlib.suppress(OSError):  # the directory is gone
                (stage / ".jerkfem-thumbnails" / f"mode_{i % 40}.png").write_bytes(b"x" * 4096)
                (stage / f"figure_{i % 40}.png").write_bytes(b"x" * 4096)
            i += 1

    writer = threading.Thread(target=write)
    writer.start()
    try:
        time.sleep(0.05)  # files are being written
        remove_staging(str(stage))
        assert not stage.exists()
        time.sleep(0.05)
        assert not stage.exists()  # nothing recreates it
        assert list(tmp_path.iterdir()) == []  # nor the renamed one
    finally:
        stop.set()
        writer.join()
