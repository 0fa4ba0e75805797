"""The Krylov full harmonic method against per-frequency direct solves (full-direct) and
modal superposition, on a small strip with a distributing point mass (the Woodbury
term), the beam L-35 and (slow) the 2 mm hex20 L-35."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from conftest import SMALL_CASE

from fem.builders import build_model
from fem.case import load_case
from fem.model import AXES
from fem.solve.harmonic import DampingModel, full_transfer, modal_transfer
from fem.solve.krylov import krylov_solve
from fem.solve.lowrank import SparsePlusLowRank
from fem.solve.modal import solve_modal
from fem.solve.static import solve_static

L35 = "cases/l35.yaml"
DAMPINGS = [
    DampingModel("ratio", ratio=0.02),
    DampingModel("structural", structural=0.04),
    DampingModel.rayleigh_fit(0.02, 50.0, 400.0),
]


def _setup(case):
    model = build_model(case)
    load = -model.influence[:, AXES["z"]]
    R = sp.vstack([model.readouts["tip_uz"], model.readouts["gyro_ry"]]).tocsr()
    modal = solve_modal(model.K, model.M, 4, model.influence, model.total_mass)
    return model, load, R, modal


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    path = tmp_path_factory.mktemp("krylov") / "small.yaml"
    path.write_text(SMALL_CASE)
    return _setup(load_case(path))


@pytest.fixture(scope="module")
def beam():
    return _setup(load_case(L35, ["mesh.element=beam"]))


def _sweep(f1_hz: float, hi_hz: float) -> np.ndarray:
    """Evenly spaced through resonance plus points packed in its half-power band."""
    near = f1_hz * (1 + 0.02 * np.array([-2.0, -1.0, -0.5, 0.0, 0.5, 1.0, 2.0]))
    return np.unique(np.concatenate([np.linspace(0.0, hi_hz, 21), near]))


def _relative(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b) / np.abs(b)))


@pytest.mark.parametrize("damping", DAMPINGS, ids=lambda d: d.kind)
@pytest.mark.parametrize("which", ["small", "beam"])
def test_krylov_equals_the_direct_solves_through_resonance(which, damping, request):
    model, load, R, modal = request.getfixturevalue(which)
    freqs = _sweep(modal.frequencies_hz[0], 2.0 * modal.frequencies_hz[0])
    solution = krylov_solve(model.K, model.M, load, freqs, damping, tol=1e-10)
    assert np.all(solution.residuals <= solution.limits)
    krylov = solution.coefficients[:, :, 0] @ np.asarray(R @ solution.basis).T
    direct = full_transfer(model.K, model.M, load, freqs, damping, R)
    # both are at their rounding floor: the beam's rotational DOFs put it higher (the two
    # direct backends, PARDISO and SuperLU, differ by 6.5e-9 and Krylov from either by
    # 1.4e-8); the small model's was 0.9e-8 with the modal damping's modes computed at a
    # negative shift, 1.2e-8 with them computed on K's own factor (session 5)
    limit = 2e-8 if which == "small" else 3e-8
    assert _relative(krylov[:, 0], direct[:, 0]) < limit  # tip deflection
    assert _relative(krylov[:, 1], direct[:, 1]) < limit  # gyroscope rotation
    assert solution.factorizations <= 2 and solution.basis.shape[1] < 40
    if which == "small":
        assert isinstance(model.M, SparsePlusLowRank)  # the Woodbury path is the one tested


def test_the_residual_check_adds_expansion_points_on_a_wide_range(small):
    """Through four modes with few vectors per point: one point cannot pass, the check
    places more, and the answer is still the direct one."""
    model, load, R, modal = small
    hi = 1.1 * modal.frequencies_hz[3]
    freqs = np.linspace(0.0, hi, 80)
    damping = DampingModel("structural", structural=0.04)
    solution = krylov_solve(model.K, model.M, load, freqs, damping, steps=3)
    assert len(solution.shifts_hz) >= 2
    assert solution.factorizations == len(solution.shifts_hz) + len(solution.direct)
    assert np.all(solution.residuals <= solution.limits)
    assert solution.limits.max() < 1e-7
    krylov = solution.coefficients[:, :, 0] @ np.asarray(R @ solution.basis).T
    pick = np.argsort(solution.residuals)[-6:]  # the hardest frequencies
    direct = full_transfer(model.K, model.M, load, freqs[pick], damping, R)
    assert _relative(krylov[pick], direct) < 1e-8


def test_too_few_points_fall_back_to_direct_solves_and_stay_exact(small):
    model, load, R, modal = small
    freqs = np.linspace(0.0, 1.1 * modal.frequencies_hz[3], 30)
    damping = DampingModel("ratio", ratio=0.02)
    solution = krylov_solve(model.K, model.M, load, freqs, damping, steps=1, max_points=1)
    assert solution.direct  # frequencies solved directly and added to the basis
    assert np.all(solution.residuals <= solution.limits)
    krylov = solution.coefficients[:, :, 0] @ np.asarray(R @ solution.basis).T
    direct = full_transfer(model.K, model.M, load, freqs, damping, R)
    assert _relative(krylov, direct) < 1e-8


def test_modal_superposition_and_krylov_agree_below_08_f1(beam):
    """The tolerance of the modal-vs-full L-35 test (tests/test_model.py)."""
    model, load, R, modal = beam
    f = modal.frequencies_hz[0] * np.array([0.15, 0.45, 0.75])
    d = DampingModel("ratio", 0.02)
    static = solve_static(model.K, load)
    hm = modal_transfer(modal, load, static, f, d, R)
    solution = krylov_solve(model.K, model.M, load, f, d)
    hk = solution.coefficients[:, :, 0] @ np.asarray(R @ solution.basis).T
    assert np.allclose(np.abs(hm), np.abs(hk), rtol=0.005)


def test_full_and_full_direct_give_the_same_sweep_outputs():
    """The pipeline with harmonic.method full (Krylov) and full-direct: sensitivity, band
    statistics, calibration and probes equal to 1e-8."""
    from fem.pipeline import analyse

    base = ["mesh.element=beam", "harmonic.points=41"]
    runs = {
        m: analyse(load_case(L35, [*base, f"harmonic.method={m}"]), progress=False).harmonic
        for m in ("full", "full-direct")
    }
    krylov, direct = runs["full"], runs["full-direct"]
    assert "Krylov reduced model" in krylov.damping_note
    assert "per frequency" in direct.damping_note
    np.testing.assert_array_equal(krylov.freq_hz, direct.freq_hz)
    assert _relative(krylov.theta_per_accel, direct.theta_per_accel) < 1e-8
    assert _relative(krylov.tip_per_accel, direct.tip_per_accel) < 1e-8
    assert krylov.band.mean == pytest.approx(direct.band.mean, rel=1e-8)
    for a, b in zip(krylov.probes, direct.probes, strict=True):
        assert a["tip_deflection_mm"] == pytest.approx(b["tip_deflection_mm"], rel=1e-8)
    np.testing.assert_allclose(krylov.calibration.voltage_mV, direct.calibration.voltage_mV,
                               rtol=1e-8)  # fmt: skip


@pytest.mark.slow
@pytest.mark.parametrize("damping", DAMPINGS, ids=lambda d: d.kind)
def test_krylov_on_the_2mm_hex20_l35_equals_full_direct(damping):
    """Relative difference below 1e-6 (the direct backends themselves differ by 6e-8 at
    this mesh: both answers sit at the rounding floor of the residual, ~1e-6 at
    resonance)."""
    model, load, R, modal = _setup(load_case(L35, ["mesh.size=2 mm"]))
    freqs = np.linspace(0.0, 300.0, 301)
    solution = krylov_solve(model.K, model.M, load, freqs, damping)
    assert np.all(solution.residuals <= solution.limits)
    krylov = solution.coefficients[:, :, 0] @ np.asarray(R @ solution.basis).T
    f1 = modal.frequencies_hz[0]
    pick = np.unique([0, 40, 300, *np.argsort(abs(freqs - f1))[:3]])
    direct = full_transfer(model.K, model.M, load, freqs[pick], damping, R)
    assert _relative(krylov[pick], direct) < 1e-6
