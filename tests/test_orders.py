"""One order analysis (hht_monitor_node.orders): one unwrapper of the keyphasor angle, one projection, and
the fault JSON's window orders are the features' numbers (one 1X estimate per window)."""
from __future__ import annotations

import numpy as np
import pytest
from _sim import recorded_arrays

from hht_monitor_node.orders import keyphasor_orders, shaft_angle_rad, unwrap_angle_deg, window_orders
from hht_monitor_node.pipeline import run_arrays

COMP = {0.5: (0.3, -40.0), 1.0: (2.0, -75.0), 2.0: (0.7, 20.0), 3.0: (0.2, -150.0)}


def _signal(theta_deg):
    th = np.radians(theta_deg)
    return 0.1 + sum(a * np.cos(k * th + np.radians(p)) for k, (a, p) in COMP.items())


def test_the_unwrapper_turns_one_way_and_is_exact():
    a = np.arange(5 * 360) * 1.0 + 7.0                       # from 7 deg, one sample a degree
    assert np.array_equal(unwrap_angle_deg(np.mod(a, 360.0)), a)  # exactly: whole turns of 360 added
    # a forward step of more than 180 deg (samples lost) stays forward: the shaft turns one way
    assert unwrap_angle_deg([350.0, 10.0, 200.0, 10.0]).tolist() == [350.0, 370.0, 560.0, 730.0]
    assert shaft_angle_rad(np.mod(a, 360.0)) == pytest.approx(np.radians(a - 7.0), abs=1e-12)
    with pytest.raises(ValueError, match=r"shaft_angle_deg\[2\] = nan is invalid"):
        unwrap_angle_deg([1.0, 2.0, np.nan])


@pytest.mark.parametrize("first_rev", [0, 37])
def test_window_orders_are_exact_at_one_sample_per_degree(first_rev):
    """Four revolutions at one sample per degree, the keyphasor wrapped: amplitude and phase on the
    keyphasor (theta = 0) of each order, to rounding (no interpolation); 1/2X's phase is that of the
    revolution count (its period is two revolutions)."""
    a = 360.0 * 4 * first_rev + np.arange(1440) * 1.0
    w = window_orders(np.mod(a, 360.0) if first_rev == 0 else a, {"x": _signal(a)}, revolutions=4)
    for k, (amp, ph) in COMP.items():
        got = w["x"][f"{k:g}X"]
        assert got["amplitude"] == pytest.approx(amp, rel=1e-12)
        assert (got["phase_deg"] - ph + 180.0) % 360.0 - 180.0 == pytest.approx(0.0, abs=1e-9)
    assert window_orders(a[:1000], {"x": _signal(a[:1000])}, revolutions=4) == {}      # under four turns


def test_keyphasor_orders_is_the_projection():
    """An independent projection, sum over the samples of (x - mean) exp(-j k theta) on the keyphasor
    angle, on a non-uniform angle grid (a speed change): the same components."""
    rng = np.random.default_rng(3)
    a = np.cumsum(0.8 + 0.4 * rng.random(2000))
    a = a[a < 360.0 * 6][:] + 720.0
    x = _signal(a) + 0.01 * rng.standard_normal(a.size)
    th = np.radians(a)
    want = [(2.0 / x.size) * np.sum((x - x.mean()) * np.exp(-1j * k * th)) for k in COMP]
    assert keyphasor_orders(x, a, tuple(COMP), 2) == pytest.approx(np.array(want), rel=1e-12, abs=1e-14)


def test_the_fault_json_orders_are_the_features_numbers():
    """Each window's orders (the fault JSON's ``orders``) give the features' lat_1x_share (variance share
    of 1X over both probes), lat_y_2x and lat_z_3x (amplitude ratios): one estimate, not two."""
    arrays, fs = recorded_arrays("crack_rub", 16)
    results, _ = run_arrays(arrays, fs)
    assert len(results) >= 3
    for r in results:
        o, f = r.orders, r.features
        s = slice(r.first_index, r.last_index + 1)
        y, z = arrays["lateral_y_m"][s], arrays["lateral_z_m"][s]
        share = (o["lateral_y"]["1X"]["amplitude"] ** 2 + o["lateral_z"]["1X"]["amplitude"] ** 2) / 2 / \
            (np.var(y) + np.var(z))
        assert share == pytest.approx(f["lat_1x_share"], rel=1e-12)
        assert o["lateral_y"]["2X"]["amplitude"] / o["lateral_y"]["1X"]["amplitude"] == \
            pytest.approx(f["lat_y_2x"], rel=1e-12)
        assert o["lateral_z"]["3X"]["amplitude"] / o["lateral_z"]["1X"]["amplitude"] == \
            pytest.approx(f["lat_z_3x"], rel=1e-12)


@pytest.mark.parametrize("uniform", [True, False])
def test_whirl_components_are_the_projection_of_the_orbit(uniform):
    """Forward / backward whirl ``(1 / N) sum q exp(-+j k theta)`` of a known orbit: an independent sum over the
    samples, and the closed form (a forward 1X of 1, a forward 2X of 0.2, a backward 3X of 0.05). On one sample
    per degree with the window's OrderBasis the orders are FFT bins; off that grid, or for an order that is no
    multiple of 1 / n_rev, the projection itself."""
    from hht_monitor_node.orders import OrderBasis, whirl_components
    rng = np.random.default_rng(5)
    if uniform:
        th = 2 * np.pi * 4 * np.arange(1440) / 1440
    else:
        th = np.cumsum(np.r_[0.0, 2 * np.pi / 360 * (0.8 + 0.4 * rng.random(1439))])
    q = np.exp(1j * th) + 0.2 * np.exp(2j * th) + 0.05 * np.exp(-3j * th) + 0.01 * (
        rng.standard_normal(th.size) + 1j * rng.standard_normal(th.size))
    y, z = q.real + 3.0, q.imag - 1.0
    basis = OrderBasis(th, 4, 160)
    assert basis.uniform is uniform
    c = (y - y.mean()) + 1j * (z - z.mean())
    orders = (1.0, 2.0, 3.0, 1.3)
    fwd, bwd = whirl_components(y, z, th, orders, basis)
    want_f = [np.sum(c * np.exp(-1j * k * th)) / th.size for k in orders]
    want_b = [np.sum(c * np.exp(1j * k * th)) / th.size for k in orders]
    np.testing.assert_allclose(fwd, want_f, rtol=0, atol=1e-13)
    np.testing.assert_allclose(bwd, want_b, rtol=0, atol=1e-13)
    f3, b3 = whirl_components(y, z, th, orders[:3], basis)        # all FFT bins on the uniform grid
    np.testing.assert_allclose(f3, want_f[:3], rtol=0, atol=1e-13)
    np.testing.assert_allclose(b3, want_b[:3], rtol=0, atol=1e-13)
    if uniform:                                                   # whole revolutions: the closed form
        np.testing.assert_allclose(np.abs(f3), [1.0, 0.2, 0.0], atol=2e-3)
        np.testing.assert_allclose(np.abs(b3), [0.0, 0.0, 0.05], atol=2e-3)
