"""The figures of a harmonic run (fem/plot.py) carry what a paper's figures do: the
zoom panels of Figures 11 and 13, the band and f1 written on the Bode plots, the fit,
intercept and R^2 on the calibration figure, the gyroscope's range where angular rate is
plotted, a title naming the damping applied, and a linear frequency axis on request."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fem.case import load_case
from fem.constants import RAD_TO_DEG
from fem.pipeline import analyse

plot = pytest.importorskip("fem.plot")


@pytest.fixture(scope="module")
def beam():
    case = load_case("cases/l35.yaml", ["mesh.element=beam", "output.render=false"])
    return analyse(case, progress=False)


def _texts(fig) -> list[str]:
    return [t.get_text() for t in fig.findobj(lambda a: hasattr(a, "get_text"))]


def test_figures_writes_every_listed_png(beam, tmp_path: Path) -> None:
    names = plot.figures(tmp_path, beam)
    assert names == list(plot.FIGURES) and "electrical.png" in names
    for name in names:
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name


def test_levels_has_zoom_panels_and_the_gyroscope_range_line(beam, tmp_path: Path) -> None:
    h = beam.harmonic
    range_deg_s = beam.case.sensor.gyro_range * RAD_TO_DEG  # 250 deg/s
    fig = plot.levels(tmp_path / "levels.png", h, (0.1, 40.0), range_deg_s)
    full_tip, zoom_tip, full_omega, zoom_omega = fig.axes
    assert zoom_tip.get_xlim() == (0.0, 40.0) and zoom_omega.get_xlim() == (0.0, 40.0)
    assert full_tip.get_xscale() == "log" and full_tip.get_xlim()[1] == pytest.approx(300.0)
    # the zoom shows the data below 40 Hz only: its scale is the 2 G curve's there
    f = h.freq_hz
    peak_40 = (2 * np.pi * f * np.abs(h.theta_per_accel) * h.levels[-1] * RAD_TO_DEG)[f <= 40]
    assert zoom_omega.get_ylim()[1] == pytest.approx(1.08 * peak_40.max())
    lines = [ln for ln in full_omega.get_lines() if ln.get_label().startswith("gyroscope")]
    assert [tuple(ln.get_ydata()) for ln in lines] == [pytest.approx((range_deg_s,) * 2)]
    labels = full_omega.get_legend_handles_labels()[1]
    assert "gyroscope range 250 deg/s" in labels
    over = next(label for label in labels if label.startswith("over the range at 2 G"))
    lo, hi = (float(x) for x in over.split(": ")[1].removesuffix(" Hz").split("-"))
    assert lo < beam.modal.frequencies_hz[0] < hi  # around the resonance only
    # 250 deg/s is far above the zoom's 21 deg/s: said in words there, with the peak
    note = " ".join(t.get_text() for t in zoom_omega.texts)
    assert "above this view" in note and f"{peak_40.max():.3g} deg/s" in note


def test_frequency_axis_linear_gives_linear_full_panels(beam, tmp_path: Path) -> None:
    fig = plot.levels(tmp_path / "l.png", beam.harmonic, (0.1, 40.0), None, "linear")
    assert [a.get_xscale() for a in fig.axes] == ["linear"] * 4
    assert fig.axes[0].get_xlim()[0] == 0.0
    modal = beam.modal.frequencies_hz
    fig = plot.electrical(tmp_path / "e.png", beam.harmonic, (0.1, 40.0), modal, "linear")
    assert fig.axes[0].get_xscale() == "linear" and fig.axes[0].get_yscale() == "linear"
    case = load_case("cases/l35.yaml", ["output.frequency_axis=linear"])
    assert case.output.frequency_axis == "linear"


def test_electrical_figure_is_in_millivolts_with_zooms_and_the_band_mean(beam, tmp_path):
    h = beam.harmonic
    fig = plot.electrical(tmp_path / "e.png", h, (0.1, 40.0), beam.modal.frequencies_hz)
    assert len(fig.axes) == 4
    assert fig.axes[1].get_xlim() == (0.0, 120.0)  # three times the band's top
    assert "mV/G" in fig.axes[0].get_ylabel() and "mV/(G/s)" in fig.axes[2].get_ylabel()
    s = h.sensitivity
    assert np.max(fig.axes[2].get_lines()[0].get_ydata()) == pytest.approx(
        s.S_j_mV_per_G_s[s.freq_hz > 0].max()
    )
    mean_mV = h.band.mean * 5.0  # the MPU9250's 5 mV/(deg/s)
    assert any(f"band mean {mean_mV:.4g} mV/(G/s)" == t for t in _texts(fig))


def test_bode_labels_the_band_and_f1_and_names_the_damping(beam, tmp_path: Path) -> None:
    h, modal = beam.harmonic, beam.modal.frequencies_hz
    fig = plot.bode(tmp_path / "b.png", h, modal, (0.1, 40.0))
    texts = _texts(fig)
    assert texts.count(" band 0.1-40 Hz") == 2 and texts.count(f" f1 = {modal[0]:.4g} Hz") == 2
    title = fig.get_suptitle().replace("\n", " ")
    assert h.damping_note in title and "modal superposition with static residual" in title
    assert max(len(line) for line in fig.get_suptitle().splitlines()) <= plot.TITLE_WIDTH
    # the title is inside the figure, above the panels
    fig.canvas.draw()
    box = fig._suptitle.get_window_extent()
    width, height = fig.canvas.get_width_height()
    assert 0 < box.x0 and box.x1 < width and box.y1 < height
    assert box.y0 > max(a.get_window_extent().y1 for a in fig.axes)


def test_calibration_writes_the_fit_intercept_and_r_squared(beam, tmp_path: Path) -> None:
    c = beam.harmonic.calibration
    fig = plot.calibration(tmp_path / "c.png", c)
    text = "\n".join(t.get_text() for t in fig.axes[0].texts)
    assert f"R\u00b2 = {c.r_squared:.6f}" in text
    assert f"{c.slope_mV_per_G_s:.4g} mV/(G/s) x jerk" in text
    assert f"{abs(c.intercept_mV):.3g} mV" in text
    assert f"through the origin: {c.slope_through_origin_mV_per_G_s:.4g}" in text
    fit = next(ln for ln in fig.axes[0].get_lines() if ln.get_label() == "least-squares fit")
    x, y = fit.get_data()
    assert y == pytest.approx(c.slope_mV_per_G_s * x + c.intercept_mV)


def test_a_range_within_the_zoom_is_drawn_there(beam, tmp_path: Path) -> None:
    """A 20 deg/s gyroscope (the 2 G curve reaches 21 deg/s at 40 Hz): the range is a line
    in the zoom too, and the over-range span starts just below the band's top."""
    fig = plot.levels(tmp_path / "l.png", beam.harmonic, (0.1, 40.0), 20.0)
    zoom = fig.axes[3]
    flat = [ln for ln in zoom.get_lines() if tuple(ln.get_ydata()) == (20.0, 20.0)]
    assert len(flat) == 1 and zoom.get_ylim()[1] >= 20.0
    over = next(t for t in fig.axes[2].get_legend_handles_labels()[1] if t.startswith("over"))
    assert 30.0 < float(over.split(": ")[1].split("-")[0]) < 40.0
