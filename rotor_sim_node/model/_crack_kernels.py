"""Numba kernels of the breathing crack element (hot path of the time loop).

Python twins live in :mod:`rotor_sim_node.model.crack` (``*_py`` functions) and
``tests/test_crack.py`` checks every kernel against its twin. The tables the
kernels read are built once by :class:`rotor_sim_node.model.crack.CrackTables`.

Conventions (all kernels)
-------------------------
* ``@njit(cache=True)``, fastmath off; the ones the time loop calls (compliance sums, open fraction,
  flexibility) without numba's reference counting (``_nrt=False``: it would count every view of
  ``work`` with an atomic increment and decrement, about a tenth of a rebuild). Arguments are float64 arrays (C-contiguous),
  float64 scalars, and the open/closed mask, a 1-D ``np.bool_`` array with one
  entry per *cell* (a strip for ``breathing="front"``, a (strip, alpha-node) pair
  for ``"grid"``, cell index ``j * n_alpha + g``). No allocation: results go into
  the ``out`` arrays given; ``work`` is a scratch array of shape (4, 6, 6).
* SI units: N, m, rad. Element DOF order ``[u, v, w, thx, thy, thz] x (node 1, node 2)``
  (beam.py). "Rotating frame" = crack frame (x, y_r, z_r): crack mouth on +y_r,
  crack edge along z_r, beta = z_r (model-formulas §1.1, §1.4).
* ``theta``: angle of the crack frame from the fixed frame, radians, about +x
  (y toward z), i.e. theta = omega t + orientation (+ twist if wanted).
  Rotation R(theta) (model-formulas §2.3): per node u, thx unchanged,
  [v_r, w_r] = [[c, s], [-s, c]] [v, w], same for [thy_r, thz_r]. ``q_r = R q``,
  ``K_fixed = R^T K_r R``.
* Section resultants: ``S = (N, Vy, Vz, T, My, Mz)`` internal, tension-positive, on
  the +x face of the segment [node 1, crack], rotating frame:
  ``S = -B(x) P`` with ``P = (K_r q_r)[0:6]`` (model-formulas §1.4, §2.3 step 2). Stress
  sigma_x = N/A + My z/I - Mz y/I.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = [
    "crack_mask", "crack_compliance", "crack_delta_stiffness", "crack_stiffness", "delta_flexibility",
    "compliance_from_sums", "compliance_sums",
    "rotate_to_fixed", "rotate_vector", "crack_resultants", "open_fraction", "warmup",
]


@njit(cache=True)
def crack_mask(N, My, Mz, coef_my, coef_mz, mask):
    """Open/closed test of every cell; updates ``mask`` in place.

    A cell is open iff ``N + coef_my[j] My + coef_mz[j] Mz > 0``, which is the sign
    of K_I (model-formulas §1.4) divided by the positive factor sqrt(pi alpha) F1 / (pi R^2).
    Returns the number of cells whose state changed.
    """
    changed = 0
    for j in range(mask.shape[0]):          # branch-free: 2 multiply-adds + compare per cell
        o = N + coef_my[j] * My + coef_mz[j] * Mz > 0.0
        changed += o != mask[j]
        mask[j] = o
    return changed


@njit(cache=True, _nrt=False)
def open_fraction(mask, area_weight):
    """Open crack area fraction: sum of ``area_weight`` over the open cells."""
    f = 0.0
    for j in range(mask.shape[0]):
        if mask[j]:
            f += area_weight[j]
    return f


@njit(cache=True)
def crack_compliance(mask, ccell, C):
    """6x6 section compliance C (model-formulas §1.3) of the open cells, written into ``C``.

    ``ccell[j]`` holds the 11 independent entries of cell j, in the order of
    ``crack.C_INDEX``: NN, N-My, N-Mz, MyMy, MzMz, My-Mz, VyVy, Vy-T, VzVz, Vz-T, TT.
    """
    s0 = s1 = s2 = s3 = s4 = s5 = s6 = s7 = s8 = s9 = s10 = 0.0
    for j in range(mask.shape[0]):
        if mask[j]:
            s0 += ccell[j, 0]
            s1 += ccell[j, 1]
            s2 += ccell[j, 2]
            s3 += ccell[j, 3]
            s4 += ccell[j, 4]
            s5 += ccell[j, 5]
            s6 += ccell[j, 6]
            s7 += ccell[j, 7]
            s8 += ccell[j, 8]
            s9 += ccell[j, 9]
            s10 += ccell[j, 10]
    for i in range(6):
        for k in range(6):
            C[i, k] = 0.0
    C[0, 0] = s0
    C[0, 4] = s1
    C[4, 0] = s1
    C[0, 5] = s2
    C[5, 0] = s2
    C[4, 4] = s3
    C[5, 5] = s4
    C[4, 5] = s5
    C[5, 4] = s5
    C[1, 1] = s6
    C[1, 3] = s7
    C[3, 1] = s7
    C[2, 2] = s8
    C[2, 3] = s9
    C[3, 2] = s9
    C[3, 3] = s10


@njit(cache=True, _nrt=False)
def _btcb(C, x, out):
    """out = B(x)^T C B(x), B = I + x e4 e2^T - x e5 e1^T (0-based; model-formulas §1.3)."""
    # CB: column 2 gets + x C[:, 4], column 1 gets - x C[:, 5]
    for i in range(6):
        for k in range(6):
            out[i, k] = C[i, k]
    for i in range(6):
        out[i, 2] += x * C[i, 4]
        out[i, 1] -= x * C[i, 5]
    # B^T (CB): row 2 gets + x (CB)[4, :], row 1 gets - x (CB)[5, :]
    for k in range(6):
        out[2, k] += x * out[4, k]
        out[1, k] -= x * out[5, k]
    for i in range(6):
        for k in range(i + 1, 6):
            v = 0.5 * (out[i, k] + out[k, i])
            out[i, k] = v
            out[k, i] = v


@njit(cache=True, _nrt=False)
def delta_flexibility(x, g0, h0, work):
    """dH = G^-1 - G0^-1 and G^-1 for G = G0 + B^T C B (spec §1.5), C = the compliance in ``work[0]``.

    Writes dH into ``work[0]`` (replacing C) and G^-1 into ``work[3]``; ``work[1]``, ``work[2]``
    are scratch. dH = -G^-1 Gc G0^-1, so C = 0 (a closed crack) gives exactly 0.
    """
    C = work[0]
    Gc = work[1]
    L = work[2]
    H = work[3]
    _btcb(C, x, Gc)
    # Cholesky of G = G0 + Gc (lower, in L); one division per column (the divisions and square
    # roots are the long-latency steps of this chain), rd[k] = 1 / L[k, k]
    rd = H[0]                                   # H is written only after L^-1 is complete
    for i in range(6):
        for k in range(6):
            L[i, k] = 0.0
    for k in range(6):
        d = g0[k, k] + Gc[k, k]
        for m in range(k):
            d -= L[k, m] * L[k, m]
        d = math.sqrt(d)
        L[k, k] = d
        r = 1.0 / d
        rd[k] = r
        for i in range(k + 1, 6):
            v = g0[i, k] + Gc[i, k]
            for m in range(k):
                v -= L[i, m] * L[k, m]
            L[i, k] = v * r
    # L <- L^-1 (lower triangular, in place, column by column from the right)
    for k in range(6):
        L[k, k] = rd[k]
        for i in range(k + 1, 6):
            v = 0.0
            for m in range(k, i):
                v -= L[i, m] * L[m, k]
            L[i, k] = v * rd[i]
    # H = G^-1 = L^-T L^-1 (symmetric)
    for i in range(6):
        for k in range(i, 6):
            v = 0.0
            for m in range(k, 6):
                v += L[m, i] * L[m, k]
            H[i, k] = v
            H[k, i] = v
    # tmp = Gc H0 (into L), dH = -H tmp (into C), symmetrised
    for i in range(6):
        for k in range(6):
            v = 0.0
            for m in range(6):
                v += Gc[i, m] * h0[m, k]
            L[i, k] = v
    for i in range(6):
        for k in range(6):
            v = 0.0
            for m in range(6):
                v -= H[i, m] * L[m, k]
            C[i, k] = v
    for i in range(6):
        for k in range(i + 1, 6):
            v = 0.5 * (C[i, k] + C[k, i])
            C[i, k] = v
            C[k, i] = v


@njit(cache=True, _nrt=False)
def compliance_from_sums(s, C):
    """The 6x6 section compliance C (spec §1.3) from its 11 independent entries ``s`` (crack.C_INDEX order).

    ``s[k]`` = sum over the open cells of ``ccell[j, k]`` (as crack_compliance sums them).
    """
    for i in range(6):
        for k in range(6):
            C[i, k] = 0.0
    C[0, 0] = s[0]
    C[0, 4] = s[1]
    C[4, 0] = s[1]
    C[0, 5] = s[2]
    C[5, 0] = s[2]
    C[4, 4] = s[3]
    C[5, 5] = s[4]
    C[4, 5] = s[5]
    C[5, 4] = s[5]
    C[1, 1] = s[6]
    C[1, 3] = s[7]
    C[3, 1] = s[7]
    C[2, 2] = s[8]
    C[2, 3] = s[9]
    C[3, 2] = s[9]
    C[3, 3] = s[10]


@njit(cache=True, _nrt=False)
def compliance_sums(mask, ccell, s):
    """s[k] = sum of ccell[j, k] over the open cells (j ascending, as crack_compliance); returns their count."""
    for k in range(11):
        s[k] = 0.0
    n = 0
    for j in range(mask.shape[0]):
        if mask[j]:
            n += 1
            for k in range(11):
                s[k] += ccell[j, k]
    return n


@njit(cache=True)
def crack_delta_stiffness(mask, ccell, x, l, g0, h0, work, out):
    """Crack contribution dK_r = K_c^r - K_e (12x12, rotating frame) for ``mask``.

    G = G0 + B^T C B, and T (G^-1 - G0^-1) T^T with G^-1 - G0^-1 = -G^-1 Gc G0^-1
    (spec §1.5), so a closed crack gives exactly 0. ``g0`` = G0, ``h0`` = G0^-1,
    ``x`` crack distance from node 1, ``l`` element length.
    """
    crack_compliance(mask, ccell, work[0])
    delta_flexibility(x, g0, h0, work)
    C = work[0]
    # dK = T dH T^T, T = [I; Tl], Tl = -I + l e5 e1^T - l e4 e2^T (0-based)
    for i in range(6):
        for k in range(6):
            out[i, k] = C[i, k]
            out[6 + i, k] = -C[i, k]          # Tl dH, first the -I part
    for k in range(6):
        out[11, k] += l * C[1, k]
        out[10, k] -= l * C[2, k]
    for i in range(6):                        # (Tl dH) Tl^T into the node-2 block
        for k in range(6):
            out[6 + i, 6 + k] = -out[6 + i, k]
        out[6 + i, 11] += l * out[6 + i, 1]
        out[6 + i, 10] -= l * out[6 + i, 2]
    for i in range(6):
        for k in range(6):
            out[k, 6 + i] = out[6 + i, k]
        for k in range(i + 1, 6):
            v = 0.5 * (out[6 + i, 6 + k] + out[6 + k, 6 + i])
            out[6 + i, 6 + k] = v
            out[6 + k, 6 + i] = v


@njit(cache=True)
def crack_stiffness(mask, ccell, x, l, g0, h0, ke, work, out):
    """K_c^r = K_e + dK_r (12x12, rotating frame) for ``mask``; ``ke`` = beam.py K."""
    crack_delta_stiffness(mask, ccell, x, l, g0, h0, work, out)
    for i in range(12):
        for k in range(12):
            out[i, k] += ke[i, k]


@njit(cache=True)
def rotate_to_fixed(A, theta, out):
    """out = R(theta)^T A R(theta) for a 12x12 element matrix (``out`` may be ``A``)."""
    c = math.cos(theta)
    s = math.sin(theta)
    for i in range(12):
        for k in range(12):
            out[i, k] = A[i, k]
    for p in (1, 4, 7, 10):
        q = p + 1
        for i in range(12):             # columns: (A R)[:, p], (A R)[:, q]
            ap = out[i, p]
            aq = out[i, q]
            out[i, p] = c * ap - s * aq
            out[i, q] = s * ap + c * aq
        for k in range(12):             # rows: (R^T X)[p, :], (R^T X)[q, :]
            xp = out[p, k]
            xq = out[q, k]
            out[p, k] = c * xp - s * xq
            out[q, k] = s * xp + c * xq
    for i in range(12):
        for k in range(i + 1, 12):
            v = 0.5 * (out[i, k] + out[k, i])
            out[i, k] = v
            out[k, i] = v


@njit(cache=True)
def rotate_vector(q, theta, out):
    """out = R(theta) q: 12-vector from the fixed to the rotating frame (``out`` may be ``q``)."""
    c = math.cos(theta)
    s = math.sin(theta)
    for i in range(12):
        out[i] = q[i]
    for p in (1, 4, 7, 10):
        a = out[p]
        b = out[p + 1]
        out[p] = c * a + s * b
        out[p + 1] = -s * a + c * b


@njit(cache=True)
def crack_resultants(Kr, q_r, x, out):
    """Internal resultants S = -B(x) (Kr q_r)[0:6] = (N, Vy, Vz, T, My, Mz) into ``out``."""
    for i in range(6):
        v = 0.0
        for k in range(12):
            v += Kr[i, k] * q_r[k]
        out[i] = -v
    out[4] += x * out[2]     # My = -(P5 + x P3)
    out[5] -= x * out[1]     # Mz = -(P6 - x P2)


def warmup():
    """Compile (or load from cache) every kernel once with the real argument types."""
    n = 4
    mask = np.zeros(n, dtype=np.bool_)
    coef = np.zeros(n)
    crack_mask(0.0, 1.0, -1.0, coef, coef, mask)
    open_fraction(mask, coef)
    ccell = np.zeros((n, 11))
    work = np.zeros((4, 6, 6))
    g0 = np.eye(6)
    out = np.zeros((12, 12))
    crack_stiffness(mask, ccell, 0.5, 1.0, g0, g0, np.eye(12), work, out)
    rotate_to_fixed(out, 0.1, out)
    q = np.zeros(12)
    rotate_vector(q, 0.1, q)
    crack_resultants(out, q, 0.5, np.zeros(6))
