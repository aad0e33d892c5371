"""Numba kernels of the breathing crack inside the time loop: the pseudo-force and the mask re-test.

Used by every integrator through ``_kernels.local_forces`` (``crack_force`` is inlined into the
step). The crack's state is a :class:`CrackState` (arrays and the scalar record :data:`CRACK`), built
by :func:`crack_state`. The crack element's algebra (compliance, stiffness, flexibility) is in
``_crack_kernels`` with its Python twins in ``crack``.
"""
from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit

from ._crack_kernels import compliance_from_sums, compliance_sums, delta_flexibility, open_fraction
from ._lanes import lane_dot12
from ._records import new_record, record_array, record_dtype

__all__ = ["CRACK", "BLOCK", "CrackState", "crack_state", "no_crack", "copy_crack", "crack_force",
           "resultant_rows", "fill_lanes", "CELLS_PER_BLOCK", "RESUM_EVERY"]

#: the crack's scalars: the orientation (cos, sin) of the crack frame at shaft angle 0, the crack's
#: distance x from node 1 (m), the open area fraction, the global margin about the resultants
#: (n0, my0, mz0) of the last mask test and the cell ``jstar`` tested exactly every step (see
#: _crack_retest), counters of the re-tests and of the mask changes, and the open cells' count
#: ``n_open`` kept with the running compliance sums (``sums_valid`` False: sum afresh at the next change)
CRACK = record_dtype(cos_orient="f8", sin_orient="f8", x="f8", open="f8", margin="f8", n0="f8", my0="f8",
                     mz0="f8", jstar="i8", tests="i8", changes="i8", n_open="i8", sums_valid="?")
#: a block of CELLS_PER_BLOCK cells: its reference resultants (n, my, mz), smallest and second smallest
#: margin m1, m2, and the cell j1 of the smallest
BLOCK = record_dtype(n="f8", my="f8", mz="f8", m1="f8", m2="f8", j1="i8")
CELLS_PER_BLOCK = 16
RESUM_EVERY = 256

#: The breathing crack's state. ``p``: the CRACK record as a 1-element array (``p[0].open``); ``rows`` (3 x 6): the rows (N, My, Mz) of
#: -B(x) G^-1 (resultant_rows); ``dh`` (6 x 6): dH = G^-1 - G0^-1; per cell (nc): ``coef_my``,
#: ``coef_mz`` (the K_I sign test), ``area_weight``, ``margin_weight`` = 1 / (1 + |coef_my| + |coef_mz|),
#: ``ccell`` (nc x 11, compliance entries, crack.C_INDEX order), ``mask`` (open cells, np.bool_);
#: ``g0``, ``h0`` = G0, G0^-1; ``work`` (4 x 6 x 6) scratch; ``sums`` (11): the open cells' ccell sums;
#: ``blocks``: BLOCK records; ``lanes`` (72): ``rows`` and ``dh`` by column as crack_force reads them
#: (fill_lanes).
CrackState = namedtuple("CrackState", "p rows dh coef_my coef_mz area_weight margin_weight ccell mask g0 h0 "
                                      "work sums blocks lanes")


def crack_state(tables, orientation_rad: float) -> CrackState:
    """The state of a closed crack from its tables (crack.CrackTables): G = G0, dH = 0, every block
    tested at the first step."""
    t = tables
    f = np.float64
    nb = -(-t.n_cells // CELLS_PER_BLOCK)
    blocks = np.zeros(nb, dtype=BLOCK)
    blocks["m1"] = -1.0
    rows = np.zeros((3, 6))
    resultant_rows(t.h0, t.x, rows)
    dh = np.zeros((6, 6))
    lanes = np.zeros(72)
    fill_lanes(rows, dh, lanes)
    return CrackState(
        p=record_array(new_record(CRACK, cos_orient=math.cos(orientation_rad), sin_orient=math.sin(orientation_rad),
                                  x=t.x, margin=-1.0)),
        rows=rows, dh=dh, coef_my=np.array(t.coef_my, dtype=f), coef_mz=np.array(t.coef_mz, dtype=f),
        area_weight=np.array(t.area_weight, dtype=f),
        margin_weight=1.0 / (1.0 + np.abs(t.coef_my) + np.abs(t.coef_mz)),
        ccell=np.array(t.ccell, dtype=f, order="C"), mask=t.closed_mask(), g0=np.array(t.g0, dtype=f),
        h0=np.array(t.h0, dtype=f), work=np.zeros((4, 6, 6)), sums=np.zeros(11), blocks=blocks, lanes=lanes)


def no_crack() -> CrackState:
    """A placeholder of the kernels' types for a rotor without a crack (never read)."""
    z1 = np.zeros(1)
    return CrackState(p=record_array(new_record(CRACK)), rows=np.zeros((3, 6)), dh=np.zeros((6, 6)), coef_my=z1, coef_mz=z1,
                      area_weight=z1, margin_weight=z1, ccell=np.zeros((1, 11)), mask=np.zeros(1, dtype=np.bool_),
                      g0=np.eye(6), h0=np.eye(6), work=np.zeros((4, 6, 6)), sums=np.zeros(11),
                      blocks=np.zeros(1, dtype=BLOCK), lanes=np.zeros(72))


def copy_crack(dst: CrackState, src: CrackState) -> None:
    """Carry the open cells and the stiffness (G^-1 rows, dH, open fraction) from src into dst; dst
    re-tests its mask at the next step."""
    dst.mask[:] = src.mask
    dst.rows[:] = src.rows
    dst.dh[:] = src.dh
    dst.lanes[:] = src.lanes
    dst.p[0].open = src.p[0].open
    dst.p[0].margin = -1.0


@njit(cache=True, error_model="numpy", _nrt=False)
def resultant_rows(gi, x, out):
    """out (3 x 6) = the rows of (N, My, Mz) = -B(x) G^-1 delta: -G^-1_0, -(G^-1_4 + x G^-1_2),
    -(G^-1_5 - x G^-1_1) (spec §1.4; S = -B(x) P, P = G^-1 delta). ``gi`` = G^-1 (6 x 6)."""
    for j in range(6):
        out[0, j] = -gi[0, j]
        out[1, j] = -(gi[4, j] + x * gi[2, j])
        out[2, j] = -(gi[5, j] - x * gi[1, j])


@njit(cache=True, error_model="numpy", _nrt=False)
def fill_lanes(rows, dh, lanes):
    """lanes[12 j + r] = column j of the 12 rows [N, My, Mz (rows), 0, dH_0 .. dH_5, 0, 0] that crack_force
    multiplies by the deformations (_lanes.lane_dot12)."""
    for j in range(6):
        for a in range(3):
            lanes[12 * j + a] = rows[a, j]
        lanes[12 * j + 3] = 0.0
        for i in range(6):
            lanes[12 * j + 4 + i] = dh[i, j]
        lanes[12 * j + 10] = 0.0
        lanes[12 * j + 11] = 0.0


@njit(cache=True, inline="always", error_model="numpy")
def crack_force(c0, s0, ql, fl, cr):
    """Breathing-crack pseudo-force -(K_c(t) - K_e) q_e in deformation coordinates (spec §1.5, §2.3).

    K_c - K_e = R^T T (G^-1 - G0^-1) T^T R and R commutes with T, so with the
    element deformations delta = T^T q_e (ql[2:8]) the force is
    T R6^T (-dH) R6 delta, dH = G^-1 - G0^-1 (6 x 6), R6 the rotation of (v, w)
    and (thy, thz) into the crack frame at angle wt + orientation. The node-1 end
    forces are P = G^-1 R6 delta and the internal resultants -B(x) P decide the
    open cells (_crack_kernels.crack_mask): their rows N, My, Mz are kept as the
    3 x 6 matrix ``cr.rows`` = -[G^-1_0; G^-1_4 + x G^-1_2; G^-1_5 - x G^-1_1] (resultant_rows). The
    mask is re-tested only when the cell nearest its flip (``cr.p.jstar``) changes sign, tested exactly
    each step, or (N, My, Mz) moved since the last test by at least the margin of every other
    cell (an exact bound: no other cell can flip inside it); dH and the rows are rebuilt
    (_crack_kernels.delta_flexibility) only when the mask changes.

    ``cr``: the CrackState. Returns the open-area fraction.
    """
    p = cr.p[0]
    c = c0 * p.cos_orient - s0 * p.sin_orient
    s = s0 * p.cos_orient + c0 * p.sin_orient
    d0 = ql[2]
    d1 = c * ql[3] + s * ql[4]
    d2 = -s * ql[3] + c * ql[4]
    d3 = ql[5]
    d4 = c * ql[6] + s * ql[7]
    d5 = -s * ql[6] + c * ql[7]
    # (N, My, Mz) = rows R6 delta (resultant_rows) and dH R6 delta, each row's sum r_0 d0 + r_1 d1 + ...
    # left to right, three vectors of four rows at once (cr.lanes, fill_lanes)
    v = lane_dot12(cr.lanes, d0, d1, d2, d3, d4, d5)
    N = v[0]
    My = v[1]
    Mz = v[2]
    moved = max(abs(N - p.n0), max(abs(My - p.my0), abs(Mz - p.mz0)))
    js = p.jstar               # the cell nearest its flip: tested exactly, every step
    vs = N + cr.coef_my[js] * My + cr.coef_mz[js] * Mz
    if not (moved < p.margin) or (vs > 0.0) != cr.mask[js]:
        _crack_retest(N, My, Mz, cr)
        v = lane_dot12(cr.lanes, d0, d1, d2, d3, d4, d5)     # dH of the new mask
    f0 = -v[4]
    f1 = -v[5]
    f2 = -v[6]
    f3 = -v[7]
    f4 = -v[8]
    f5 = -v[9]
    fl[2] += f0
    fl[3] += c * f1 - s * f2
    fl[4] += s * f1 + c * f2
    fl[5] += f3
    fl[6] += c * f4 - s * f5
    fl[7] += s * f4 + c * f5
    return p.open


@njit(cache=True, inline="always", error_model="numpy")
def _crack_retest(N, My, Mz, cr):
    """Re-test the open cells at resultants (N, My, Mz); rebuild G^-1 and dH if any cell flipped.

    The open cells' compliance entries (11 sums, ``cr.sums``), count and open area are kept as running
    sums, updated by each flipped cell, so a rebuild costs the 6 x 6 algebra only
    (_crack_kernels.delta_flexibility); they are summed afresh at the first change, when the
    crack is closed again and every RESUM_EVERY changes.

    The cells are grouped in blocks of CELLS_PER_BLOCK, each with its own reference
    resultants S_b, its smallest margin m1_b (cell j1_b) and second smallest m2_b, the margin of
    cell j being |val_j| / (1 + |coef_my_j| + |coef_mz_j|), val_j = N + coef_my_j My + coef_mz_j Mz:
    while |S - S_b|_inf < m_b no cell of block b can change sign (|d val_j| <= |dS|_inf
    (1 + |coef_my_j| + |coef_mz_j|)). Only blocks past their margin are rescanned (a flip of the
    cell tested exactly implies its block is past its margin). Of the rests m - |S - S_b|_inf over all cells the
    smallest names the cell tested exactly from now on (``p.jstar``) and the smallest of the
    others is the global margin (``p.margin``, about ``p.n0, p.my0, p.mz0``): the per-step test in
    crack_force then implies every cell's (as an exact sign test or through the bound), so the
    mask changes at exactly the same steps as if every cell were tested every step, with about
    one re-test per flip instead of eight.
    """
    p = cr.p[0]
    mask = cr.mask
    nc = mask.shape[0]
    p.tests += 1
    nb = (nc + CELLS_PER_BLOCK - 1) // CELLS_PER_BLOCK
    changed = 0
    g1 = 1e300            # the smallest rest over all cells, and its cell
    gj = 0
    g2 = 1e300            # the smallest rest over all other cells
    for b in range(nb):
        blk = cr.blocks[b]
        moved = max(abs(N - blk.n), max(abs(My - blk.my), abs(Mz - blk.mz)))
        if not (moved < blk.m1):
            m1 = 1e300
            m2 = 1e300
            j1 = b * CELLS_PER_BLOCK
            for j in range(b * CELLS_PER_BLOCK, min(nc, (b + 1) * CELLS_PER_BLOCK)):
                val = N + cr.coef_my[j] * My + cr.coef_mz[j] * Mz     # as _crack_kernels.crack_mask
                op = val > 0.0
                if op != mask[j]:
                    mask[j] = op
                    changed += 1
                    sg = 1.0 if op else -1.0        # the running sums follow the flip
                    for q in range(11):
                        cr.sums[q] += sg * cr.ccell[j, q]
                    p.open += sg * cr.area_weight[j]
                    p.n_open += 1 if op else -1
                m = abs(val) * cr.margin_weight[j]
                if m < m1:
                    m2 = m1
                    m1 = m
                    j1 = j
                elif m < m2:
                    m2 = m
            blk.n = N
            blk.my = My
            blk.mz = Mz
            blk.m1 = m1
            blk.m2 = m2
            blk.j1 = j1
            moved = 0.0
        r1 = blk.m1 - moved
        if r1 < g1:
            g2 = min(g2, min(g1, blk.m2 - moved))
            g1 = r1
            gj = blk.j1
        else:
            g2 = min(g2, r1)
    p.margin = g2
    p.jstar = gj
    p.n0 = N
    p.my0 = My
    p.mz0 = Mz
    if changed > 0:
        p.changes += 1
        if not p.sums_valid or p.n_open <= 0 or p.changes % RESUM_EVERY == 0:
            # exact sums: at the first change (fresh or copied state), whenever the crack is closed
            # again (then exactly 0), and every RESUM_EVERY changes (bounds the round-off drift)
            p.n_open = compliance_sums(mask, cr.ccell, cr.sums)
            p.open = open_fraction(mask, cr.area_weight)
            p.sums_valid = True
        work = cr.work
        compliance_from_sums(cr.sums, work[0])
        delta_flexibility(p.x, cr.g0, cr.h0, work)
        for i in range(6):
            for j in range(6):
                cr.dh[i, j] = work[0, i, j]
        resultant_rows(work[3], p.x, cr.rows)
        fill_lanes(cr.rows, cr.dh, cr.lanes)
