"""The Hilbert-Huang transform of one signal window: EMD, then Hilbert per IMF.

``hht(x, fs)`` returns an :class:`HHTResult` holding the IMFs, the residue and
each IMF's instantaneous amplitude, phase and frequency, plus the interior mask
for statistics that should skip the window ends (Huang et al. 1998)::

    x = sum_i c_i + r,   z_i = c_i + j H[c_i] = a_i exp(j theta_i),   f_i = theta_i' / (2 pi)
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._checks import check_rate, check_signal
from .emd import DEFAULT_MAX_SIFTS, DEFAULT_S_NUMBER, emd
from .hilbert import amplitude_phase_frequency, interior_mask
from .spectrum import HilbertSpectrum, hilbert_spectrum

__all__ = ["HHTResult", "hht", "hht_many", "warmup"]


@dataclass(frozen=True)
class HHTResult:
    """IMFs (k, n), residue (n,), amplitude / phase (rad) / frequency (Hz) (k, n), interior mask (n,)."""

    signal: np.ndarray
    fs: float
    imfs: np.ndarray
    residue: np.ndarray
    amplitude: np.ndarray
    phase: np.ndarray
    frequency: np.ndarray
    interior: np.ndarray

    @property
    def n_imf(self) -> int:
        return int(self.imfs.shape[0])

    @property
    def time_s(self) -> np.ndarray:
        return np.arange(self.signal.size) / self.fs

    @property
    def energy(self) -> np.ndarray:
        """Energy of each IMF, sum_t c_i(t)^2."""
        return np.einsum("ij,ij->i", self.imfs, self.imfs)

    @property
    def energy_share(self) -> np.ndarray:
        """Each IMF's share of the total IMF energy (the residue, e.g. a static sag, excluded)."""
        e = self.energy
        total = e.sum()
        return e / total if total > 0 else np.zeros_like(e)

    @property
    def interior_index(self):
        """``interior`` as a slice when it is one run of samples (as :func:`interior_mask` makes it; indexing by it
        takes the same samples without a copy), else the mask itself."""
        idx = np.flatnonzero(self.interior)
        if idx.size == 0:
            return slice(0, 0)
        return slice(int(idx[0]), int(idx[-1]) + 1) if idx[-1] - idx[0] + 1 == idx.size else self.interior

    @property
    def mean_frequency(self) -> np.ndarray:
        """Energy-weighted mean IF of each IMF over the interior, Hz: sum a^2 f / sum a^2."""
        m = self.interior_index                 # a slice (a view, no copy) when the interior is one run
        w = self.amplitude[:, m] ** 2
        f = self.frequency[:, m]
        den = w.sum(axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            out = (w * f).sum(axis=1) / den
        return np.where(den > 0, out, np.nan)

    def spectrum(self, *, f_max: float | None = None, n_freq: int = 200, time_bin: int = 1,
                 interior_only: bool = False, f_min: float = 0.0) -> HilbertSpectrum:
        """Hilbert-Huang spectrum of these IMFs, see :func:`hilbert_spectrum`."""
        return hilbert_spectrum(self.amplitude, self.frequency, self.fs, f_max=f_max, n_freq=n_freq,
                                time_bin=time_bin, mask=self.interior if interior_only else None, f_min=f_min)


def hht(signal, fs: float, *, method: str = "emd", pad: str = "mirror", edge: int | None = None,
        max_imf: int = -1, spline_kind: str = "cubic", s_number: int | None = DEFAULT_S_NUMBER,
        max_sifts: int = DEFAULT_MAX_SIFTS, fast_spline: bool = True, trials: int = 100,
        noise_width: float = 0.05, epsilon: float = 0.005, seed: int = 0, mask_freqs=None) -> HHTResult:
    """Hilbert-Huang transform of ``signal`` sampled at ``fs`` Hz.

    The decomposition options are those of :func:`~hht_monitor_node.hht.emd.emd`;
    ``pad`` is the end treatment of :func:`~hht_monitor_node.hht.hilbert.analytic_signal`
    and ``edge`` the margin (samples) of the interior mask (default 10 % of the window).
    """
    return hht_many([signal], fs, method=method, pad=pad, edge=edge, max_imf=max_imf, spline_kind=spline_kind,
                    s_number=s_number, max_sifts=max_sifts, fast_spline=fast_spline, trials=trials,
                    noise_width=noise_width, epsilon=epsilon, seed=seed, mask_freqs=mask_freqs)[0]


def hht_many(signals, fs: float, *, pad: str = "mirror", edge: int | None = None, **emd_options) -> list[HHTResult]:
    """:func:`hht` of each of ``signals`` (e.g. a window's channels, of one length), the IMFs of all of them
    through the Hilbert stage in one pass (its rows are independent: the same numbers as one call each)."""
    xs = [check_signal(x, "signal") for x in signals]
    fs = check_rate(fs, "fs")
    if len({x.size for x in xs}) > 1:
        raise ValueError(f"signals have lengths {[x.size for x in xs]}: allowed signals of one length")
    dec = [emd(x, **emd_options) for x in xs]
    out = []
    if not xs:
        return out
    n = xs[0].size
    mask = interior_mask(n, edge)
    counts = [imfs.shape[0] for imfs, _ in dec]
    if sum(counts):
        amp, ph, freq = amplitude_phase_frequency(np.concatenate([imfs for imfs, _ in dec]), fs, pad=pad)
    else:
        amp = ph = freq = np.zeros((0, n))
    start = 0
    for x, (imfs, residue), k in zip(xs, dec, counts):
        rows = slice(start, start + k)
        start += k
        out.append(HHTResult(signal=x, fs=fs, imfs=imfs, residue=residue, amplitude=amp[rows], phase=ph[rows],
                             frequency=freq[rows], interior=mask))
    return out


def warmup() -> None:
    """Load (or compile) the compiled kernels now, so the first window is not slow."""
    x = np.arange(256.0)
    hht(np.sin(x / 5.0) + 0.3 * np.sin(x / 1.7), 1.0)
