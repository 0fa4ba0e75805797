"""Harmonic base excitation against a single-degree-of-freedom closed form.

The SDOF is built from the library's own parts: one massless hex8 spring whose bottom
face is fixed and whose top face is rigidly coupled (RBE2) to a point mass. By symmetry
the vertical translation is one uncoupled mode, so its response to a vertical base
acceleration must equal H = -1 / (w_n^2 - w^2 + i D(w)) exactly.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from fem.analytic import sdof_base_excitation
from fem.assembly import assemble
from fem.constraints import Coupling, build_reduction
from fem.material import IsotropicMaterial
from fem.mesh.grid import box_mesh
from fem.solve.harmonic import DampingModel, frequency_grid, full_transfer, modal_transfer
from fem.solve.modal import solve_modal
from fem.solve.static import solve_static

MASS = 2.0  # kg


@pytest.fixture(scope="module")
def sdof():
    mesh = box_mesh(0.01, 0.01, 0.01, 1, 1, 1, "hexahedron")
    spring = IsotropicMaterial(1e8, 0.3, 0.0)
    K, M = assemble(mesh, "hex8", [spring])
    top = mesh.node_sets["zmax"]
    ref = np.array([0.005, 0.005, 0.01])
    fixed = (3 * mesh.node_sets["zmin"][:, None] + np.arange(3)).ravel()
    red = build_reduction(mesh.points, fixed, [Coupling(0, ref, top, "rigid")], n_reference=1)
    K_full = sp.block_diag([K, sp.csr_matrix((6, 6))], format="csr")
    M_full = sp.block_diag([M, sp.diags([MASS] * 3 + [1e-4] * 3)], format="csr")
    Kr, Mr = red.reduce(K_full), red.reduce(M_full)
    r = np.zeros(red.n_full)
    r[2 : 3 * mesh.n_nodes : 3] = 1.0
    r[3 * mesh.n_nodes + 2] = 1.0
    load = -red.reduce_vector(M_full @ r)
    modal = solve_modal(Kr, Mr, 6, influence=np.column_stack([load * 0, load * 0, -load]))
    iz = int(np.argmax(modal.effective_mass[:, 2]))
    readout = np.zeros(red.n_reduced)
    readout[2] = 1.0  # reference node u_z is reduced DOF 2 (only the 6 reference DOFs remain)
    assert red.n_reduced == 6
    static = solve_static(Kr, load)
    return Kr, Mr, load, modal, iz, readout[None, :], static


def _closed_form(f, fn, damping: DampingModel):
    if damping.kind == "ratio":
        return sdof_base_excitation(f, fn, zeta=float(damping.ratio))
    if damping.kind == "structural":
        return sdof_base_excitation(f, fn, eta=damping.structural)
    wn = 2 * np.pi * fn
    return sdof_base_excitation(f, fn, zeta=(damping.alpha + damping.beta * wn**2) / (2 * wn))


DAMPINGS = [
    DampingModel("ratio", ratio=0.02),
    DampingModel("structural", structural=0.04),
    DampingModel.rayleigh_fit(0.03, 50.0, 400.0),
]


@pytest.mark.parametrize("damping", DAMPINGS, ids=lambda d: d.kind)
def test_modal_superposition_matches_sdof_closed_form(sdof, damping):
    Kr, Mr, load, modal, iz, R, static = sdof
    fn = modal.frequencies_hz[iz]
    assert fn == pytest.approx(np.sqrt(Kr[2, 2] / MASS) / (2 * np.pi), rel=1e-9)
    f = np.array([0.0, 0.3 * fn, 0.9 * fn, fn, 1.1 * fn, 3.0 * fn])
    h = modal_transfer(modal, load, static, f, damping, R)[:, 0]
    ref = _closed_form(f, fn, damping)
    assert np.allclose(np.abs(h), np.abs(ref), rtol=1e-9)
    assert np.allclose(np.angle(h), np.angle(ref), atol=1e-9)
    if damping.kind == "ratio":  # resonance amplification 1/(2 zeta) of the static value
        assert abs(h[3]) / abs(h[0]) == pytest.approx(1 / (2 * 0.02), rel=1e-9)
        assert np.angle(h[3] / h[0], deg=True) == pytest.approx(-90.0, abs=1e-7)


@pytest.mark.parametrize("damping", DAMPINGS[1:], ids=lambda d: d.kind)
def test_full_solve_matches_sdof_closed_form(sdof, damping):
    Kr, Mr, load, modal, iz, R, static = sdof
    fn = modal.frequencies_hz[iz]
    f = np.array([0.0, 0.5 * fn, fn, 2.0 * fn])
    h = full_transfer(Kr, Mr, load, f, damping, sp.csr_matrix(R))[:, 0]
    ref = _closed_form(f, fn, damping)
    assert np.allclose(h, ref, rtol=1e-8)


def test_full_solve_applies_modal_ratio_as_structural_equivalent(sdof):
    Kr, Mr, load, modal, iz, R, static = sdof
    fn = modal.frequencies_hz[iz]
    f = np.array([0.5 * fn, fn])
    h = full_transfer(Kr, Mr, load, f, DampingModel("ratio", ratio=0.02), sp.csr_matrix(R))[:, 0]
    assert np.allclose(h, sdof_base_excitation(f, fn, eta=0.04), rtol=1e-8)
    # at resonance viscous and its structural equivalent agree exactly in magnitude
    assert abs(h[1]) == pytest.approx(abs(sdof_base_excitation(fn, fn, zeta=0.02)), rel=1e-9)


def test_frequency_grid_clusters_around_modes():
    grid = frequency_grid(0.0, 300.0, 301, np.array([139.0, 1275.0]), np.array([0.02, 0.02]))
    assert grid[0] == 0.0 and grid[-1] == 300.0
    assert np.all(np.diff(grid) > 0)
    half_power = grid[(grid > 139 * 0.98) & (grid < 139 * 1.02)]
    assert half_power.size >= 5
    assert 139.0 in grid
    assert grid.size == 301 + 12  # 13 clustered points, 139 Hz itself is not on the 1 Hz grid


def test_rayleigh_fit_gives_ratio_at_both_frequencies():
    d = DampingModel.rayleigh_fit(0.02, 10.0, 200.0)
    w = 2 * np.pi * np.array([10.0, 200.0, 50.0])
    z = d.modal_ratios(w)
    assert z[:2] == pytest.approx([0.02, 0.02], rel=1e-12)
    assert z[2] < 0.02


@pytest.mark.parametrize(
    ("method", "estimate"),
    [
        # 5 points + 3 probes + 400 band frequencies + 4 calibration frequencies
        ("full-direct", "412 full complex solves"),
        ("full", "412 frequencies by a Krylov reduced model of the full system"),
    ],
)
def test_analyse_says_the_full_sweep_cost_before_it_starts(method, estimate):
    """One line with the estimate, printed before the sweep stage begins."""
    from fem.case import load_case
    from fem.pipeline import analyse

    overrides = [f"harmonic.method={method}", "harmonic.points=5", "harmonic.cluster=false"]
    case = load_case("cases/l35.yaml", ["mesh.element=beam", *overrides])
    lines: list[str] = []
    analysis = analyse(case, echo=lines.append, progress=False)
    index = next(i for i, s in enumerate(lines) if estimate in s)
    assert lines[index + 1] == "  harmonic sweep ..."
    assert analysis.harmonic is not None and analysis.harmonic.method == method


def _beam_sweep(*overrides: str):
    from fem.case import load_case
    from fem.pipeline import analyse

    case = load_case("cases/l35.yaml", ["mesh.element=beam", "output.render=false", *overrides])
    return analyse(case, progress=False).harmonic


@pytest.fixture(scope="module")
def beam_sweeps():
    return {
        points: _beam_sweep(f"harmonic.points={points}", "harmonic.probes=[1 Hz, 40 Hz, 77.7 Hz]")
        for points in (301, 101)
    }


def test_the_band_sensitivity_does_not_depend_on_the_sweep_points(beam_sweeps):
    """The band statistics come from their own frequencies (400 log-spaced in the band),
    not from the sweep grid: 301 and 101 points give the same numbers to the last bit."""
    a, b = beam_sweeps[301].band, beam_sweeps[101].band
    assert beam_sweeps[301].freq_hz.size > beam_sweeps[101].freq_hz.size
    assert (a.mean, a.minimum, a.maximum, a.n_points) == (b.mean, b.minimum, b.maximum, 400)


def test_probe_frequencies_are_points_of_the_sweep(beam_sweeps):
    """77.7 Hz is on neither grid: it becomes a row of frf.csv, whose angular velocity,
    S_a and S_j there equal the probe's (same transfer function, same frequency)."""
    from fem.constants import RAD_TO_DEG

    for h in beam_sweeps.values():
        for row in h.probes:
            i = int(np.argmin(np.abs(h.freq_hz - row["frequency_hz"])))
            assert h.freq_hz[i] == pytest.approx(row["frequency_hz"], rel=1e-9)
            omega = 2 * np.pi * h.freq_hz[i] * abs(h.theta_per_accel[i]) * RAD_TO_DEG
            level = row["acceleration_g"] * 9.80665
            assert omega * level == pytest.approx(row["angular_velocity_deg_s"], rel=1e-9)
            s = h.sensitivity  # S_a and S_j at the probe: frf.csv's row there
            assert row["S_j_deg_s_per_G_s"] == pytest.approx(s.S_j_deg_s_per_G_s[i], rel=1e-9)
            assert row["S_a_deg_s_per_G"] == pytest.approx(s.S_a_deg_s_per_G[i], rel=1e-9)
            assert row["S_j_mV_per_G_s"] == pytest.approx(5 * row["S_j_deg_s_per_G_s"])


def test_the_band_sensitivity_agrees_between_methods(beam_sweeps):
    """The Krylov full method on the same 400 band frequencies: the same band statistics
    as modal superposition to 0.5% (the modal method's static residual against the full
    system, the ratio applied as a structural loss factor), whatever the sweep points."""
    full = _beam_sweep("harmonic.method=full", "harmonic.points=31")
    modal = beam_sweeps[301].band
    assert full.band.n_points == 400
    assert full.band.mean == pytest.approx(modal.mean, rel=5e-3)
    assert full.band.maximum == pytest.approx(modal.maximum, rel=5e-3)
