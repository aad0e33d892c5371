"""The full model's banded LU (``_kernels.band_lu``) and substitution (``_kernels.band_solve``)
against scipy.linalg.solve_banded, on random banded matrices and on the effective Newmark matrix."""
import numpy as np
import pytest
from scipy.linalg import solve_banded

from rotor_sim_node.model import _kernels as kr
from rotor_sim_node.model.config import preset
from rotor_sim_node.model.newmark import FullIntegrator, band_factors


def _banded(S, p):
    """S in solve_banded's (l, u) = (p, p) diagonal-ordered form."""
    n = S.shape[0]
    ab = np.zeros((2 * p + 1, n))
    for i in range(n):
        for j in range(max(0, i - p), min(n, i + p + 1)):
            ab[p + i - j, j] = S[i, j]
    return ab


def _solve(S, b):
    Lc, Uc, dinv = band_factors(S)
    x = np.array(b, dtype=float, copy=True)
    kr.band_solve(Lc, Uc, dinv, x)
    return x


@pytest.mark.parametrize("n,p,seed", [(8, 7, 0), (40, 7, 1), (97, 7, 2), (60, 3, 3), (30, 1, 4)])
def test_random_banded_matrix(n, p, seed):
    """Nonsymmetric, diagonally dominant (LU without pivoting is stable), half-bandwidth p <= BAND."""
    rng = np.random.default_rng(seed)
    S = np.zeros((n, n))
    for i in range(n):
        for j in range(max(0, i - p), min(n, i + p + 1)):
            S[i, j] = rng.normal()
        S[i, i] = 2.0 * p + 2.0 + abs(rng.normal())
    b = rng.normal(size=n)
    x_ref = solve_banded((p, p), _banded(S, p), b)
    x = _solve(S, b)
    assert np.allclose(x, x_ref, rtol=1e-12, atol=1e-12 * np.max(np.abs(x_ref)))
    assert np.allclose(S @ x, b, atol=1e-11)


def test_effective_newmark_matrix_of_the_paper_rotor():
    """S = a0 M + a1 D + K of the crack_rub case (gyroscopic D: not symmetric), permuted to band 7."""
    integ = FullIntegrator(preset("paper", "crack_rub"))
    c = integ.coef
    S = c.a0 * integ.Mp + c.a1 * integ.Dp + integ.Kp
    n = S.shape[0]
    assert max(abs(i - j) for i, j in zip(*np.nonzero(S))) <= kr.BAND
    b = np.random.default_rng(5).normal(size=n) * np.sqrt(np.diag(S))
    x_ref = solve_banded((kr.BAND, kr.BAND), _banded(S, kr.BAND), b)
    x = _solve(S, b)
    assert np.allclose(x, x_ref, rtol=1e-9, atol=1e-12 * np.max(np.abs(x_ref)))
    # and the integrator's own factors are these
    Lc, Uc, dinv = band_factors(S)
    assert np.array_equal(Lc, integ.Lc) and np.array_equal(Uc, integ.Uc) and np.array_equal(dinv, integ.dinv)
