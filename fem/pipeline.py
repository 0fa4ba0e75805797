"""The analysis a case asks for, as plain data: case -> model -> modal -> static ->
harmonic -> sensor quantities. No files are written here (see ``fem.io.report``)."""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from tqdm import tqdm

from fem import closed_forms
from fem.closed_forms import ClosedForms
from fem.errors import ModelError
from fem.mesh.checks import mesh_warnings
from fem.model import AXES, Model, build_model
from fem.resources import check_factor_memory, check_mesh_size, rigid_body_modes
from fem.sensor import (
    G_ACCEL,
    BandStats,
    Calibration,
    Sensitivity,
    band_statistics,
    calibration_curve,
    sensitivities,
)
from fem.solve.harmonic import DampingModel, frequency_grid, full_transfer, modal_transfer
from fem.solve.linalg import choose_backend, factorize
from fem.solve.modal import ModalResult, factor_shifted, solve_modal
from fem.solve.static import solve_static, solve_static_shifted

DEG = 180.0 / np.pi


class Stages:
    """Prints one line per stage with its wall time (to stderr via ``echo``)."""

    def __init__(self, echo: Callable[[str], None] | None = None):
        self.echo = echo or (lambda s: None)
        self.times: dict[str, float] = {}

    def run(self, name: str, fn, *args, **kwargs):
        t0 = time.perf_counter()
        self.echo(f"  {name} ...")
        out = fn(*args, **kwargs)
        dt = time.perf_counter() - t0
        self.times[name] = self.times.get(name, 0.0) + dt
        self.echo(f"  {name}: {dt:.2f} s")
        return out


@dataclass(frozen=True)
class StaticResult:
    accel: float  # m/s^2 used (1 G)
    q: np.ndarray  # reduced displacement
    tip_deflection: float  # m, |u_z| at the tip centre
    gyro_rotation: float  # rad, |theta_axis| of the gyroscope


@dataclass(frozen=True)
class HarmonicResult:
    method: str
    damping: DampingModel
    damping_note: str
    freq_hz: np.ndarray
    levels: np.ndarray  # m/s^2
    tip_per_accel: np.ndarray  # complex (nf,), m per m/s^2
    theta_per_accel: np.ndarray  # complex (nf,), rad per m/s^2
    sensitivity: Sensitivity
    bode: Sensitivity  # on a log-spaced grid too (modal method), for Bode plots
    band: BandStats
    probes: list[dict]
    probe_fields: dict[float, np.ndarray]  # probe frequency -> complex node displacement per G
    calibration: Calibration


@dataclass(frozen=True)
class Analysis:
    case: object
    model: Model
    modal: ModalResult
    static: StaticResult
    harmonic: HarmonicResult | None
    closed_forms: ClosedForms
    timings: dict[str, float] = field(default_factory=dict)
    warnings: tuple[str, ...] = ()


def damping_model(spec) -> DampingModel:
    """DampingModel from the case's harmonic.damping."""
    if spec.kind == "ratio":
        r = spec.ratio
        return DampingModel("ratio", ratio=np.asarray(r, float) if isinstance(r, tuple) else r)
    if spec.kind == "structural":
        return DampingModel("structural", structural=spec.structural)
    if spec.fit_frequencies_hz is not None:
        return DampingModel.rayleigh_fit(spec.ratio, *spec.fit_frequencies_hz)
    return DampingModel("rayleigh", alpha=spec.alpha or 0.0, beta=spec.beta or 0.0)


def analyse(
    case,
    echo: Callable[[str], None] | None = None,
    progress=None,
    force: bool = False,
    warn: Callable[[str], None] | None = None,
    on_modal: Callable[[Model, ModalResult], None] | None = None,
) -> Analysis:
    """Run everything the case asks for and return the results as plain data.

    ``force`` skips the memory guard; ``warn`` receives each warning as it arises;
    ``progress`` (default: when ``echo`` is given) shows a bar for full harmonic solves.
    ``on_modal(model, modal)`` is called as soon as the modes are known (``jerkfem run``
    starts rendering them then).
    """
    progress = echo is not None if progress is None else bool(progress)
    st = Stages(echo)
    warnings: list[str] = []

    def _warn(msg: str) -> None:
        warnings.append(msg)
        if warn is not None:
            warn(msg)

    check_mesh_size(case, force)
    model = st.run("assemble model", build_model, case)
    if model.mesh.cell_type != "line":
        layers = None if case.mesh.file else case.mesh.thickness_layers
        for msg in mesh_warnings(model.mesh, model.element, layers):
            _warn(msg)
    shift_hz = case.modal.shift_hz
    shift = None if shift_hz is None else (2 * np.pi * shift_hz) ** 2
    kind = "spd" if shift is None else "real_symmetric"
    check_factor_memory(model.K, choose_backend(kind), force)
    lu_shift, sigma = st.run("factor K - sigma M", factor_shifted, model.K, model.M, shift)
    modal = st.run(
        "modal solve",
        solve_modal, model.K, model.M, case.modal.modes, model.influence, model.total_mass,
        sigma, "auto", 1e-12, lu_shift,
    )  # fmt: skip
    rigid = rigid_body_modes(modal.eigenvalues, model.K, model.M)
    if rigid.size:
        freqs = ", ".join(f"{f:.3g} Hz" for f in modal.frequencies_hz[rigid])
        raise ModelError(
            f"the model is not fully constrained: {rigid.size} rigid-body or mechanism "
            f"mode(s) ({freqs}); fix more of the structure (the 'fixed' set) or tie loose "
            "parts and point masses to it."
        )
    if on_modal is not None:
        on_modal(model, modal)
    direction = case.harmonic.direction if case.harmonic else "z"
    d = AXES[direction]
    load_unit = -model.influence[:, d]  # per unit base acceleration along d
    static_unit = None
    if sigma < 0:
        static_unit = st.run("static solve", solve_static_shifted, model.K, load_unit, lu_shift)
    if static_unit is None:
        static_unit = st.run("static solve", solve_static, model.K, load_unit)
    axis = case.sensor.axis
    gyro = f"gyro_r{axis}"
    tip = f"tip_u{direction}"
    tip_static = float(model.read(tip, static_unit)) if tip in model.readouts else np.nan
    static = StaticResult(
        G_ACCEL,
        static_unit * G_ACCEL,
        abs(tip_static) * G_ACCEL,
        abs(float(model.read(gyro, static_unit))) * G_ACCEL,
    )
    harmonic = None
    if case.harmonic is not None:
        harmonic = st.run(
            "harmonic sweep", _harmonic, case, model, modal, load_unit, static_unit, progress
        )
    refs = st.run("closed forms", closed_forms.evaluate, case)
    return Analysis(case, model, modal, static, harmonic, refs, st.times, tuple(warnings))


def _probe_frequencies(probes, modal: ModalResult) -> list[float]:
    out = []
    for p in probes:
        if isinstance(p, str):
            k = int(p.split("_")[1])
            out.append(float(modal.frequencies_hz[k - 1]))
        else:
            out.append(float(p))
    return out


def _harmonic(case, model: Model, modal: ModalResult, load, static_unit, progress):
    h = case.harmonic
    damping = damping_model(h.damping)
    ratios = damping.modal_ratios(modal.omega)
    in_range = (modal.frequencies_hz >= h.range_hz[0]) & (modal.frequencies_hz <= h.range_hz[1])
    freqs = frequency_grid(
        h.range_hz[0], h.range_hz[1], h.points, modal.frequencies_hz[in_range],
        ratios[in_range], h.cluster,
    )  # fmt: skip
    axis = case.sensor.axis
    names = [f"tip_u{h.direction}", f"gyro_r{axis}"]
    R = _stack([model.readouts[n] for n in names])
    probes_hz = _probe_frequencies(h.probes, modal)
    band = case.sensor.band_hz
    band_grid = np.geomspace(max(band[0], 1e-3), band[1], 400)
    cal_f = np.asarray(case.calibration.frequencies_hz, float)
    if h.method == "modal":
        note = damping.describe() + " (modal superposition with static residual)"

        def transfer(f, project=R):
            return modal_transfer(modal, load, static_unit, f, damping, project)

    else:
        eta = damping.full_eta()
        note = damping.describe() + (
            f" applied as structural loss factor eta = 2 zeta = {eta:g} (full solve)"
            if damping.kind == "ratio"
            else " (full complex solve)"
        )
        band_grid = freqs[(freqs >= band[0]) & (freqs <= band[1])]
        if band_grid.size < 2:
            band_grid = np.linspace(band[0], band[1], 5)
        # every frequency any output needs, each solved once (the costly part)
        wanted = np.unique(np.concatenate([freqs, band_grid, cal_f, probes_hz]))
        lu0 = factorize(model.K, symmetric=True, definite=True)
        with tqdm(total=wanted.size, desc="  full harmonic solves", unit="freq",
                  file=sys.stderr, disable=not progress, leave=False) as bar:  # fmt: skip
            solved = full_transfer(
                model.K, model.M, load, wanted, damping, None, progress=bar.update,
                static_factorization=lu0,
            )  # fmt: skip
        index = {float(f): i for i, f in enumerate(wanted)}

        def transfer(f, project=R):
            u = solved[[index[float(x)] for x in np.atleast_1d(f)]]
            return u if project is None else np.asarray((project @ u.T).T)

    resp = transfer(freqs)
    tip_pa, theta_pa = resp[:, 0], resp[:, 1]
    gyro_mV = case.sensor.gyro_sensitivity * (np.pi / 180.0) * 1e3  # V/(rad/s) -> mV/(deg/s)
    sens = sensitivities(freqs, theta_pa, gyro_mV)
    bode = sens
    if h.method == "modal":
        lo = max(min(band[0], 0.1), 1e-3)
        bode_f = np.union1d(freqs[freqs > 0], np.geomspace(lo, h.range_hz[1], 300))
        bode = sensitivities(bode_f, transfer(bode_f)[:, 1], gyro_mV)
    band_resp = transfer(band_grid)[:, 1]
    band_sens = sensitivities(band_grid, band_resp, gyro_mV)
    stats = band_statistics(band_grid, band_sens.S_j_deg_s_per_G_s, band)
    imax = int(np.argmax(band_sens.S_j_deg_s_per_G_s))
    cal_resp = transfer(cal_f)[:, 1]
    cal_sens = sensitivities(cal_f, cal_resp, gyro_mV)
    gyro_range_deg_s = case.sensor.gyro_range * 180.0 / np.pi
    cal = calibration_curve(
        cal_f, np.asarray(case.calibration.accelerations) / G_ACCEL, cal_sens.S_j_deg_s_per_G_s,
        gyro_mV, gyro_range_deg_s, float(band_sens.S_j_deg_s_per_G_s[imax]),
        float(band_grid[imax]),
    )  # fmt: skip
    probe_full = transfer(np.asarray(probes_hz), None)  # (np, n_red) complex per unit accel
    levels = np.asarray(h.accelerations, float)
    probe_rows = []
    probe_fields = {}
    for k, f in enumerate(probes_hz):
        q = probe_full[k]
        tip_amp = abs(complex(model.read(names[0], q)))
        th = complex(model.read(names[1], q))
        omega_amp = 2 * np.pi * f * abs(th) * DEG
        probe_fields[f] = model.node_displacements(q) * G_ACCEL
        for a in levels:
            probe_rows.append(
                {
                    "frequency_hz": f,
                    "probe": str(h.probes[k]),
                    "acceleration_g": a / G_ACCEL,
                    "tip_deflection_mm": tip_amp * a * 1e3,
                    "angular_velocity_deg_s": omega_amp * a,
                    "rotation_deg": abs(th) * a * DEG,
                }
            )
    return HarmonicResult(
        h.method, damping, note, freqs, levels, tip_pa, theta_pa, sens, bode, stats, probe_rows,
        probe_fields, cal,
    )  # fmt: skip


def _stack(rows):
    return sp.vstack(rows).tocsr()
