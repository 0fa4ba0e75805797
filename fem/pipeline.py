"""The analysis a case asks for, as typed data, in one direction: case -> mesh -> model
-> modal -> static -> harmonic -> sensor quantities -> :class:`Analysis`.

:func:`prepare` does everything that can be decided without solving (size and memory
guards, mesh, model, pinball, mesh warnings, the harmonic sweep's cost); ``jerkfem
check`` stops there, :func:`analyse` goes on to solve. No files are written here and
nothing calls back into the output layer (see :mod:`fem.io.outputs`).
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp
from tqdm import tqdm

from fem import closed_forms
from fem.builders import MeshExtent, build_model, builder_for
from fem.case import case_warnings, response_warnings
from fem.closed_forms import ClosedForms
from fem.constants import RAD_TO_DEG
from fem.errors import ModelError
from fem.model import AXES, Model
from fem.resources import (
    BAND_POINTS,
    SweepCost,
    TransientCost,
    check_factor_memory,
    check_mesh_size,
    check_sweep_cost,
    check_transient_cost,
    model_size_estimate,
    read_transient_record,
    rigid_body_modes,
)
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
from fem.solve.krylov import krylov_solve
from fem.solve.linalg import Factorization, choose_backend, factorize
from fem.solve.modal import ModalResult, factor_with_static, solve_modal
from fem.solve.static import solve_static, solve_static_shifted

if TYPE_CHECKING:
    from fem.case import Case
    from fem.stress import Stresses
    from fem.transient.analysis import TransientResult


Echo = Callable[[str], None]


class Stages:
    """Prints one line per stage with its wall time (to stderr via ``echo``)."""

    def __init__(self, echo: Echo | None = None):
        self.echo = echo or (lambda text: None)
        self.times: dict[str, float] = {}

    def run(self, name: str, fn, *args, **kwargs):
        t0 = time.perf_counter()
        self.echo(f"  {name} ...")
        out = fn(*args, **kwargs)
        seconds = time.perf_counter() - t0
        self.times[name] = self.times.get(name, 0.0) + seconds
        self.echo(f"  {name}: {seconds:.2f} s")
        return out


@dataclass(frozen=True)
class StaticResult:
    """The static load case (``static.acceleration``, along the excitation direction):
    its state ``q`` and, per 1 G (the sensitivities the summary, report and studies
    compare), the tip deflection and the gyroscope's rotation."""

    accel: float  # m/s^2, the case's static.acceleration
    q: np.ndarray  # reduced displacement at accel
    tip_deflection: float  # m per G, |u_z| at the tip centre
    gyro_rotation: float  # rad per G, |theta_axis| of the gyroscope


@dataclass(frozen=True, kw_only=True)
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
    probe_states: dict[float, np.ndarray] = field(default_factory=dict)  # -> complex q per G


@dataclass(frozen=True, kw_only=True)
class Prepared:
    """Everything decided before the first solve: the model and what it will cost."""

    case: Case
    model: Model
    mesh_extent: MeshExtent | None  # the generated mesh's estimate (None: a mesh file)
    shift: float | None  # the modal shift sigma, (rad/s)^2, or None for the default
    factor_backend: str
    factor_bytes: float  # estimated memory of the first factorization
    sweep: SweepCost | None  # the harmonic sweep's estimated cost (None: no sweep)
    transient: TransientCost | None = None  # the record, read, and its cost (None: none)
    warnings: tuple[str, ...] = ()
    timings: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True, kw_only=True)
class Analysis:
    """The results of a case, as the output layer and the reports read them."""

    case: Case
    model: Model
    modal: ModalResult
    static: StaticResult
    harmonic: HarmonicResult | None
    closed_forms: ClosedForms
    transient: TransientResult | None = None
    timings: dict[str, float] = field(default_factory=dict)
    warnings: tuple[str, ...] = ()
    stresses: Stresses | None = None


def static_result(case: Case, model: Model, static_unit: np.ndarray) -> StaticResult:
    """The static result from the displacement per unit base acceleration along the
    excitation direction: the state at the case's ``static.acceleration`` and the tip
    deflection and the gyroscope's rotation per 1 G."""
    direction = case.harmonic.direction if case.harmonic else "z"
    tip, gyro = f"tip_u{direction}", f"gyro_r{case.sensor.axis}"
    tip_static = float(model.read(tip, static_unit)) if tip in model.readouts else np.nan
    accel = case.static.acceleration
    return StaticResult(
        accel,
        static_unit * accel,
        abs(tip_static) * G_ACCEL,
        abs(float(model.read(gyro, static_unit))) * G_ACCEL,
    )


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


def prepare(
    case: Case, *, force: bool = False, warn: Echo | None = None, echo: Echo | None = None
) -> Prepared:
    """Everything decidable without solving, by the same code ``jerkfem check`` and
    :func:`analyse` run: the mesh-size guard, the mesh and the model (pinball selection
    included), the mesh warnings, the memory guard of the first factorization and the
    harmonic sweep's cost guard. ``force`` skips the memory and cost guards (not the
    absurd-size ones); ``warn`` receives each warning; ``echo`` the stage lines."""
    stages = Stages(echo)
    warnings: list[str] = []

    def _warn(message: str) -> None:
        warnings.append(message)
        if warn is not None:
            warn(message)

    for message in case_warnings(case):
        _warn(message)
    extent = check_mesh_size(case, force)
    record = read_transient_record(case)  # a bad record fails before any meshing
    # the sweep's cost, before meshing when it does not need the model's real size (a
    # generated mesh's size is estimated; modal superposition does not depend on it)
    sweep = None
    needs_model = extent is None and case.harmonic is not None and case.harmonic.method != "modal"
    if not needs_model:
        size = (0.0, 0.0) if extent is None else model_size_estimate(case, extent)
        sweep = check_sweep_cost(case, *size, force)
    model = stages.run("assemble model", build_model, case)
    if needs_model:
        sweep = check_sweep_cost(case, model.n_dofs, model.K.nnz, force)
    for message in builder_for(case.mesh.element).mesh_warnings(case, model.mesh):
        _warn(message)
    shift_hz = case.modal.shift_hz
    shift = None if shift_hz is None else (2 * np.pi * shift_hz) ** 2
    backend = choose_backend("spd" if shift is None else "real_symmetric")
    need = check_factor_memory(model.K, backend, force)
    transient = check_transient_cost(case, record, model.n_dofs, force)
    return Prepared(
        case=case, model=model, mesh_extent=extent, shift=shift, factor_backend=backend,
        factor_bytes=need, sweep=sweep, transient=transient, warnings=tuple(warnings),
        timings=stages.times,
    )  # fmt: skip


def analyse(
    case: Case,
    *,
    echo: Echo | None = None,
    warn: Echo | None = None,
    force: bool = False,
    progress: bool | None = None,
) -> Analysis:
    """Run everything the case asks for and return the results as typed data.

    ``force`` skips the memory and cost guards; ``warn`` receives each warning as it
    arises; ``progress`` (default: when ``echo`` is given) shows a bar for full harmonic
    solves.
    """
    progress = echo is not None if progress is None else bool(progress)
    prepared = prepare(case, force=force, warn=warn, echo=echo)
    stages = Stages(echo)
    stages.times.update(prepared.timings)
    model = prepared.model
    direction = case.harmonic.direction if case.harmonic else "z"
    load_unit = -model.influence[:, AXES[direction]]  # per unit base acceleration
    # K's own factor (sigma = 0) comes with the static solution: the solve that checks
    # the factor takes the load along
    lu_shift, sigma, static_unit = stages.run(
        "factor K - sigma M", factor_with_static, model.K, model.M, load_unit, prepared.shift
    )
    modal = stages.run(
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
    if static_unit is None and sigma == 0.0:  # K itself factored at a shift asked for
        static_unit = stages.run("static solve", solve_static, model.K, load_unit, "auto", lu_shift)
    elif static_unit is None and sigma < 0:
        static_unit = stages.run("static solve", solve_static_shifted, model.K, load_unit, lu_shift)
    if static_unit is None:
        static_unit = stages.run("static solve", solve_static, model.K, load_unit)
    static = static_result(case, model, static_unit)
    harmonic = None
    if case.harmonic is not None:
        if prepared.sweep is not None and echo is not None:
            echo(f"  harmonic sweep: {prepared.sweep.describe()}")
        harmonic = stages.run(
            "harmonic sweep", harmonic_sweep, case, model, modal, load_unit, static_unit,
            progress, factorization=(lu_shift, sigma),
        )  # fmt: skip
    from fem.stress import recover_stresses

    stresses = stages.run("stresses", recover_stresses, case, model, static, harmonic)
    transient = None
    if prepared.transient is not None:
        if echo is not None:
            echo(f"  transient: {prepared.transient.describe()}")
        from fem.transient.analysis import case_transient  # scipy.signal: 0.5 s to import

        transient = stages.run(
            "transient", case_transient, case, model, modal, harmonic, static_unit,
            prepared.transient.record, None, force,
        )  # fmt: skip
    forms = stages.run("closed forms", closed_forms.evaluate, case)
    response = response_warnings(case, float(modal.frequencies_hz[0]), static.gyro_rotation)
    for message in response:
        if warn is not None:
            warn(message)
    return Analysis(
        case=case, model=model, modal=modal, static=static, harmonic=harmonic,
        closed_forms=forms, transient=transient, timings=stages.times,
        warnings=(*prepared.warnings, *response), stresses=stresses,
    )  # fmt: skip


def _probe_frequencies(probes, modal: ModalResult) -> list[float]:
    out = []
    for p in probes:
        if isinstance(p, str):
            k = int(p.split("_")[1])
            out.append(float(modal.frequencies_hz[k - 1]))
        else:
            out.append(float(p))
    return out


def band_frequencies(band_hz) -> np.ndarray:
    """The frequencies the band statistics of S_j are taken at, the same for every method
    and independent of ``harmonic.points``: :data:`~fem.resources.BAND_POINTS`
    log-spaced from the band's bottom (at least 1 mHz) to its top."""
    return np.geomspace(max(band_hz[0], 1e-3), band_hz[1], BAND_POINTS)


def with_frequencies(grid: np.ndarray, extra_hz) -> np.ndarray:
    """The sweep grid with the frequencies ``extra_hz`` (the probes) added, so that every
    probe is a row of frf.csv; one already on the grid (to 1e-9 relative, such as a
    ``mode_N`` probe on the clustered points) adds nothing."""
    grid = np.asarray(grid, float)
    new = [
        float(f) for f in extra_hz
        if not np.any(np.abs(grid - f) <= 1e-9 * max(abs(float(f)), 1e-3))
    ]  # fmt: skip
    return np.unique(np.concatenate([grid, new])) if new else grid


def harmonic_sweep(
    case: Case,
    model: Model,
    modal: ModalResult,
    load: np.ndarray,
    static_unit: np.ndarray,
    progress: bool,
    factorization: tuple[Factorization, float] | None = None,
) -> HarmonicResult:
    """The harmonic sweep of ``case.harmonic``: transfer functions, the jerk sensitivity,
    its band statistics (on :func:`band_frequencies`, whatever the method), the probes
    (points of the sweep grid too) and the calibration curve. ``factorization``: the
    modal solve's ``(lu, sigma)`` of K - sigma M, the Krylov method's first expansion
    point."""
    spec = case.harmonic
    damping = damping_model(spec.damping)
    ratios = damping.modal_ratios(modal.omega)
    in_range = (modal.frequencies_hz >= spec.range_hz[0]) & (
        modal.frequencies_hz <= spec.range_hz[1]
    )
    probes_hz = _probe_frequencies(spec.probes, modal)
    freqs = with_frequencies(
        frequency_grid(
            spec.range_hz[0], spec.range_hz[1], spec.points, modal.frequencies_hz[in_range],
            ratios[in_range], spec.cluster,
        ),
        [f for f in probes_hz if spec.range_hz[0] <= f <= spec.range_hz[1]],
    )  # fmt: skip
    axis = case.sensor.axis
    names = [f"tip_u{spec.direction}", f"gyro_r{axis}"]
    R = _stack([model.readouts[n] for n in names])
    band = case.sensor.band_hz
    band_grid = band_frequencies(band)
    cal_f = np.asarray(case.calibration.frequencies_hz, float)
    if spec.method == "modal":
        note = damping.describe() + " (modal superposition with static residual)"

        def transfer(f, project=R):
            return modal_transfer(modal, load, static_unit, f, damping, project)

    else:
        eta = damping.full_eta()
        # every frequency any output needs, each solved once (the costly part)
        wanted = np.unique(np.concatenate([freqs, band_grid, cal_f, probes_hz]))
        index = {float(f): i for i, f in enumerate(wanted)}
        if spec.method == "full":
            krylov = krylov_solve(
                model.K, model.M, load, wanted, damping, seed=modal.shapes,
                factorization=factorization,
            )  # fmt: skip
            how = (
                f"full system by a Krylov reduced model: {krylov.basis.shape[1]} vectors, "
                f"{len(krylov.shifts_hz)} expansion point(s), relative residual at most "
                f"{krylov.residuals.max():.1e}"
            )
            coefficients = krylov.coefficients[:, :, 0]

            def transfer(f, project=R):
                left = krylov.basis if project is None else np.asarray(project @ krylov.basis)
                return coefficients[[index[float(x)] for x in np.atleast_1d(f)]] @ left.T

        else:
            how = "full complex solve per frequency"
            lu0 = factorize(model.K, symmetric=True, definite=True)
            with tqdm(total=wanted.size, desc="  full harmonic solves", unit="freq",
                      file=sys.stderr, disable=not progress, leave=False) as bar:  # fmt: skip
                solved = full_transfer(
                    model.K, model.M, load, wanted, damping, None, progress=bar.update,
                    static_factorization=lu0,
                )  # fmt: skip

            def transfer(f, project=R):
                u = solved[[index[float(x)] for x in np.atleast_1d(f)]]
                return u if project is None else np.asarray((project @ u.T).T)

        note = damping.describe() + (
            f" applied as structural loss factor eta = 2 zeta = {eta:g} ({how})"
            if damping.kind == "ratio"
            else f" ({how})"
        )

    resp = transfer(freqs)
    tip_pa, theta_pa = resp[:, 0], resp[:, 1]
    gyro_mV = case.sensor.gyro_sensitivity / RAD_TO_DEG * 1e3  # V/(rad/s) -> mV/(deg/s)
    sens = sensitivities(freqs, theta_pa, gyro_mV)
    bode = sens
    if spec.method == "modal":
        lo = max(min(band[0], 0.1), 1e-3)
        bode_f = np.union1d(freqs[freqs > 0], np.geomspace(lo, spec.range_hz[1], 300))
        bode = sensitivities(bode_f, transfer(bode_f)[:, 1], gyro_mV)
    band_resp = transfer(band_grid)[:, 1]
    band_sens = sensitivities(band_grid, band_resp, gyro_mV)
    stats = band_statistics(band_grid, band_sens.S_j_deg_s_per_G_s, band)
    imax = int(np.argmax(band_sens.S_j_deg_s_per_G_s))
    cal_resp = transfer(cal_f)[:, 1]
    cal_sens = sensitivities(cal_f, cal_resp, gyro_mV)
    gyro_range_deg_s = case.sensor.gyro_range * RAD_TO_DEG
    cal = calibration_curve(
        cal_f, np.asarray(case.calibration.accelerations) / G_ACCEL, cal_sens.S_j_deg_s_per_G_s,
        gyro_mV, gyro_range_deg_s, float(band_sens.S_j_deg_s_per_G_s[imax]),
        float(band_grid[imax]),
    )  # fmt: skip
    probe_full = transfer(np.asarray(probes_hz), None)  # (np, n_red) complex per unit accel
    levels = np.asarray(spec.accelerations, float)
    probe_rows = []
    probe_fields = {}
    probe_states = {}
    for k, f in enumerate(probes_hz):
        q = probe_full[k]
        probe_states[f] = q * G_ACCEL
        tip_amp = abs(complex(model.read(names[0], q)))
        theta = complex(model.read(names[1], q))
        omega_amp = 2 * np.pi * f * abs(theta) * RAD_TO_DEG
        probe_fields[f] = model.node_displacements(q) * G_ACCEL
        at = sensitivities(np.array([f]), np.array([theta]), gyro_mV)  # S_a, S_j there
        for level in levels:
            probe_rows.append(
                {
                    "frequency_hz": f,
                    "probe": str(spec.probes[k]),
                    "acceleration_g": level / G_ACCEL,
                    "tip_deflection_mm": tip_amp * level * 1e3,
                    "angular_velocity_deg_s": omega_amp * level,
                    "rotation_deg": abs(theta) * level * RAD_TO_DEG,
                    "S_a_deg_s_per_G": float(at.S_a_deg_s_per_G[0]),
                    "S_j_deg_s_per_G_s": float(at.S_j_deg_s_per_G_s[0]),
                    "S_a_mV_per_G": float(at.S_a_mV_per_G[0]),
                    "S_j_mV_per_G_s": float(at.S_j_mV_per_G_s[0]),
                }
            )
    return HarmonicResult(
        method=spec.method, damping=damping, damping_note=note, freq_hz=freqs, levels=levels,
        tip_per_accel=tip_pa, theta_per_accel=theta_pa, sensitivity=sens, bode=bode,
        band=stats, probes=probe_rows, probe_fields=probe_fields, calibration=cal,
        probe_states=probe_states,
    )  # fmt: skip


def _stack(rows):
    return sp.vstack(rows).tocsr()
