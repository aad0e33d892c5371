"""Instantaneous amplitude, phase and frequency against signals whose answer is known."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import curve_fit
from scipy.signal import chirp, hilbert

try:
    import hht_monitor_node  # noqa: F401
except ModuleNotFoundError:          # running from a checkout without an installed package
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from hht_monitor_node.hht import (
    PAD_MODES,
    analytic_signal,
    hht,
    instantaneous_amplitude,
    instantaneous_frequency,
    instantaneous_phase,
    interior_mask,
)
from hht_monitor_node.hht._analytic import mirror_pad
from hht_monitor_node.hht.hilbert import amplitude_phase_frequency

FS = 5270.4          # 360 samples per revolution at 14.64 Hz
N = 1440             # four revolutions
T = np.arange(N) / FS


def test_whole_cycle_tone_is_exact_without_padding():
    fs, n = 1000.0, 1000
    x = 2.5 * np.sin(2 * np.pi * 50.0 * np.arange(n) / fs + 0.4)        # 50 whole cycles
    z = analytic_signal(x, pad="none")
    f = instantaneous_frequency(z, fs)
    assert np.abs(f - 50.0).max() < 1e-6                               # every sample, ends included
    assert np.abs(instantaneous_amplitude(z) - 2.5).max() < 1e-9


def test_mirror_padding_is_exact_for_a_tone_with_extrema_on_samples():
    fs, n = 1000.0, 1000
    x = np.cos(2 * np.pi * 50.0 * np.arange(n) / fs)      # extrema every 10 samples
    f = instantaneous_frequency(analytic_signal(x, pad="mirror"), fs)
    assert np.abs(f - 50.0)[interior_mask(n)].max() < 1e-6


@pytest.mark.parametrize("pad", PAD_MODES)
@pytest.mark.parametrize("phase", [0.0, 0.7, 2.0])
def test_95_5_hz_tone_over_four_revolutions(pad, phase):
    x = np.sin(2 * np.pi * 95.5 * T + phase)               # 26.09 cycles: not whole
    r = hht(x, FS, pad=pad)
    k = int(np.argmax(r.energy_share))
    err = np.abs(r.frequency[k] - 95.5)[r.interior]
    assert np.median(err) < 0.2
    assert abs(r.mean_frequency[k] - 95.5) < 0.2


def test_linear_chirp():
    f0, f1 = 50.0, 250.0
    x = chirp(T, f0, T[-1], f1, method="linear")
    r = hht(x, FS)
    k = int(np.argmax(r.energy_share))
    truth = f0 + (f1 - f0) * T / T[-1]
    assert np.median(np.abs(r.frequency[k] - truth)[r.interior]) < 0.5


@pytest.mark.parametrize("fm, fc, depth", [(14.64, 95.5, 0.5), (14.64, 300.0, 0.3), (20.0, 250.0, 0.6)])
def test_modulation_recovered_from_the_imf_envelope(fm, fc, depth):
    x = (1.0 + depth * np.cos(2 * np.pi * fm * T + 0.3)) * np.sin(2 * np.pi * fc * T)
    r = hht(x, FS)
    k = int(np.argmax(r.energy_share))
    t, env = T[r.interior], r.amplitude[k, r.interior]
    spec = np.abs(np.fft.rfft((env - env.mean()) * np.hanning(env.size), 32 * env.size))
    f_guess = np.fft.rfftfreq(32 * env.size, 1.0 / FS)[np.argmax(spec)]
    p, _ = curve_fit(lambda t, a0, a1, f, ph: a0 + a1 * np.cos(2 * np.pi * f * t + ph), t, env,
                     p0=[env.mean(), 0.5 * (env.max() - env.min()), f_guess, 0.0])
    assert abs(p[2] - fm) < 0.2                            # modulation frequency, Hz
    assert abs(abs(p[1]) / p[0] - depth) < 0.03            # modulation depth
    assert abs(r.mean_frequency[k] - fc) < 0.5             # the carrier stays the IF


def test_phase_and_frequency_of_a_known_analytic_signal():
    fs = 800.0
    t = np.arange(400) / fs
    theta = 2 * np.pi * (30.0 * t + 20.0 * t ** 2)          # f(t) = 30 + 40 t
    z = 3.0 * np.exp(1j * theta)
    np.testing.assert_allclose(instantaneous_phase(z), theta - theta[0] + np.angle(z[0]), atol=1e-9)
    f = instantaneous_frequency(z, fs)
    np.testing.assert_allclose(f[1:-1], (30.0 + 40.0 * t)[1:-1], atol=1e-9)   # central differences


def test_rows_are_transformed_independently():
    x = np.vstack([np.sin(2 * np.pi * 95.5 * T), np.cos(2 * np.pi * 14.64 * T)])
    z = analytic_signal(x)
    np.testing.assert_allclose(z[1], analytic_signal(x[1]), atol=1e-12)
    assert z.shape == x.shape and np.iscomplexobj(z)


@pytest.mark.parametrize("n", [1, 2, 3, 64, 1439, 1440])
def test_unpadded_analytic_signal_is_scipys(n):
    x = np.random.default_rng(n).standard_normal((3, n))
    np.testing.assert_allclose(analytic_signal(x, pad="none"), hilbert(x, axis=-1), rtol=0, atol=1e-12)


@pytest.mark.parametrize("vertex", [37.0, 37.5, 36.6])
def test_mirror_padding_continues_a_cosine_about_its_extrema(vertex):
    """A cosine is even about each extremum: the padding is the cosine itself, before the first and after
    the last extremum, whether the vertex is on a sample (reflection about it), half-way between two
    (about the half sample) or nearer one of them (about that sample: off by the vertex's offset)."""
    n, m, period = 400, 200, 90.0
    t = np.arange(-m, n + m, dtype=float)
    x = np.cos(2 * np.pi * (t - vertex) / period)
    out = np.empty((1, n + 2 * m))
    mirror_pad(x[None, m:m + n].copy(), m, out)
    last = vertex + period * np.floor((n - 2 - vertex) / period)          # the last maximum in the window
    axis_l = np.round(2 * vertex) / 2 if abs(vertex - np.round(vertex)) > 0.25 else np.round(vertex)
    axis_r = np.round(2 * last) / 2 if abs(last - np.round(last)) > 0.25 else np.round(last)
    want_l = np.cos(2 * np.pi * (2 * axis_l - t[:m] - vertex) / period)
    want_r = np.cos(2 * np.pi * (2 * axis_r - t[m + n:] - vertex) / period)
    np.testing.assert_allclose(out[0, :m], want_l, rtol=0, atol=1e-12)
    np.testing.assert_allclose(out[0, m + n:], want_r, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(out[0, m:m + n], x[m:m + n])
    if vertex == 37.0:
        np.testing.assert_allclose(out[0], x, rtol=0, atol=1e-12)


def test_a_pad_longer_than_a_ramp_reflects_again_as_numpy_pad():
    x = np.linspace(0.0, 1.0, 7) ** 2                      # no extremum: about the end samples
    out = np.empty((1, 7 + 2 * 20))
    mirror_pad(x[None, :].copy(), 20, out)
    np.testing.assert_array_equal(out[0], np.pad(x, 20, mode="reflect"))


def test_phase_and_frequency_are_numpys_unwrap_and_gradient():
    rng = np.random.default_rng(11)
    z = np.exp(1j * np.cumsum(rng.uniform(-4.0, 4.0, (3, 500)), axis=1)) * rng.uniform(0.1, 2.0, (3, 500))
    z[0, 10] = 0.0                                         # arg 0 there, jumps on both sides
    fs = 1234.5
    theta = np.unwrap(np.angle(z), axis=-1)
    np.testing.assert_allclose(instantaneous_phase(z), theta, rtol=0, atol=1e-12)
    np.testing.assert_allclose(instantaneous_frequency(z, fs), np.gradient(theta, axis=-1) * fs / (2 * np.pi),
                               rtol=0, atol=1e-9)
    np.testing.assert_allclose(instantaneous_frequency(z[0, :1], fs), [0.0])


def test_one_pass_equals_the_three_functions():
    x = np.vstack([np.sin(2 * np.pi * 95.5 * T + 0.2), np.cos(2 * np.pi * 14.64 * T) * (1 + 0.2 * T)])
    z = analytic_signal(x)
    a, ph, f = amplitude_phase_frequency(x, FS)
    np.testing.assert_allclose(a, instantaneous_amplitude(z), rtol=0, atol=1e-12)
    np.testing.assert_allclose(ph, instantaneous_phase(z), rtol=0, atol=1e-12)
    np.testing.assert_allclose(f, instantaneous_frequency(z, FS), rtol=0, atol=1e-9)


def test_interior_mask():
    m = interior_mask(100, 10)
    assert m.sum() == 80 and not m[:10].any() and not m[90:].any() and m[10:90].all()
    assert interior_mask(N).sum() == N - 2 * 144                     # default: 10 % each end
    assert not interior_mask(10, 5).any()


@pytest.mark.parametrize("call, name", [
    (lambda: analytic_signal(np.ones(10), pad="zero"), "pad"),
    (lambda: instantaneous_frequency(np.ones(10, complex), 0.0), "fs"),
    (lambda: instantaneous_frequency(np.ones(10, complex), -1.0), "fs"),
    (lambda: instantaneous_phase(np.ones((2, 0), complex)), "z"),
    (lambda: amplitude_phase_frequency(np.ones((2, 10)), 100.0, pad_len=0), "pad_len"),
    (lambda: interior_mask(10, -1), "edge"),
    (lambda: hht(np.r_[np.ones(5), np.nan], 100.0), "signal"),
    (lambda: hht([], 100.0), "signal"),
])
def test_bad_input_names_the_argument(call, name):
    with pytest.raises(ValueError, match=name):
        call()


@pytest.mark.parametrize("scale", [1e-200, 1e-150, 1e-6, 1.0, 1e150, 1e200])
def test_the_amplitude_is_the_modulus_at_every_scale(scale):
    """The amplitude of ``re + j im`` is its modulus to one rounding at any magnitude: where the squares
    would underflow (1e-200) or overflow (1e200) too (``numpy.abs`` of the complex number, i.e. ``hypot``,
    is the independent reference); zero, inf and nan pass through as the modulus has them."""
    from hht_monitor_node.hht._analytic import polar
    rng = np.random.default_rng(11)
    re, im = scale * rng.standard_normal((2, 300)), scale * rng.standard_normal((2, 300))
    re[0, :3], im[0, :3] = (0.0, np.inf, np.nan), (0.0, 1.0, 1.0)
    amp, ph, f = (np.empty_like(re) for _ in range(3))
    polar(re, im, 1.0, amp, ph, f)
    want = np.abs(re + 1j * im)
    assert amp[0, 0] == 0.0 and amp[0, 1] == np.inf and np.isnan(amp[0, 2])
    np.testing.assert_allclose(amp[:, 3:], want[:, 3:], rtol=3e-16, atol=0)
    assert np.all(np.isfinite(amp[:, 3:])) and np.all(amp[:, 3:] > 0)


def test_a_window_of_channels_in_one_pass():
    """``hht_many`` (the monitor's channels through one Hilbert pass): each channel's IF is its known tone
    (1X = 14.64 Hz, 95.5 Hz) over the interior, a flat channel has no IMF, and every array is that
    channel's own ``hht`` (the Hilbert rows are independent); channels of two lengths are refused."""
    from hht_monitor_node.hht import hht_many
    x1 = np.cos(2 * np.pi * 14.64 * T)
    x2 = 0.5 * np.sin(2 * np.pi * 95.5 * T + 0.3)
    flat = np.full(N, 2.0)
    rs = hht_many([x1, flat, x2], FS)
    assert [r.n_imf for r in rs][1] == 0 and rs[0].n_imf >= 1 and rs[2].n_imf >= 1
    m = interior_mask(N)
    for r, f in ((rs[0], 14.64), (rs[2], 95.5)):
        k = int(np.argmax(r.energy))
        assert np.abs(r.frequency[k, m] - f).max() < 0.01 * f
    for r, x in zip(rs, (x1, flat, x2)):
        one = hht(x, FS)
        for name in ("imfs", "residue", "amplitude", "phase", "frequency", "interior"):
            np.testing.assert_array_equal(getattr(r, name), getattr(one, name))
    with pytest.raises(ValueError, match="one length"):
        hht_many([x1, x1[:-1]], FS)
