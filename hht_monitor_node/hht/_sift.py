"""Numba kernel: PyEMD's plain EMD with the S-number stop and cubic envelopes, compiled whole.

:func:`sift_emd` is ``PyEMD.EMD(spline_kind="cubic", FIXE_H=s_number,
MAX_ITERATION=max_sifts + 1).emd(s)`` step for step (PyEMD 1.10, ``EMD.py``), with
the envelopes of :mod:`._spline`:

- extrema (``_find_extrema_simple``): a sample above / below both neighbours, a
  flat run between a rise and a fall at its middle sample (rounded half to even);
  PyEMD's handling of a flat run at the ends is kept as it is (a run starting at
  the second difference or reaching the last one is skipped; one starting at the
  first compares with the last difference). Zero crossings: sign changes plus
  runs of exact zeros.
- ends (``prepare_points_simple``, ``nbsym = 2``): two extrema mirrored about the
  first / last extremum or the end sample, the same cases and corrections;
  knots at the same position are merged keeping the last.
- sifting: ``h <- h - (upper + lower) / 2`` with not-a-knot cubic envelopes on
  every sample (PyEMD's natural spline where an envelope has three knots);
  S-number stop (the numbers of extrema and zero crossings differ by at most one
  for ``s_number`` consecutive sifts, the first sift never counts), at most
  ``max_sifts`` sifts; an IMF with at most two extrema left ends the
  decomposition and is dropped; PyEMD's end test after each IMF (range of the
  residue < ``range_thr`` or its absolute sum, summed pairwise as numpy does,
  < ``total_power_thr``).

Where PyEMD would raise or take a branch this kernel does not have (fewer than three
knots, knots out of order or not spanning the window, no maximum or no minimum),
the kernel reports it and the caller runs PyEMD itself. ``tests/test_emd_kernel.py``
compares whole decompositions with PyEMD's own (scipy ``CubicSpline``) on known
signals and on the recordings' windows.

All work arrays come from one :class:`Workspace` per thread, reused across windows
of the same length: the sifting loop allocates nothing.
"""
from __future__ import annotations

import threading

import numba as nb
import numpy as np
from numba import types as nt

from ._spline import evaluate, knot_slopes, three_point

__all__ = ["sift_emd", "warmup", "OK", "FALLBACK", "FULL"]

OK, FALLBACK, FULL = 0, 1, 2          # kernel status: done; PyEMD must decide; IMF buffer full

# explicit signatures: one compiled version of each function (compiled once, then loaded from numba's cache)
F1, I1, F2, I2, i8, f8 = nt.float64[::1], nt.int64[::1], nt.float64[:, ::1], nt.int64[:, ::1], nt.int64, nt.float64
SEQ = nt.UniTuple(nt.int64, 3)                       # up to two indices: (count, first, second)


@nb.njit(i8(I1, i8, I1, i8, I1), cache=True, fastmath=False)
def _merge(a, na, p, np_, tmp):
    """Merge the sorted ``p[:np_]`` into the sorted ``a[:na]`` in place; returns the new count."""
    if np_ == 0:
        return na
    i, j, k = 0, 0, 0
    while i < na or j < np_:
        if j >= np_ or (i < na and a[i] < p[j]):
            tmp[k] = a[i]
            i += 1
        else:
            tmp[k] = p[j]
            j += 1
        k += 1
    for q in range(k):
        a[q] = tmp[q]
    return k


@nb.njit(nt.UniTuple(i8, 2)(F1, i8, i8, i8, I1, I1, I1, I1, I1, I1, I1), cache=True, fastmath=False)
def _plateaus(d, m, nmax, nmin, imax, imin, pmax, pmin, rdeb, rfin, tmp):
    """Add the middle samples of flat runs between a rise and a fall (PyEMD's rules) to the sorted
    maxima / minima; returns their new counts."""
    nr = 0
    i = 0
    while i < m:
        if d[i] == 0.0:
            j = i
            while j < m and d[j] == 0.0:
                j += 1
            rdeb[nr] = i
            rfin[nr] = j
            nr += 1
            i = j
        else:
            i += 1
    first, last = 0, nr
    if nr > 0 and rdeb[0] == 1:
        first = 1
    if last > first and rfin[last - 1] == m:
        last -= 1
    npx, npn = 0, 0
    for r in range(first, last):
        db = d[rdeb[r] - 1] if rdeb[r] >= 1 else d[m - 1]
        da = d[rfin[r]]
        sm = rdeb[r] + rfin[r]
        mid = sm // 2
        if sm % 2 == 1 and mid % 2 == 1:                  # numpy rounds x.5 to the even neighbour
            mid += 1
        if db > 0.0 and da < 0.0:
            pmax[npx] = mid
            npx += 1
        elif db < 0.0 and da > 0.0:
            pmin[npn] = mid
            npn += 1
    return _merge(imax, nmax, pmax, npx, tmp), _merge(imin, nmin, pmin, npn, tmp)


@nb.njit(nt.UniTuple(i8, 3)(F1, i8, F1, I1, I1, I1, I1, I1, I1, I1), cache=True, fastmath=False)
def extrema(x, n, d, imax, imin, pmax, pmin, rdeb, rfin, tmp):
    """Maxima ``imax``, minima ``imin`` of ``x[:n]`` and its zero crossings: (n_max, n_min, n_zero)."""
    nz = 0
    flat = False
    zrun = False
    for i in range(n - 1):
        d[i] = x[i + 1] - x[i]
        if d[i] == 0.0:
            flat = True
        if x[i] * x[i + 1] < 0.0:
            nz += 1
        if x[i] == 0.0:
            if not zrun:
                nz += 1
            zrun = True
        else:
            zrun = False
    if x[n - 1] == 0.0 and not zrun:
        nz += 1
    nmax, nmin = 0, 0
    for i in range(1, n - 1):
        d1 = d[i - 1]
        if d1 * d[i] < 0.0:
            if d1 < 0.0:
                imin[nmin] = i
                nmin += 1
            elif d1 > 0.0:
                imax[nmax] = i
                nmax += 1
    if flat:
        nmax, nmin = _plateaus(d, n - 1, nmax, nmin, imax, imin, pmax, pmin, rdeb, rfin, tmp)
    return nmax, nmin, nz


@nb.njit(SEQ(I1, i8, i8), cache=True, fastmath=False)
def _rev(a, lo, hi):
    """``a[lo:hi][::-1]`` of at most two elements as (count, first, second)."""
    c = hi - lo if hi > lo else 0
    if c == 0:
        return 0, 0, 0
    if c == 1:
        return 1, a[lo], 0
    return 2, a[hi - 1], a[hi - 2]


@nb.njit(SEQ(SEQ, I1, i8), cache=True, fastmath=False)
def _or_all(seq, a, na):
    """PyEMD's ``if not x.size: x = ind`` (an empty end set takes the one extremum there is)."""
    if seq[0] == 0:
        return (1, a[0], 0) if na == 1 else (-1, 0, 0)
    return seq


@nb.njit(i8(SEQ), cache=True, fastmath=False)
def _last(seq):
    return seq[2] if seq[0] == 2 else seq[1]


@nb.njit(nt.Tuple((SEQ, SEQ, i8, SEQ, SEQ, i8, nt.boolean))(F1, i8, I1, i8, I1, i8), cache=True, fastmath=False)
def end_points(x, n, imax, em, imin, en):
    """``prepare_points_simple`` with nbsym = 2: the mirrored maxima / minima at both ends and the
    symmetry samples, (lmax, lmin, lsym, rmax, rmin, rsym, ok)."""
    last = n - 1
    if imax[0] < imin[0]:
        if x[0] > x[imin[0]]:
            lmax, lmin, lsym = _rev(imax, 1, min(em, 3)), _rev(imin, 0, min(en, 2)), imax[0]
        else:
            lmax, lmin, lsym = _rev(imax, 0, min(em, 2)), (2, imin[0], 0), 0
    else:
        if x[0] < x[imax[0]]:
            lmax, lmin, lsym = _rev(imax, 0, min(em, 2)), _rev(imin, 1, min(en, 3)), imin[0]
        else:
            lmax, lmin, lsym = (2, imax[0], 0), _rev(imin, 0, min(en, 2)), 0
    if imax[em - 1] < imin[en - 1]:
        if x[last] < x[imax[em - 1]]:
            rmax, rmin, rsym = _rev(imax, max(em - 2, 0), em), _rev(imin, max(en - 3, 0), en - 1), imin[en - 1]
        else:
            rmax, rmin, rsym = (2, last, imax[em - 1]), _rev(imin, max(en - 2, 0), en), last
    else:
        if x[last] > x[imin[en - 1]]:
            rmax, rmin, rsym = _rev(imax, max(em - 3, 0), em - 1), _rev(imin, max(en - 2, 0), en), imax[em - 1]
        else:
            rmax, rmin, rsym = _rev(imax, max(em - 2, 0), em), (2, last, imin[en - 1]), last
    lmin, rmin, lmax, rmax = _or_all(lmin, imin, en), _or_all(rmin, imin, en), _or_all(lmax, imax, em), \
        _or_all(rmax, imax, em)
    if lmin[0] < 0 or rmin[0] < 0 or lmax[0] < 0 or rmax[0] < 0:
        return lmax, lmin, lsym, rmax, rmin, rsym, False
    if 2 * lsym - lmin[1] > 0 or 2 * lsym - lmax[1] > 0:          # a mirrored point inside the window
        if lsym == imax[0]:
            lmax = _rev(imax, 0, min(em, 2))
        else:
            lmin = _rev(imin, 0, min(en, 2))
        if lsym == 0:
            return lmax, lmin, lsym, rmax, rmin, rsym, False      # PyEMD: "Left edge BUG"
        lsym = 0
    if 2 * rsym - _last(rmin) < last or 2 * rsym - _last(rmax) < last:
        if rsym == imax[em - 1]:
            rmax = _rev(imax, max(em - 2, 0), em)
        else:
            rmin = _rev(imin, max(en - 2, 0), en)
        if rsym == last:
            return lmax, lmin, lsym, rmax, rmin, rsym, False      # PyEMD: "Right edge BUG"
        rsym = last
    return lmax, lmin, lsym, rmax, rmin, rsym, True


@nb.njit(i8(F1, F1, i8, F1, i8, SEQ), cache=True, fastmath=False)
def _put(kx, ky, k, x, sym, seq):
    for q in range(seq[0]):
        v = seq[1] if q == 0 else seq[2]
        kx[k] = 2.0 * sym - v
        ky[k] = x[v]
        k += 1
    return k


@nb.njit(nt.boolean(F1, i8, I1, i8, SEQ, i8, SEQ, i8, F1, F1, F1, F1, F1, F1, F1, F1, F1, F1, F1), cache=True, fastmath=False)
def envelope(x, n, ext, ne, lseq, lsym, rseq, rsym, t, out, kx, ky, dx, sl, s, lo, di, up, b):
    """The not-a-knot envelope through the extrema ``ext[:ne]`` and their mirror images, on every
    sample; False where PyEMD would not build it with the not-a-knot spline over the whole window."""
    k = _put(kx, ky, 0, x, lsym, lseq)
    for q in range(ne):
        kx[k] = ext[q]
        ky[k] = x[ext[q]]
        k += 1
    k = _put(kx, ky, k, x, rsym, rseq)
    w = 0
    for i in range(k):                                   # knots at one position: the last one stays
        if i + 1 < k and kx[i + 1] == kx[i]:
            continue
        kx[w] = kx[i]
        ky[w] = ky[i]
        w += 1
    if w < 3 or kx[0] > 0.0 or kx[w - 1] < n - 1:
        return False
    for i in range(w - 1):
        if not kx[i + 1] > kx[i]:
            return False
    if w == 3:
        three_point(kx, ky, t, n, out)
    else:
        knot_slopes(kx, ky, w, dx, sl, s, lo, di, up, b)
        evaluate(kx, ky, w, dx, sl, s, t, n, out)
    return True


@nb.njit(f8(F1, i8, i8), cache=True, fastmath=False)
def _block_abs_sum(a, lo, n):
    """numpy's pairwise sum of ``|a[lo:lo + n]|`` for n <= 128: eight running sums, then the rest."""
    if n < 8:
        r = 0.0
        for i in range(n):
            r += abs(a[lo + i])
        return r
    r0, r1, r2, r3 = abs(a[lo]), abs(a[lo + 1]), abs(a[lo + 2]), abs(a[lo + 3])
    r4, r5, r6, r7 = abs(a[lo + 4]), abs(a[lo + 5]), abs(a[lo + 6]), abs(a[lo + 7])
    i = 8
    while i < n - n % 8:
        j = lo + i
        r0 += abs(a[j])
        r1 += abs(a[j + 1])
        r2 += abs(a[j + 2])
        r3 += abs(a[j + 3])
        r4 += abs(a[j + 4])
        r5 += abs(a[j + 5])
        r6 += abs(a[j + 6])
        r7 += abs(a[j + 7])
        i += 8
    r = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        r += abs(a[lo + i])
        i += 1
    return r


@nb.njit(f8(F1, i8, I1, F1), cache=True, fastmath=False)
def pairwise_abs_sum(a, n, frames, vals):
    """``numpy.sum(numpy.abs(a[:n]))`` with numpy's pairwise summation (same rounding): halves (cut at a
    multiple of 8) down to blocks of 128, left + right. An explicit stack (``frames``: 3 ints per
    level, ``vals``: one float per level) instead of recursion, which numba cannot load from its cache."""
    if n <= 128:
        return _block_abs_sum(a, 0, n)
    frames[0], frames[1], frames[2] = 0, n, 0          # (start, length, halves done) per level
    sp, vp = 1, 0
    while sp > 0:
        f = 3 * (sp - 1)
        lo, m = frames[f], frames[f + 1]
        if m <= 128:
            vals[vp] = _block_abs_sum(a, lo, m)
            vp += 1
            sp -= 1
            continue
        n2 = m // 2
        n2 -= n2 % 8
        stage = frames[f + 2]
        frames[f + 2] = stage + 1
        if stage < 2:
            g = 3 * sp
            frames[g], frames[g + 1], frames[g + 2] = (lo, n2, 0) if stage == 0 else (lo + n2, m - n2, 0)
            sp += 1
        else:
            vals[vp - 2] = vals[vp - 2] + vals[vp - 1]
            vp -= 1
            sp -= 1
    return vals[0]


@nb.njit(nt.UniTuple(i8, 2)(F1, i8, i8, i8, f8, f8, F2, F2, I2), cache=True, fastmath=False)
def _emd(sig, max_imf, s_number, max_iteration, range_thr, total_power_thr, imfs, fw, iw):
    n = sig.size
    res, h, upper, lower, d, t, kx, ky = fw[0], fw[1], fw[2], fw[3], fw[4], fw[5], fw[6], fw[7]
    dx, sl, s, lo, di, up, b, vals = fw[8], fw[9], fw[10], fw[11], fw[12], fw[13], fw[14], fw[15]
    imax, imin, pmax, pmin, rdeb, rfin, tmp, frames = iw[0], iw[1], iw[2], iw[3], iw[4], iw[5], iw[6], iw[7]
    for i in range(n):
        t[i] = float(i)
        res[i] = sig[i] - 0.0
    n_imf = 0
    ext_no = -1
    finished = False
    while not finished:
        for i in range(n):
            h[i] = res[i]
        it = 0
        n_h = 0
        fresh = False                                    # extrema of h already found
        nmax, nmin, nz = 0, 0, 0
        while True:
            it += 1
            if it >= max_iteration:
                break
            if not fresh:
                nmax, nmin, nz = extrema(h, n, d, imax, imin, pmax, pmin, rdeb, rfin, tmp)
            ext_no = nmax + nmin
            if ext_no <= 2:                              # a trend: the decomposition ends
                finished = True
                break
            if nmax < 1 or nmin < 1:
                return n_imf, FALLBACK
            lmax, lmin, lsym, rmax, rmin, rsym, ok = end_points(h, n, imax, nmax, imin, nmin)
            if not ok:
                return n_imf, FALLBACK
            if not envelope(h, n, imax, nmax, lmax, lsym, rmax, rsym, t, upper, kx, ky, dx, sl, s, lo, di, up, b):
                return n_imf, FALLBACK
            if not envelope(h, n, imin, nmin, lmin, lsym, rmin, rsym, t, lower, kx, ky, dx, sl, s, lo, di, up, b):
                return n_imf, FALLBACK
            for i in range(n):
                h[i] = h[i] - 0.5 * (upper[i] + lower[i])
            nmax, nmin, nz = extrema(h, n, d, imax, imin, pmax, pmin, rdeb, rfin, tmp)
            fresh = True
            ext_no = nmax + nmin
            if it == 1:
                continue
            n_h = n_h + 1 if abs(ext_no - nz) < 2 else 0
            if n_h >= s_number:
                break
        if n_imf == imfs.shape[0]:
            return n_imf, FULL
        for i in range(n):
            imfs[n_imf, i] = h[i]
        n_imf += 1
        for i in range(n):                               # numpy's sum over axis 0: row after row
            res[i] = imfs[0, i]
        for r in range(1, n_imf):
            for i in range(n):
                res[i] += imfs[r, i]
        hi, lw = -np.inf, np.inf
        for i in range(n):
            res[i] = sig[i] - res[i]
            hi = max(hi, res[i])
            lw = min(lw, res[i])
        if hi - lw < range_thr or pairwise_abs_sum(res, n, frames, vals) < total_power_thr or n_imf == max_imf:
            finished = True
    if ext_no <= 2:
        n_imf -= 1
    return n_imf, OK


class Workspace:
    """Work arrays of the kernel for one signal length (floats, indices, the IMF rows)."""

    def __init__(self, n: int, rows: int = 16):
        self.n = n
        self.fw = np.empty((16, n + 8))
        self.iw = np.empty((8, n + 8), dtype=np.int64)
        self.imfs = np.empty((rows, n))


_local = threading.local()


def _workspace(n: int) -> Workspace:
    ws = getattr(_local, "ws", None)
    if ws is None or ws.n != n:
        ws = _local.ws = Workspace(n)
    return ws


def sift_emd(s: np.ndarray, *, max_imf: int, s_number: int, max_iteration: int, range_thr: float = 0.001,
             total_power_thr: float = 0.005) -> np.ndarray | None:
    """IMFs (n_imf, n) of the float64 signal ``s`` as PyEMD's EMD finds them with ``FIXE_H=s_number``,
    ``MAX_ITERATION=max_iteration`` and cubic envelopes; None where PyEMD has to decide (see the
    module notes). ``max_imf`` -1: all."""
    n = s.size
    if n < 4:
        return None
    ws = _workspace(n)
    while True:
        k, status = _emd(s, max_imf, s_number, max_iteration, range_thr, total_power_thr, ws.imfs, ws.fw, ws.iw)
        if status != FULL:
            break
        ws.imfs = np.empty((2 * ws.imfs.shape[0], n))
    return ws.imfs[:k].copy() if status == OK else None


def warmup() -> None:
    """Load (or compile) the kernel now, so the first window is not slow."""
    x = np.arange(64.0)
    sift_emd(np.sin(x / 3.0) + 0.5 * np.sin(x / 1.3), max_imf=-1, s_number=1, max_iteration=9)
