"""A clamped slender steel strip against Euler–Bernoulli: statics, frequencies, locking,
and convergence rates of every solid element."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import STEEL, STEEL_NU0, fixed_dofs, rigid_translation

from fem.analytic import cantilever_frequencies_hz
from fem.assembly import assemble
from fem.constraints import build_reduction
from fem.mesh.grid import box_mesh
from fem.solve.modal import solve_modal
from fem.solve.static import solve_static

L, H, G_ACC = 0.1, 0.002, 9.81


def clamped_strip(element: str, width: float, nx: int, ny: int, nz: int, material=STEEL):
    cell = "hex20" if element == "hex20" else "hex8"
    mesh = box_mesh(L, width, H, nx, ny, nz, cell)
    K, M = assemble(mesh, element, [material])
    red = build_reduction(mesh.points, fixed_dofs(mesh.node_sets["xmin"]))
    r = rigid_translation(K.shape[0], 2)
    Kr, Mr = red.reduce(K), red.reduce(M)
    u = red.expand(solve_static(Kr, -red.reduce_vector(M @ r) * G_ACC))
    tip_w = np.abs(u[3 * mesh.node_sets["xmax"] + 2]).mean()
    modes = solve_modal(Kr, Mr, 3)
    return tip_w, modes.frequencies_hz


def euler_bernoulli(width: float, material=STEEL):
    EI = material.youngs_modulus * width * H**3 / 12
    mu = material.density * width * H
    tip_w = mu * G_ACC * L**4 / (8 * EI)
    f = cantilever_frequencies_hz(L, EI, mu, 2)
    return tip_w, f, f[0] * width / H  # last: first in-plane (y) bending


@pytest.mark.parametrize(
    ("element", "nx", "ny", "nz"), [("hex20", 50, 4, 1), ("hex8i", 50, 4, 1), ("hex8i", 100, 4, 2)]
)
def test_clamped_strip_within_one_percent_of_euler_bernoulli(element, nx, ny, nz):
    """100 x 5 x 2 mm, nu = 0.3, one or two elements through the thickness."""
    w, f = clamped_strip(element, 0.005, nx, ny, nz)
    w_eb, f_eb, _ = euler_bernoulli(0.005)
    assert w / w_eb == pytest.approx(1.0, abs=0.01)
    assert f[0] / f_eb[0] == pytest.approx(1.0, abs=0.01)
    assert f[2] / f_eb[1] == pytest.approx(1.0, abs=0.01)  # mode 2 is in-plane bending


@pytest.mark.parametrize("element", ["hex20", "hex8i"])
def test_wide_strip_without_poisson_effect_matches_beam_theory_tightly(element):
    """100 x 10 x 2 mm with nu = 0: no anticlastic clamp stiffening, so the solid agrees with
    Euler–Bernoulli plus the (tiny) Timoshenko shear term to 0.2%.

    With nu = 0.3 the fully clamped root face suppresses the anticlastic curvature and the
    strip is 1.1% stiffer statically (converged value, hex20 200 x 20 x 2: 0.9894): that is
    3D physics at the clamp, not discretisation error, and why the 1% test above uses the
    narrower 5 mm strip.
    """
    nx = 50
    w, f = clamped_strip(element, 0.01, nx, 4, 1, STEEL_NU0)
    w_eb, f_eb, f_lat = euler_bernoulli(0.01, STEEL_NU0)
    shear = (
        STEEL_NU0.density
        * 0.01
        * H
        * G_ACC
        * L**2
        / (2 * (5 / 6) * STEEL_NU0.shear_modulus * 0.01 * H)
    )
    assert w / (w_eb + shear) == pytest.approx(1.0, abs=0.002)
    assert f[0] / f_eb[0] == pytest.approx(1.0, abs=0.005)
    assert f[1] / f_lat == pytest.approx(1.0, abs=0.01)


def test_plain_hex8_locks_with_one_layer():
    """Trilinear hex8 with one layer: parasitic shear makes the strip ~36% too stiff and f1
    ~25% too high on the same mesh where hex8i and hex20 are within 1%."""
    w, f = clamped_strip("hex8", 0.01, 50, 4, 1)
    w_eb, f_eb, _ = euler_bernoulli(0.01)
    assert 0.55 < w / w_eb < 0.72
    assert 1.18 < f[0] / f_eb[0] < 1.32


def _free_free_f1(element: str, nx: int) -> float:
    cell = "hex20" if element == "hex20" else "hex8"
    mesh = box_mesh(L, 0.01, H, nx, 2, 1, cell)
    K, M = assemble(mesh, element, [STEEL])
    return float(solve_modal(K, M, 7).frequencies_hz[6])


@pytest.mark.parametrize(
    ("element", "nxs", "rate_lo", "rate_hi"),
    [("hex8i", (10, 20, 40, 80), 1.85, 2.15), ("hex20", (8, 16, 32, 64), 3.2, 4.6)],
)
def test_convergence_rate_of_first_flexural_frequency(element, nxs, rate_lo, rate_hi):
    """Observed order p = log2((f_h - f_h/2) / (f_h/2 - f_h/4)) of the free-free first bending
    frequency under x refinement (smooth solution; a clamped 3D root has a corner singularity
    that caps the rate, see benchmarks/convergence.py).  Expected: O(h^2) for the
    (enhanced) trilinear element, approaching O(h^4) for the quadratic one."""
    f = np.array([_free_free_f1(element, nx) for nx in nxs])
    d = np.diff(f)
    assert np.all(d < 0)  # monotone, from the stiff side
    rate = np.log2(d[-2] / d[-1])
    assert rate_lo < rate < rate_hi
