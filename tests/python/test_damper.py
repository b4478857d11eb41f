"""MR damper: the documented formulas at a point, inverse, bounds, dyno."""

from __future__ import annotations

import math

import numpy as np
import pytest

import ridectl

MU0 = 4e-7 * math.pi


def carlson_yield_stress(b, phi=0.32, carrier=1.0):
    """τ_y(B) of Carlson's curves (docs/mr-damper.md): H(B) by bisection, then τ_y(H)."""
    def flux(h):
        return 1.91 * phi**1.133 * (1.0 - math.exp(-10.97 * MU0 * h)) + MU0 * h
    lo, hi = 0.0, abs(b) / MU0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if flux(mid) < abs(b) else (lo, mid)
    h = 0.5 * (lo + hi)
    return carrier * 271_700.0 * phi**1.5239 * math.tanh(6.33e-6 * h)


def test_bidirectional_force_formula_at_a_point():
    d = ridectl.MrDamper()
    p = d.params
    x, v, i = 0.01, 0.3, 0.5
    b = p["saturation_field_t"] * math.tanh(
        (p["magnet_field_t"] + p["coil_gain_tpa"] * i) / p["saturation_field_t"])
    fy = p["yield_area_m2"] * carlson_yield_stress(b)
    vs = p["smoothing_velocity_mps"]
    want = -(p["viscous_coefficient_nspm"] * v + fy * v / math.sqrt(v * v + vs * vs))
    # the damper tabulates τ_y(B) and F_y(a) (1025 points): 1e-4 covers the interpolation
    assert d.force(x, v, i) == pytest.approx(want, rel=1e-4)
    # at the cancelling current only the viscous part remains, exactly
    ic = d.cancelling_current_a
    assert ic == pytest.approx(-1.0)
    assert d.force(0.0, v, ic) == pytest.approx(-p["viscous_coefficient_nspm"] * v, rel=1e-12)
    assert d.yield_force(i) == pytest.approx(fy, rel=1e-4)


def test_tanh_force_formula_at_a_point():
    d = ridectl.MrDamper("rd_8040_1_tanh")
    p = d.params
    x, v, i = 0.0, 0.05, 1.0
    c = p["c0_nspm"] + p["c1_nspmpa"] * i
    alpha = p["alpha0_n"] + p["alpha1_npa"] * i
    want = -(c * v + p["k_npm"] * x + alpha * math.tanh(p["beta_spm"] * v) + p["f0_n"])
    assert d.force(x, v, i) == pytest.approx(want, rel=1e-12)
    assert want == pytest.approx(-1309.07, abs=0.01)  # the crate's doc example


def test_vectorised_force_inverse_and_bounds():
    d = ridectl.MrDamper()
    v = np.linspace(-0.5, 0.5, 11)[:, None]
    i = np.array([-1.0, 0.0, 1.5])[None, :]
    f = d.force(0.0, v, i)
    assert f.shape == (11, 3)
    assert f[10, 2] < f[10, 1] < f[10, 0] < 0.0  # extension resisted, more with current
    np.testing.assert_array_equal(f[3], [d.force(0.0, float(v[3, 0]), float(ii)) for ii in i[0]])
    lo, hi = d.force_bounds(v[:, 0])
    assert np.all(lo <= f.min(axis=1) + 1e-9) and np.all(hi >= f.max(axis=1) - 1e-9)
    # inverse: the current that reproduces a force inside the bounds
    vv = 0.3
    lo1, hi1 = d.force_bounds(vv)
    wanted = 0.5 * (lo1 + hi1)
    cur = d.inverse(wanted, vv)
    assert d.current_limits[0] <= cur <= d.current_limits[1]
    assert d.force(0.0, vv, cur) == pytest.approx(wanted, rel=1e-6)


def test_characterize_dissipates_and_force_ratios():
    d = ridectl.MrDamper()
    r = d.characterize(0.02, 2.0, 1.5)
    assert len(r["force_n"]) == 401 and r["energy_dissipated_j"] > 0.0
    # energy ≈ −∮F dx from the loop itself
    e = -np.trapz(r["force_n"] * r["stroke_velocity_mps"], r["time_s"]) if hasattr(np, "trapz") else None
    if e is not None:
        assert e == pytest.approx(r["energy_dissipated_j"], rel=1e-3)
    fr = d.force_ratios(0.5)
    assert fr["dynamic_range"] > fr["fail_safe_ratio"] > 1.0
    s = ridectl.MrDamper("spencer_1997")
    loop = s.characterize(0.01, 2.0, 1.0)
    assert loop["peak_force_n"] > 500.0 and loop["energy_dissipated_j"] > 0.0
