"""Empirical mode decomposition: a thin wrapper over PyEMD.

The signal is split into intrinsic mode functions (IMFs) and a residue
(Huang et al. 1998, Proc. R. Soc. Lond. A 454, 903-995)::

    x(t) = sum_{i=1..n} c_i(t) + r_n(t)

IMFs come out highest frequency first. The residue is computed here as
``x - imfs.sum(axis=0)``, so the decomposition is complete to rounding.

Sifting stop. PyEMD's thresholds are absolute, so the signal is centred and
scaled to unit standard deviation before sifting and the IMFs scaled back; the
result does not depend on the units (metres, radians). The default stop is the
S-number criterion (Huang et al. 2003): an IMF is accepted once the numbers of
extrema and zero crossings differ by at most one for ``s_number`` consecutive
sifts, with at most ``max_sifts`` sifts per IMF. ``s_number=None`` selects
PyEMD's Cauchy-type thresholds instead. With the S-number stop and "cubic"
envelopes (the defaults) the decomposition runs by default (``fast_spline=True``)
in a compiled twin of PyEMD's sifting (:mod:`._sift`: the same extrema, end
mirroring, stop rule and end test, the envelopes by a twin of
``scipy.interpolate.CubicSpline``, :mod:`._spline`), so the IMFs are PyEMD's to
rounding; the few windows the kernel does not cover go to PyEMD itself. See
``docs/hht.md`` for the speed and accuracy trade-off behind the defaults and for
where the time goes.

Methods: ``"emd"`` (plain, default), ``"eemd"`` (Wu & Huang 2009),
``"ceemdan"`` (Torres et al. 2011) and ``"mask"``: masked sifting (Deering & Kaiser
2005) with the ``emd`` package's ``mask_sift``, one IMF per mask frequency
``mask_freqs`` (cycles per sample, highest first); :func:`order_mask_freqs` gives masks
at fixed shaft orders between the low orders (45X, 23X, 11X, 5.7X, 2.8X, 1.4X, 0.71X),
which keep the IMFs' number and meaning the same from window to window
(``rotor-hht imf-stability``, docs/hht.md). The noise-assisted ones always run their
trials serially from one seeded generator, so a given ``seed`` gives the same
IMFs on every call (PyEMD's process-parallel EEMD would reuse one noise stream
in every worker).
"""
from __future__ import annotations

import numpy as np
from PyEMD import CEEMDAN, EEMD, EMD

from . import moments
from ._checks import check_positive_int, check_signal
from ._sift import sift_emd
from ._spline import cubic_not_a_knot

__all__ = ["emd", "METHODS", "SPLINE_KINDS", "DEFAULT_S_NUMBER", "DEFAULT_MAX_SIFTS", "MASK_ORDERS",
           "order_mask_freqs", "resolve_options"]

METHODS = ("emd", "eemd", "ceemdan", "mask")
#: shaft orders of the masks of :func:`order_mask_freqs`: between 1X, 2X, 4X ... (never on an order)
MASK_ORDERS = tuple(float(32.0 * np.sqrt(2.0) / 2.0 ** k) for k in range(7))


def order_mask_freqs(fs: float, f_rot: float) -> tuple:
    """Mask frequencies (cycles per sample) at :data:`MASK_ORDERS` of ``f_rot``, those below 0.4 fs."""
    return tuple(o * f_rot / fs for o in MASK_ORDERS if o * f_rot / fs < 0.4)


def resolve_options(options: dict | None, fs: float, f_rot: float) -> dict:
    """``options`` for :func:`hht`, with ``mask_freqs`` filled in from the shaft speed when the method is
    "mask" and no masks are given (the masks of a window follow its speed)."""
    opts = dict(options or {})
    if opts.get("method") == "mask" and opts.get("mask_freqs") is None:
        opts["mask_freqs"] = order_mask_freqs(fs, f_rot)
    return opts
SPLINE_KINDS = ("cubic", "akima", "pchip", "cubic_hermite", "slinear", "quadratic", "linear")
DEFAULT_S_NUMBER = 1
DEFAULT_MAX_SIFTS = 8


class _FastSplineEMD(EMD):
    """PyEMD's EMD, compiled: the S-number sifting with cubic envelopes by :func:`._sift.sift_emd`,
    any other "cubic" envelope by the compiled twin of CubicSpline."""

    def decompose(self, S: np.ndarray, max_imf: int = -1) -> np.ndarray:
        """The IMFs of ``PyEMD.EMD.emd(S, max_imf=max_imf)`` without the residue row (``self.imfs``;
        ``self.residue`` as PyEMD sets it)."""
        out = None
        if (self.spline_kind == "cubic" and self.FIXE == 0 and self.FIXE_H > 0 and self.nbsym == 2
                and self.extrema_detection == "simple" and S.dtype == np.float64 and S.ndim == 1):
            out = sift_emd(np.ascontiguousarray(S), max_imf=max_imf, s_number=self.FIXE_H,
                           max_iteration=self.MAX_ITERATION, range_thr=self.range_thr,
                           total_power_thr=self.total_power_thr)
        if out is None:
            super().emd(S, None, max_imf=max_imf)
        else:
            self.imfs, self.residue = out, S - np.sum(out, axis=0)
        return self.imfs

    def emd(self, S, T=None, max_imf: int = -1):
        """``PyEMD.EMD.emd``: the IMFs, and the residue as a last row unless it is zero (what EEMD and
        CEEMDAN call per trial)."""
        S = np.asarray(S)
        if T is not None and len(T) != len(S):
            return super().emd(S, T, max_imf=max_imf)
        imfs = self.decompose(S, max_imf)
        return imfs if np.allclose(self.residue, 0) else np.vstack((imfs, self.residue))

    def spline_points(self, T, extrema):
        if self.spline_kind == "cubic" and extrema.shape[1] > 3:
            t = T[(T >= extrema[0, 0]) & (T <= extrema[0, -1])]
            return t, cubic_not_a_knot(np.ascontiguousarray(extrema[0], dtype=np.float64),
                                       np.ascontiguousarray(extrema[1], dtype=np.float64), t)
        return super().spline_points(T, extrema)


def _pyemd(spline_kind: str, s_number, max_sifts: int, fast_spline: bool) -> EMD:
    # PyEMD counts the first pass as iteration 1 and stops when the count reaches
    # MAX_ITERATION, so max_sifts sifts need MAX_ITERATION = max_sifts + 1.
    kwargs = {"MAX_ITERATION": max_sifts + 1}
    if s_number is not None:
        kwargs["FIXE_H"] = s_number
    cls = _FastSplineEMD if fast_spline else EMD
    return cls(spline_kind=spline_kind, **kwargs)


def emd(signal, *, method: str = "emd", max_imf: int = -1, spline_kind: str = "cubic",
        s_number: int | None = DEFAULT_S_NUMBER, max_sifts: int = DEFAULT_MAX_SIFTS,
        fast_spline: bool = True, trials: int = 100, noise_width: float = 0.05, epsilon: float = 0.005,
        seed: int = 0, mask_freqs=None) -> tuple[np.ndarray, np.ndarray]:
    """Decompose ``signal`` into IMFs and a residue.

    Parameters
    ----------
    signal : array_like, 1-D, finite
    method : {"emd", "eemd", "ceemdan", "mask"}
    max_imf : int
        At most this many IMFs (-1: as many as the signal holds).
    spline_kind : str
        Envelope interpolation passed to PyEMD (``SPLINE_KINDS``).
    s_number : int or None
        S-number stop (PyEMD ``FIXE_H``); None uses PyEMD's threshold tests.
    max_sifts : int
        Upper bound on sifts per IMF.
    fast_spline : bool
        Evaluate the "cubic" envelopes with the compiled twin of
        ``scipy.interpolate.CubicSpline`` (same values, without building a
        spline object per call); False runs PyEMD's own scipy call.
    trials, noise_width, epsilon, seed
        Ensemble size, EEMD noise (fraction of the signal range), CEEMDAN noise
        scale and the noise seed; ignored by plain EMD.
    mask_freqs : sequence of float, optional
        ``"mask"`` only (required): the mask frequencies in cycles per sample, in (0, 0.5),
        highest first (:func:`order_mask_freqs`).

    Returns
    -------
    imfs : ndarray, shape (n_imf, n)
        Highest frequency first; ``n_imf`` may be 0 (constant signal).
    residue : ndarray, shape (n,)
        ``signal - imfs.sum(axis=0)``.
    """
    x = check_signal(signal, "signal")
    if method not in METHODS:
        raise ValueError(f"method = {method!r} is invalid: allowed one of {', '.join(METHODS)}")
    if method == "mask":
        mf = np.asarray(mask_freqs if mask_freqs is not None else [], dtype=np.float64)
        if mf.ndim != 1 or mf.size == 0 or not np.all((mf > 0) & (mf < 0.5)) or np.any(np.diff(mf) >= 0):
            raise ValueError(f"mask_freqs = {mask_freqs!r} is invalid: allowed decreasing frequencies in "
                             "(0, 0.5) cycles per sample (method 'mask'; order_mask_freqs(fs, f_rot))")
    if spline_kind not in SPLINE_KINDS:
        raise ValueError(f"spline_kind = {spline_kind!r} is invalid: allowed one of {', '.join(SPLINE_KINDS)}")
    if isinstance(max_imf, bool) or not isinstance(max_imf, (int, np.integer)) or (max_imf < 1 and max_imf != -1):
        raise ValueError(f"max_imf = {max_imf!r} is invalid: allowed -1 (all) or an integer >= 1")
    if s_number is not None:
        check_positive_int(s_number, "s_number")
    check_positive_int(max_sifts, "max_sifts")
    check_positive_int(trials, "trials")
    for name, v in (("noise_width", noise_width), ("epsilon", epsilon)):
        if not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
            raise ValueError(f"{name} = {v!r} is invalid: allowed a finite number > 0")

    n = x.size
    centre = moments.mean(x)
    scale = moments.std(x - centre)
    if n < 4 or scale <= 1e-12 * max(1.0, abs(centre)):
        return np.zeros((0, n)), x.copy()      # nothing oscillates: all residue
    s = (x - centre) / scale

    base = _pyemd(spline_kind, s_number, max_sifts, bool(fast_spline))
    t = np.arange(n, dtype=np.float64)
    if method == "emd":
        if fast_spline:
            imfs = base.decompose(s, max_imf)
        else:
            base.emd(s, t, max_imf=max_imf)
            imfs, _ = base.get_imfs_and_residue()
    elif method == "mask":
        import emd as emd_pkg
        imfs = np.asarray(emd_pkg.sift.mask_sift(s, mask_freqs=mf, max_imfs=mf.size, verbose="CRITICAL")).T
    elif method == "eemd":
        ens = EEMD(trials=trials, noise_width=noise_width, ext_EMD=base, parallel=False, separate_trends=True)
        ens.noise_seed(seed)
        imfs = ens.eemd(s, t, max_imf=max_imf)[:-1]   # the last row is the mean trend
    else:
        ens = CEEMDAN(trials=trials, epsilon=epsilon, ext_EMD=base, parallel=False)
        ens.noise_seed(seed)
        comps = ens.ceemdan(s, t, max_imf=max_imf)
        imfs = comps[:-1]                       # CEEMDAN appends its residue row
    imfs = np.asarray(imfs, dtype=np.float64).reshape(-1, n) * scale
    return imfs, x - imfs.sum(axis=0)
