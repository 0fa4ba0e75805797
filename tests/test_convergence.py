"""fem.convergence: Richardson extrapolation, observed rates, and a tiny strip study."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fem import analytic
from fem.convergence import (
    ConvergenceRow,
    observed_rates,
    refine,
    richardson,
    steps_from,
    summarize,
)

STRIP = {
    "name": "strip",
    "geometry": {
        "cantilever": {"length": "40 mm", "width": "1 mm", "thickness": "1 mm"},
        "base": None,
    },
    "material": {"youngs_modulus": "195 GPa", "poisson_ratio": 0.27, "density": "7969 kg/m^3"},
    "point_mass": None,
    "mesh": {"element": "hex20", "size": "4 mm", "thickness_layers": 1},
    "modal": {"modes": 1},
}


@pytest.mark.parametrize("rate", [0.5, 0.8, 1.7])
def test_richardson_recovers_a_power_law(rate):
    n = np.array([1_000.0, 3_000.0, 12_000.0, 40_000.0])
    q = 2.5 + 3.0 * n**-rate
    x = richardson(n, q)
    assert x.ok
    assert x.rate == pytest.approx(rate, rel=1e-9)
    assert x.value == pytest.approx(2.5, rel=1e-11)
    assert x.n_used == (3_000, 12_000, 40_000)


def test_richardson_handles_a_decreasing_sequence_and_unsorted_input():
    n = np.array([8_000.0, 500.0, 2_000.0])
    q = 7.0 - 0.4 * n**-1.2
    x = richardson(n, q)
    assert x.ok
    assert x.value == pytest.approx(7.0, rel=1e-11)
    assert x.rate == pytest.approx(1.2, rel=1e-9)


def test_richardson_refuses_an_oscillating_sequence():
    x = richardson([100, 400, 1600], [1.0, 0.9, 0.95])
    assert not x.ok
    assert x.value == 0.95
    assert math.isnan(x.rate)


def test_richardson_refuses_a_sequence_that_is_not_contracting_fast_enough():
    # differences grow: no positive rate exists
    x = richardson([100, 200, 400], [1.0, 0.99, 0.95])
    assert not x.ok


def test_observed_rates_of_a_power_law():
    n = np.array([100.0, 800.0, 2_700.0, 6_400.0])
    s = observed_rates(n, 10.0 + 4.0 * n**-0.9, 10.0)
    np.testing.assert_allclose(s, 0.9, rtol=1e-10)
    # a wrong reference shows up as a drifting rate
    s_bad = observed_rates(n, 10.0 + 4.0 * n**-0.9, 10.001)
    assert abs(s_bad[-1] - 0.9) > 0.1


def test_steps_pair_sizes_and_layers():
    assert steps_from([2e-3, 1e-3], [1]) == [(2e-3, 1), (1e-3, 1)]
    assert steps_from([1e-3], [1, 2]) == [(1e-3, 1), (1e-3, 2)]
    with pytest.raises(ValueError, match="as many layer counts"):
        steps_from([2e-3, 1e-3, 5e-4], [1, 2])


def _row(el: str, n: int, f1: float) -> ConvergenceRow:
    return ConvergenceRow(el, 1.0, 1, n, 1, f1, 1.0, 1.0, 0.0)


def test_summarize_uses_the_hex20_extrapolation_as_reference():
    n = [1_000, 4_000, 16_000]
    rows = {
        "hex20": [_row("hex20", k, 100.0 + 50.0 * k**-0.7) for k in n],
        "hex8": [_row("hex8", k, 100.0 + 900.0 * k**-0.35) for k in n],
    }
    s = summarize(rows)["quantities"]["f1_hz"]
    assert s["reference"] == pytest.approx(100.0, rel=1e-10)
    np.testing.assert_allclose(s["errors"]["hex8"]["rates"], 0.35, rtol=1e-8)
    np.testing.assert_allclose(
        s["errors"]["hex20"]["relative_error"], [50.0 * k**-0.7 / 100.0 for k in n], rtol=1e-8
    )


def test_tiny_strip_study_converges_towards_the_timoshenko_frequency():
    rows = refine(STRIP, "hex20", [(8e-3, 1), (4e-3, 1)])
    assert [r.size_mm for r in rows] == [8.0, 4.0]
    assert rows[0].n_dofs < rows[1].n_dofs
    E, nu, rho, L, b = 195e9, 0.27, 7969.0, 40e-3, 1e-3
    kappa = 10 * (1 + nu) / (12 + 11 * nu)
    f_t = analytic.timoshenko_cantilever_frequency_hz(
        L, E, E / (2 * (1 + nu)), b * b, b**4 / 12, rho, kappa
    )
    err = [abs(r.f1_hz - f_t) / f_t for r in rows]
    assert err[1] < err[0]
    assert err[1] < 0.01
    # tip deflection under 1 G: q L^4 / 8EI within 3 % on the 4 mm mesh
    q = rho * b * b * 9.80665
    w = q * L**4 / (8 * E * b**4 / 12) * 1e3
    assert rows[1].tip_mm_per_g == pytest.approx(w, rel=0.03)
