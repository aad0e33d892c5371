"""The compiled sifting (hht/_sift.py) against PyEMD itself: extrema, end mirroring, envelopes, the stop
rule and whole decompositions of known signals and of the recordings' windows. PyEMD with its own
``scipy.interpolate.CubicSpline`` envelopes (``fast_spline=False``) is the independent implementation."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from PyEMD import EMD
from PyEMD.splines import cubic_spline_3pts
from scipy.interpolate import CubicSpline

try:
    import hht_monitor_node  # noqa: F401
except ModuleNotFoundError:          # running from a checkout without an installed package
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from hht_monitor_node.hht import DEFAULT_MAX_SIFTS, DEFAULT_S_NUMBER, emd
from hht_monitor_node.hht._sift import end_points, envelope, extrema, pairwise_abs_sum, sift_emd
from hht_monitor_node.hht._spline import three_point

ROOT = Path(__file__).resolve().parents[1]
FS = 5270.4
N = 1440
T = np.arange(N) / FS


def _pyemd() -> EMD:
    return EMD(spline_kind="cubic", FIXE_H=DEFAULT_S_NUMBER, MAX_ITERATION=DEFAULT_MAX_SIFTS + 1)


def _standardised(x):
    c = x - x.mean()
    return c / np.std(c)


def _kernel_covers(x) -> bool:
    """The kernel decomposes ``x`` itself (did not hand it to PyEMD)."""
    return sift_emd(_standardised(x), max_imf=-1, s_number=DEFAULT_S_NUMBER,
                    max_iteration=DEFAULT_MAX_SIFTS + 1) is not None


def _assert_pyemds_decomposition(x):
    ref, _ = emd(x, fast_spline=False)
    imfs, _ = emd(x)
    assert imfs.shape == ref.shape
    np.testing.assert_allclose(imfs, ref, rtol=0, atol=1e-9 * np.ptp(x))


def _buffers(n):
    return np.empty(n + 8), np.empty((7, n + 8), dtype=np.int64), np.empty((9, n + 8))


def _find(x):
    d, iw, _ = _buffers(x.size)
    nmax, nmin, nz = extrema(x, x.size, d, *iw)
    return iw[0][:nmax].copy(), iw[1][:nmin].copy(), nz, iw


def _signals(seed=0):
    """Short signals with what PyEMD treats specially: flat runs (also at both ends and at the second
    sample), exact zeros, few extrema."""
    rng = np.random.default_rng(seed)
    out = [np.array([1.0, 1.0, 2.0, 1.0, 0.0, 0.0, 1.0, 1.0]),            # flat at both ends
           np.array([0.0, 1.0, 1.0, 0.0, 2.0, 2.0, 2.0, -1.0, 0.0]),      # a run starting at the second sample
           np.array([2.0, 2.0, 1.0, 3.0, 0.0, 4.0, 4.0])]
    for k in range(300):
        n = int(rng.integers(5, 120))
        t = np.arange(n)
        out.append([rng.standard_normal(n), np.round(rng.standard_normal(n) * 2) / 2,
                    np.round(5 * np.sin(t / rng.uniform(1, 30)) + 3 * np.sin(t / rng.uniform(0.3, 3))),
                    np.where(rng.random(n) < 0.3, 0.0, rng.standard_normal(n))][k % 4])
    return out


def test_extrema_and_zero_crossings_are_pyemds():
    for x in _signals():
        imax, imin, nz, _ = _find(x)
        pmax, _, pmin, _, zer = EMD._find_extrema_simple(np.arange(x.size, dtype=float), x)
        np.testing.assert_array_equal(imax, pmax.astype(int), err_msg=str(x))
        np.testing.assert_array_equal(imin, pmin.astype(int), err_msg=str(x))
        assert nz == len(zer), x


def test_envelopes_with_mirrored_ends_are_pyemds():
    """Upper and lower envelope of one sift: PyEMD's mirrored extrema (prepare_points_simple) through
    scipy's CubicSpline (its own 3-point spline for three knots) against the kernel, on every sample."""
    e = _pyemd()
    checked = 0
    for x in _signals(1):
        n = x.size
        imax, imin, _, iw = _find(x)
        if imax.size + imin.size < 3 or not imax.size or not imin.size:
            continue
        t = np.arange(n, dtype=float)
        try:
            ref_max, ref_min = e.prepare_points(t, x, t[imax], x[imax], t[imin], x[imin])
            ref = [EMD.spline_points(e, t, k)[1] for k in (ref_max, ref_min)]
            if any(r.size != n for r in ref):
                ref = None                         # PyEMD's envelope would not span the window
        except Exception:  # noqa: BLE001 - PyEMD raises where the kernel hands the signal back
            ref = None
        lmax, lmin, lsym, rmax, rmin, rsym, ok = end_points(x, n, imax, imax.size, imin, imin.size)
        ok_env = ok
        got = [np.empty(n + 8), np.empty(n + 8)]
        if ok:
            _, _, work = _buffers(n)
            ok_env = (envelope(x, n, imax, imax.size, lmax, lsym, rmax, rsym, t, got[0], *work)
                      and envelope(x, n, imin, imin.size, lmin, lsym, rmin, rsym, t, got[1], *work))
        if ref is None:
            assert not ok_env, x                    # never an envelope where PyEMD has none
            continue
        assert ok_env, x
        for g, r in zip(got, ref):
            np.testing.assert_allclose(g[:n], r, rtol=0, atol=1e-9 * max(1.0, np.abs(r).max()), err_msg=str(x))
        checked += 1
    assert checked > 250


def test_three_knot_envelope_is_the_natural_cubic_spline():
    x = np.array([-7.0, 3.0, 25.0])
    y = np.array([0.4, -1.3, 2.2])
    t = np.arange(-7.0, 26.0)
    out = np.empty(t.size)
    three_point(x, y, t, t.size, out)
    np.testing.assert_allclose(out, CubicSpline(x, y, bc_type="natural")(t), rtol=0, atol=1e-12)
    np.testing.assert_allclose(out, cubic_spline_3pts(x, y, t)[1], rtol=0, atol=1e-12)


def test_the_end_test_sums_as_numpy_does():
    rng = np.random.default_rng(4)
    frames, vals = np.empty(300, dtype=np.int64), np.empty(100)
    for n in list(range(1, 300)) + [1440, 2881, 10000]:
        a = rng.standard_normal(n) * 10.0 ** rng.uniform(-3, 3, n)
        assert pairwise_abs_sum(a, n, frames, vals) == np.sum(np.abs(a)), n       # the same rounding


def _known(name):
    th = 2 * np.pi * 14.64 * T
    rng = np.random.default_rng(3)
    return {
        "two tones": np.sin(2 * np.pi * 300.0 * T) + 0.8 * np.sin(2 * np.pi * 30.0 * T + 0.5),
        "rotor": (-2e-4 + 1e-4 * (np.cos(th) + 0.25 * np.cos(2 * th + 0.4))
                  + 3e-5 * np.exp(-30 * np.mod(T, 1 / 14.64)) * np.sin(2 * np.pi * 95.5 * T)),
        "am tone": (1 + 0.5 * np.cos(2 * np.pi * 14.64 * T)) * np.sin(2 * np.pi * 95.5 * T),
        "quantised": np.round(1e3 * (np.sin(th) + 0.3 * np.sin(2 * np.pi * 95.5 * T))) / 1e3,
        "clipped": np.clip(np.sin(2 * np.pi * 50 * T), -0.8, 0.8) + 0.1 * np.sin(th),
        "noise": rng.standard_normal(N),
        "short": np.sin(np.arange(30) / 2.0) + 0.1 * np.arange(30),
        "odd length": np.sin(np.arange(1001) / 7.0) * (1 + 0.3 * np.sin(np.arange(1001) / 100.0)),
    }[name]


@pytest.mark.parametrize("name", ["two tones", "rotor", "am tone", "quantised", "clipped", "noise", "short",
                                  "odd length"])
def test_decomposition_of_known_signals_is_pyemds(name):
    x = _known(name)
    assert _kernel_covers(x)
    _assert_pyemds_decomposition(x)


def test_two_tones_come_apart_as_with_pyemd():
    x = _known("two tones")
    imfs, _ = emd(x)
    inner = slice(N // 10, N - N // 10)
    assert np.corrcoef(imfs[0, inner], np.sin(2 * np.pi * 300.0 * T)[inner])[0, 1] > 0.99


@pytest.mark.parametrize("case", ["healthy", "crack", "rub", "crack_rub"])
def test_the_recordings_windows_decompose_as_with_pyemd(case):
    from hht_monitor_node.offline import iter_vibration
    chunks = [c for _, c, _ in iter_vibration(ROOT / "bags" / f"paper_{case}.mcap") if not isinstance(c, Exception)]
    data = np.concatenate([c.data for c in chunks])
    names = chunks[0].channels
    n_checked = 0
    for j, name in enumerate(names):
        if name == "shaft_angle":
            continue
        for w in range(data.shape[0] // N):
            x = data[w * N:(w + 1) * N, j]
            if np.std(x) <= 1e-12 * np.abs(x).max():
                continue                              # flat (the healthy rotor's torsion): no IMF at all
            assert _kernel_covers(x), (name, w)
            _assert_pyemds_decomposition(x)
            n_checked += 1
    assert n_checked >= 24


@pytest.mark.parametrize("method", ["eemd", "ceemdan"])
def test_noise_assisted_trials_run_the_kernel_with_pyemds_result(method):
    x = _known("rotor")
    a, _ = emd(x, method=method, trials=3, seed=5)
    b, _ = emd(x, method=method, trials=3, seed=5, fast_spline=False)
    assert a.shape == b.shape
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-9 * np.ptp(x))


def test_max_imf_and_sift_cap_are_pyemds():
    x = _known("rotor")
    for max_imf, sifts in ((1, 8), (2, 3), (-1, 1), (-1, 20)):
        s = _standardised(x)
        ref = EMD(spline_kind="cubic", FIXE_H=2, MAX_ITERATION=sifts + 1)
        ref.emd(s, max_imf=max_imf)
        got = sift_emd(s, max_imf=max_imf, s_number=2, max_iteration=sifts + 1)
        assert got is not None and got.shape == ref.imfs.shape
        np.testing.assert_allclose(got, ref.imfs, rtol=0, atol=1e-9 * np.ptp(s))
