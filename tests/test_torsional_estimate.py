"""The torsional natural frequency from the data: known damped rings, the simulated rub, no ring."""
from __future__ import annotations

import math

import numpy as np
import pytest

from hht_monitor_node.orders import OrderBasis, order_spectrum, shaft_angle_rad
from hht_monitor_node.torsional_estimate import estimate_torsional_frequency, order_peak, ring_down

F_ROT = 14.64
FS = 360.0 * F_ROT
N = 1440


def _kicked_oscillator(fn: float, zeta: float, *, noise: float = 0.0, seed: int = 0, tone: float = 0.0):
    """The steady response of a mode (fn, zeta) to one impulse per revolution (exact periodic sum of the
    impulse responses), plus a 1X and 2X tone of relative size ``tone`` and white noise."""
    t = np.arange(N) / FS
    wn = 2 * math.pi * fn
    wd = wn * math.sqrt(1 - zeta ** 2)
    T = 1.0 / F_ROT
    x = np.zeros(N)
    for k in range(60):                                      # the previous 60 kicks (decayed to < 1e-20)
        s = t - (np.floor(t / T) - k) * T
        x += np.exp(-zeta * wn * s) * np.sin(wd * s)
    th = 2 * math.pi * F_ROT * t
    x += tone * np.std(x) * (np.cos(th) + 0.5 * np.cos(2 * th + 0.3)) * math.sqrt(2)
    rng = np.random.default_rng(seed)
    return x + noise * np.std(x) * rng.standard_normal(N), th


@pytest.mark.parametrize("fn, zeta", [(95.35, 0.02), (61.0, 0.01), (150.0, 0.03), (58.56, 0.02)])
def test_ring_down_of_a_kicked_mode(fn, zeta):
    x, th = _kicked_oscillator(fn, zeta, noise=0.03)          # 30 dB
    f, z, agree, n = ring_down(x, FS, F_ROT, th)
    assert f == pytest.approx(fn, rel=0.005), (f, fn)
    assert zeta <= z <= 4 * zeta and agree > 0.7 and n >= 3       # damping: indicative (module notes)


@pytest.mark.parametrize("jitter", [0.0, 1e-4])
def test_the_monitors_order_basis_removes_the_low_orders_as_the_projection_does(jitter):
    """With the window's OrderBasis (as the features pass it: on a uniform grid the low orders go by one
    FFT, on a keyphasor grid with jitter by its phasors) the ring-down is that of the plain projection."""
    x, th = _kicked_oscillator(95.35, 0.02, noise=0.03, tone=2.0)
    th = th + jitter * np.sin(7.0 * th)
    basis = OrderBasis(th, 4, 160)
    assert basis.uniform == (jitter == 0.0)
    got = ring_down(x, FS, F_ROT, th, phasor_rows=basis)
    ref = ring_down(x, FS, F_ROT, th)
    assert got[3] == ref[3] and got[0] == pytest.approx(95.35, rel=0.01)
    np.testing.assert_allclose(got[:3], ref[:3], rtol=1e-9)


def test_estimate_ignores_the_crack_like_low_orders():
    x, th = _kicked_oscillator(80.0, 0.02, noise=0.03, tone=3.0)    # 1X, 2X three times the ring's RMS
    e = estimate_torsional_frequency(x, FS, F_ROT, th)
    assert e.method == "ring_down" and e.frequency_hz == pytest.approx(80.0, rel=0.01)
    assert 0.05 < e.high_share < 0.2


def test_order_peak_of_a_mode_between_two_orders():
    x, th = _kicked_oscillator(6.5 * F_ROT, 0.02)
    spec = order_spectrum(x, th, 4, 40.0)
    f = order_peak(spec, F_ROT)
    assert abs(f / F_ROT - 6.5) < 0.3                         # lines 6X and 7X share the mode


def test_simulated_rub_gives_the_modal_frequency():
    from _sim import simulate_arrays

    from rotor_sim_node.model.config import preset
    from rotor_sim_node.model.modal import natural_frequencies
    arrays, fs = simulate_arrays("rub", 4)
    modal = natural_frequencies(preset("paper", "rub"), speed_hz=0.0)["torsional"][0]
    th = shaft_angle_rad(arrays["shaft_angle_deg"])
    e = estimate_torsional_frequency(arrays["torsional_rad"], fs, F_ROT, th)
    assert e.method == "ring_down"
    assert e.frequency_hz == pytest.approx(modal, rel=0.02)       # 96.8 Hz against 95.35 Hz
    assert e.high_share > 0.5


def test_no_ring_no_confident_estimate():
    rng = np.random.default_rng(1)
    th = 2 * math.pi * F_ROT * np.arange(N) / FS
    x = np.cos(th) + 0.4 * np.cos(2 * th) + 0.003 * rng.standard_normal(N)      # a crack's twist, 40 dB
    e = estimate_torsional_frequency(x, FS, F_ROT, th)
    assert e.high_share < 1e-3                                  # nothing above 2.5X but noise
    x = np.cos(8 * th)                                           # a steady tone at an order: no decay
    e = estimate_torsional_frequency(x, FS, F_ROT, th)
    # its neighbours hold rounding only (~1e-30 of its power): no parabola through them, the order itself
    assert e.method == "order_peak" and e.frequency_hz == pytest.approx(8 * F_ROT, rel=1e-12)
    x = np.cos(8 * th) + 1e-3 * rng.standard_normal(N)          # at 57 dB: neighbours at the noise floor
    e = estimate_torsional_frequency(x, FS, F_ROT, th)
    assert e.method == "order_peak" and e.frequency_hz == pytest.approx(8 * F_ROT, rel=1e-12)
