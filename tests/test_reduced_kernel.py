"""The reduced model's speed-ups change no result: modes per block, vector sums, crack re-test.

* the modes computed block by block are eigenpairs of the whole first-order system, the same
  eigenvalues as its direct eigen-solution, and exactly zero on the other blocks;
* a four-lane vector sum (_lanes) equals the scalar loop bit for bit, and so does the product by
  blocks of rows that skips the zero terms, and the crack's twelve six-term sums;
* the crack's exact nearest-cell test changes the mask at the same steps as a test of every cell
  at every step (an independent Python replay of the resultants).
"""
import math

import numpy as np
import pytest
import scipy.linalg as sla
from numba import njit

from rotor_sim_node.model._lanes import BLOCK_LANES, lane_block_into, lane_dot12, lane_sum, lane_sum1
from rotor_sim_node.model.assembly import assemble
from rotor_sim_node.model.config import preset
from rotor_sim_node.model.modal_blocks import coordinate_blocks, dof_blocks, state_modes
from rotor_sim_node.model.newmark import LocalForces, make_integrator


def _state_matrix(M, K, D):
    n = M.shape[0]
    Minv = np.linalg.inv(M)
    H = np.zeros((2 * n, 2 * n))
    H[:n, n:] = np.eye(n)
    H[n:, :n] = -Minv @ K
    H[n:, n:] = -Minv @ D
    return H


def test_block_modes_are_the_modes_of_the_whole_system():
    cfg = preset("paper", "crack_rub")
    s = assemble(cfg)
    D = s.damping_matrix(2 * math.pi * cfg.speed_hz)
    blk = dof_blocks(s.free)
    lam, X, Xinv, mode_block, used = state_modes(s.M, s.K, D, blk)
    assert np.array_equal(used, blk)                       # the FE rotor decouples the three blocks
    H = _state_matrix(s.M, s.K, D)
    assert np.abs(H @ X - X * lam).max() < 1e-9 * np.abs(lam).max() * np.abs(X).max()
    # inverse to round-off: |X X^-1 - I| within 10 eps cond(X) (cond ~3e7 at the preset's light damping,
    # where forward and backward modes are nearly parallel: 1e-8, 1e-9 at 2 % damping)
    assert np.abs(X @ Xinv - np.eye(2 * s.n)).max() < 10 * np.finfo(float).eps * np.linalg.cond(X)
    direct = np.sort_complex(sla.eigvals(H))
    assert np.allclose(np.sort_complex(lam), direct, rtol=1e-9, atol=1e-9 * np.abs(direct).max())
    n = s.n
    rows_blk = np.concatenate([blk, blk])
    for k in range(2 * n):                                 # each mode lives on its block only
        assert not np.any(X[rows_blk != mode_block[k], k])
    lf = LocalForces(s)
    cb = coordinate_blocks(lf.Lambda, blk)
    assert list(cb) == [0, 0, 2, 0, 0, 1, 0, 0, 1]         # disc v, w; crack u, v, w, thx, thy, thz; disc thx


def test_coupled_matrices_fall_back_to_one_block():
    cfg = preset("paper", "healthy")
    s = assemble(cfg)
    D = s.damping_matrix(2 * math.pi * cfg.speed_hz).copy()
    blk = dof_blocks(s.free)
    i, j = np.nonzero(blk[:, None] != blk[None, :])
    D[i[0], j[0]] += 1e-3 * np.abs(D).max()                # a damping term that couples two blocks
    _, _, _, mode_block, used = state_modes(s.M, s.K, D, blk)
    assert not np.any(used) and not np.any(mode_block)


def test_reduced_model_keeps_the_lowest_modes_per_block():
    cfg = preset("paper", "crack_rub")
    integ = make_integrator(cfg, "reduced")
    s = integ.sys
    lam = sla.eigvals(_state_matrix(s.M, s.K, s.damping_matrix(integ.w)))
    lowest = sorted((z for z in lam if z.imag >= 0), key=abs)[:12]
    assert np.allclose(sorted(np.abs(integ.lam)), [abs(z) for z in lowest], rtol=1e-9)
    # ordered by block: 10 bending (43.9 Hz ... 2 kHz), then the torsional 95.4 Hz, the axial 968 Hz
    assert integ.mode_blocks.tolist() == [0] * 10 + [1, 2]
    f = np.abs(integ.lam) / (2 * np.pi)
    assert f[10] == pytest.approx(95.35, abs=0.05) and f[0] == pytest.approx(43.9, abs=0.1)


@njit
def _scalar(init, cx, cy, u, v, base, lo, hi):
    out = np.empty(4)
    for q in range(4):
        a = init[q]
        for m in range(lo, hi):
            a += cx[base + 4 * m + q] * u[m] - cy[base + 4 * m + q] * v[m]
        out[q] = a
    return out


@njit
def _scalar1(init, cx, u, base, lo, hi):
    out = np.empty(4)
    for q in range(4):
        a = init[q]
        for m in range(lo, hi):
            a += cx[base + 4 * m + q] * u[m]
        out[q] = a
    return out


@njit
def _lanes(init, cx, cy, u, v, base, lo, hi):
    a = lane_sum(init, 0, cx, cy, u, v, base, np.uint64(lo), np.uint64(hi))
    b = lane_sum1(init, 0, cx, u, base, np.uint64(lo), np.uint64(hi))
    return np.array(a), np.array(b)


def test_lane_sums_equal_the_scalar_loop_bitwise():
    rng = np.random.default_rng(7)
    nt = 13
    cx, cy = rng.normal(size=8 + 4 * nt), rng.normal(size=8 + 4 * nt) * 1e-3
    u, v = rng.normal(size=nt) * 1e5, rng.normal(size=nt)
    init = rng.normal(size=4)
    for lo, hi, base in ((0, nt, 0), (3, 11, 8), (5, 5, 0)):
        a, b = _lanes(init, cx, cy, u, v, base, lo, hi)
        assert np.array_equal(a, _scalar(init, cx, cy, u, v, base, lo, hi))
        assert np.array_equal(b, _scalar1(init, cx, u, base, lo, hi))
    assert np.array_equal(_lanes(init, cx, cy, u, v, 0, 5, 5)[0], init)     # no terms: the start values


@njit
def _block(cx, u, nb):
    out = np.full(4 * BLOCK_LANES * nb, np.nan)
    for k in range(nb):
        lane_block_into(out, k, cx, u, u.shape[0])
    return out


def test_block_product_equals_the_scalar_loop_bitwise():
    """rows of P u from +0, term by term in order (the reduced step's h = P f before the blocks): equal bit
    for bit, with zero, signed-zero and tiny terms in u and a NaN that must propagate."""
    rng = np.random.default_rng(11)
    w, n, nb = 4 * BLOCK_LANES, 9, 2
    P = rng.normal(size=(nb * w, n)) * 10.0 ** rng.integers(-12, 3, size=(nb * w, n))
    P[:, 4] = 0.0
    P[3, :] = -0.0
    cx = np.ascontiguousarray(P.reshape(nb, w, n).transpose(0, 2, 1)).ravel()    # [block, term, row]
    for u in (rng.normal(size=n), np.array([1.0, 0.0, -0.0, 2.0, 5.0, 0.0, 1e-300, -3.0, 0.0]),
              np.zeros(n), np.array([0.0, 1.0, np.nan, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0])):
        ref = np.zeros(nb * w)
        for r in range(nb * w):                     # the straightforward loop the kernel replaced
            for m in range(n):
                if u[m] != 0.0:
                    ref[r] += P[r, m] * u[m]
        got = _block(cx, u, nb)
        assert np.array_equal(got, ref, equal_nan=True)
        assert np.array_equal(np.signbit(got), np.signbit(ref))


@njit
def _dot12(cx, d):
    return np.array(lane_dot12(cx, d[0], d[1], d[2], d[3], d[4], d[5]))


def test_twelve_sums_equal_the_written_out_expression_bitwise():
    """r_0 d0 + r_1 d1 + ... + r_5 d5 left to right per row (the crack force's expression), signed zeros kept."""
    rng = np.random.default_rng(5)
    R = rng.normal(size=(12, 6)) * 10.0 ** rng.integers(-9, 9, size=(12, 6))
    R[3] = -0.0
    R[5, 0] = 0.0
    cx = np.ascontiguousarray(R.T).ravel()                  # [term, row]
    for d in (rng.normal(size=6) * 1e-5, np.array([-0.0, 0.0, -0.0, 0.0, -0.0, 0.0])):
        ref = np.array([R[r, 0] * d[0] + R[r, 1] * d[1] + R[r, 2] * d[2] + R[r, 3] * d[3] + R[r, 4] * d[4]
                        + R[r, 5] * d[5] for r in range(12)])
        got = _dot12(cx, d)
        assert np.array_equal(got, ref)
        assert np.array_equal(np.signbit(got), np.signbit(ref))


def test_crack_mask_is_the_test_of_every_cell_at_every_step():
    """One step per sample: after every step the kernel's mask equals the sign test of every cell at
    that step's resultants, replayed here in Python with the kernel's operations (so the exact
    nearest-cell test and the bound for the others skip no flip and invent none; how many re-tests
    it saves is a matter for the benchmark)."""
    cfg = preset("paper", "crack").replace(**{"integration.warmup_revolutions": 0.0,
                                              "integration.steps_per_degree": 1})
    integ = make_integrator(cfg, "reduced")
    lf = integ.lf
    t = lf.tables
    cdt, sdt = math.cos(integ.w * integ.dt), math.sin(integ.w * integ.dt)
    flips = 0
    for _ in range(720):                                   # two revolutions
        S = lf.crack.rows.copy()                           # rows N, My, Mz this step uses
        before = lf.mask.copy()
        t0 = integ.t
        integ.advance(1)
        c0, s0 = math.cos(integ.w * t0), math.sin(integ.w * t0)
        c, s = c0 * cdt - s0 * sdt, s0 * cdt + c0 * sdt    # the kernel's shaft angle at t_{n+1}
        q = lf.ql
        d = [q[2], c * q[3] + s * q[4], -s * q[3] + c * q[4], q[5], c * q[6] + s * q[7], -s * q[6] + c * q[7]]
        N, My, Mz = (sum((S[r, j] * d[j] for j in range(1, 6)), S[r, 0] * d[0]) for r in range(3))
        want = N + t.coef_my * My + t.coef_mz * Mz > 0.0
        assert np.array_equal(lf.mask, want)
        flips += int(np.count_nonzero(lf.mask != before))
    assert flips > 100                                     # the crack breathed: cells flipped both ways
