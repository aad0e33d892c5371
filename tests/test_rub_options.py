"""Options for the parameters the paper leaves open (docs/model.md, docs/rub_regime.md): modal damping, contact
damping, the dense full-order path."""
import math

import numpy as np
import pytest
from scipy.linalg import eig, eigh
from scipy.optimize import brentq

from rotor_sim_node.model.assembly import assemble
from rotor_sim_node.model.config import ConfigError, preset
from rotor_sim_node.model.newmark import FullIntegrator
from rotor_sim_node.model.rub import rub_force, rub_force_py, rub_params


@pytest.mark.parametrize("path, value, allowed", [
    ("damping.form", "viscous", "one of 'rayleigh', 'modal'"),
    ("damping.torsional_ratio", 1.5, "[0, 1]"),
    ("rub.contact_damping_n_s_m", -1.0, ">= 0"),
    ("rub.contact_damping_n_s_m", float("nan"), "finite"),
])
def test_bad_values_are_one_clear_error(path, value, allowed):
    with pytest.raises(ConfigError) as err:
        preset("paper", "rub").replace(**{path: value})
    assert path in str(err.value) and allowed in str(err.value)


def _torsional(s, phi):
    tors = (s.free % 6) == 3
    return np.einsum("ij,ij->j", phi[tors], (s.M @ phi)[tors]) > 0.5


def test_modal_damping_gives_every_mode_its_family_ratio():
    """Phi^T C Phi = diag(2 zeta_i w_i), and the damped eigenvalues have -Re/|lambda| = zeta_i (no spin)."""
    z, zt = 0.013, 0.031
    cfg = preset("paper", "healthy").replace(**{"damping.form": "modal", "damping.ratio": z,
                                                "damping.torsional_ratio": zt})
    s = assemble(cfg)
    lam, phi = eigh(s.K, s.M)
    w = np.sqrt(lam)
    zeta = np.where(_torsional(s, phi), zt, z)
    assert 3 < _torsional(s, phi).sum() < len(w) / 2
    modal = phi.T @ s.C @ phi
    assert np.allclose(np.diag(modal), 2 * zeta * w, rtol=1e-8)
    assert np.max(np.abs(modal - np.diag(np.diag(modal)))) < 1e-8 * np.max(2 * z * w)
    n = s.n
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(s.M, s.K), -np.linalg.solve(s.M, s.C)]])
    ev = eig(A, right=False)
    ev = ev[ev.imag > 0]
    low = ev[np.argsort(np.abs(ev))][:20]
    ratios = -low.real / np.abs(low)
    assert np.all(np.isclose(ratios, z, rtol=1e-6) | np.isclose(ratios, zt, rtol=1e-6))
    assert np.isclose(ratios, zt, rtol=1e-6).sum() >= 2          # the first torsional modes


def test_rayleigh_per_family():
    """Rayleigh: C = a M + b K on the lateral/axial DOFs and a_t M + b_t K on theta_x, each giving
    its ratio at f1 and f2: the first bending and first torsional modes have exactly that ratio."""
    cfg = preset("paper", "healthy")
    d = cfg.damping
    assert d.form == "rayleigh" and d.ratio != d.torsional_ratio
    s = assemble(cfg)
    a, b = d.coefficients(d.ratio)
    at, bt = d.coefficients(d.torsional_ratio)
    tors = (s.free % 6) == 3
    assert np.allclose(s.C[~tors], (a * s.M + b * s.K)[~tors], rtol=0, atol=1e-12 * np.abs(s.C).max())
    assert np.allclose(s.C[tors], (at * s.M + bt * s.K)[tors], rtol=0, atol=1e-12 * np.abs(s.C).max())
    lam, phi = eigh(s.K, s.M)
    f = np.sqrt(lam) / (2 * np.pi)
    zeta = np.diag(phi.T @ s.C @ phi) / (2 * np.sqrt(lam))
    t = _torsional(s, phi)
    bend1 = np.argmin(np.where(~t, np.abs(f - d.f1_hz), np.inf))
    tors1 = np.argmin(np.where(t, np.abs(f - d.f2_hz), np.inf))
    w1 = 2 * np.pi * f[bend1]
    assert zeta[bend1] == pytest.approx(a / (2 * w1) + b * w1 / 2) == pytest.approx(d.ratio, rel=2e-3)
    assert zeta[tors1] == pytest.approx(d.torsional_ratio, rel=2e-3)


def test_torsional_damping_leaves_the_lateral_rub_motion_unchanged():
    """Friction opposes w R + v_t (v_t lateral) and M, K, Gt do not couple torsion: in the full model
    the lateral response of the rub case does not depend on the torsional damping, bit for bit."""
    from rotor_sim_node.model.simulate import run
    cfg = preset("paper", "rub").replace(**{"integration.warmup_revolutions": 10})
    a = run(cfg, 2, model="full")
    b = run(cfg.replace(**{"damping.torsional_ratio": 0.2 * cfg.damping.torsional_ratio}), 2, model="full")
    assert a.contact.any()
    assert np.array_equal(a.lateral_y_m, b.lateral_y_m) and np.array_equal(a.contact, b.contact)
    assert not np.allclose(a.torsional_rad, b.torsional_rad)


@pytest.mark.parametrize("case, rtol", [("crack", 1e-7), ("rub", 1e-6)])
def test_dense_kernel_equals_banded_kernel(case, rtol):
    """The dense path (used with modal damping) runs the same scheme: the same answer up to the
    round-off the two solves accumulate over 6000 steps (S^-1 products vs band LU; 2e-8 of the
    dynamic response for the crack, more through the stiff contact's sensitivity with rub)."""
    cfg = preset("paper", case).replace(**{"rub.offset_y_m": 1.0e-6})
    band, dense = FullIntegrator(cfg), FullIntegrator(cfg, dense=True)
    assert dense.dense and not band.dense
    a, b = band.advance(120), dense.advance(120)
    if case == "rub":
        assert a[:, 3].any()                                 # it did touch the stator
    for col in range(3):
        scale = np.max(np.abs(a[:, col] - a[:, col].mean()))
        assert np.max(np.abs(a[:, col] - b[:, col])) < rtol * scale
    assert np.array_equal(a[:, 3], b[:, 3])


def test_modal_damping_full_and_reduced_agree():
    from rotor_sim_node.model.simulate import run
    cfg = preset("paper", "healthy").replace(**{"damping.form": "modal", "damping.ratio": 0.02,
                                                "integration.warmup_revolutions": 0})
    f, r = run(cfg, 0.5, model="full"), run(cfg, 0.5, model="reduced")
    y = f.lateral_y_m - f.lateral_y_m.mean()
    assert np.max(np.abs(f.lateral_y_m - r.lateral_y_m)) < 1e-3 * np.max(np.abs(y))


def test_modal_damping_couples_no_motion_family():
    """Modal C is built family by family, so it is exactly zero between lateral, torsional and
    axial DOFs and the reduced model keeps its per-block modes (modal_blocks; main's speed)."""
    from rotor_sim_node.model.modal_blocks import dof_blocks
    from rotor_sim_node.model.newmark import ReducedIntegrator
    cfg = preset("paper", "rub").replace(**{"damping.form": "modal"})
    s = assemble(cfg)
    blk = dof_blocks(s.free)
    assert np.all(s.C[blk[:, None] != blk[None, :]] == 0.0)
    assert set(ReducedIntegrator(cfg).mode_blocks.tolist()) == {0, 1, 2}


def _p(cs, mu=0.2):
    cfg = preset("paper", "rub").replace(**{"rub.offset_y_m": 0.0, "rub.offset_z_m": 0.0,
                                            "rub.contact_damping_n_s_m": cs, "rub.friction": mu})
    return rub_params(cfg)


W = 2 * math.pi * preset("paper", "rub").speed_hz      # the shaft speed of the rub case, rad/s


def test_contact_damping_law_and_no_pull():
    p = _p(3000.0)
    rng = np.random.default_rng(7)
    out = np.zeros(5)
    pulled = 0
    for _ in range(400):
        ang = rng.uniform(0, 2 * math.pi)
        e = p.clearance * (1 + rng.uniform(1e-5, 1e-2))
        y, z = e * math.cos(ang), e * math.sin(ang)
        yd, zd = rng.normal(scale=0.3, size=2)
        fy, fz, mx, pen, fn = rub_force_py(y, z, yd, zd, W, p)
        contact = rub_force(y, z, yd, zd, W, p, out)
        assert np.allclose(out, (fy, fz, mx, pen, fn), rtol=1e-9, atol=1e-12)
        edot = (y * yd + z * zd) / e
        law = p.stiffness * (e - p.clearance) + p.damping * edot
        assert fn >= 0.0
        if law > 0:
            assert contact and fn == pytest.approx(law)
            assert np.array([fy, fz]) @ np.array([y, z]) / e == pytest.approx(-fn)
        else:
            pulled += 1
            assert not contact and (fy, fz, mx, fn) == (0.0, 0.0, 0.0, 0.0)
    assert pulled > 20                                        # the clip was exercised


def test_zero_contact_damping_is_the_elastic_law():
    """c_s = 0 is the paper's elastic contact F_N = k_s (e - clearance), whatever the radial speed: both for
    the configuration without contact damping (p0) and for a damped stator's vector with its c_s entry
    set to 0 (p1), in the compiled kernel and its Python twin."""
    p0, p1 = _p(0.0), _p(3000.0)
    assert p1.damping == 3000.0
    p1.damping = 0.0
    y, z = p0.clearance * 1.003, 1e-7
    e = math.hypot(y, z)
    elastic = 3.5e8 * (e - 107e-6)                         # the preset's k_s and clearance, by hand
    out = np.zeros(5)
    for p in (p0, p1):
        for yd, zd in ((-0.4, 0.2), (0.4, -0.2), (0.0, 0.0)):
            fy, fz, _mx, pen, fn = rub_force_py(y, z, yd, zd, W, p)
            assert pen == pytest.approx(e - 107e-6, rel=1e-12)
            assert fn == pytest.approx(elastic, rel=1e-12), (p.damping, yd, zd)
            assert (fy * y + fz * z) / e == pytest.approx(-elastic, rel=1e-12)      # radial part: -F_N
            assert rub_force(y, z, yd, zd, W, p, out) and out[4] == pytest.approx(elastic, rel=1e-12)
    # with its damping the same contact is not elastic at a radial speed (the check can tell them apart)
    assert rub_force_py(y, z, 0.4, -0.2, W, _p(3000.0))[4] != pytest.approx(elastic, rel=1e-3)


def test_contact_damping_restitution_matches_closed_form():
    """A mass m hitting the stator (no friction) at speed v0 with k_s and c_s: the Kelvin-Voigt
    contact ends when k x + c x' = 0, i.e. when x'' = 0; with x = v0/wd e^(-z wn t) sin(wd t)
    the rebound speed is |x'(t*)| at the first t* > 0 with x''(t*) = 0 (closed form)."""
    m, cs = 6.0, 9000.0
    p = _p(cs, mu=0.0)
    k = p.stiffness
    wn = math.sqrt(k / m)
    zeta = cs / (2 * math.sqrt(k * m))
    wd = wn * math.sqrt(1 - zeta ** 2)
    v0 = 2e-3

    def xd(t):
        return v0 * math.exp(-zeta * wn * t) * (math.cos(wd * t) - zeta * wn / wd * math.sin(wd * t))

    def xdd(t, h=1e-9):
        return (xd(t + h) - xd(t - h)) / (2 * h)
    t_star = brentq(xdd, 0.3 * math.pi / wd, 1.0 * math.pi / wd)
    expected = -xd(t_star) / v0
    # integrate the disc alone along -y onto the stator with rub_force (velocity Verlet, tiny steps)
    dt = 1e-8
    y, v = -p.clearance, -v0
    out = np.zeros(5)
    for _ in range(int(3 * math.pi / wn / dt)):
        rub_force(y, 0.0, v, 0.0, W, p, out)
        a = out[0] / m
        v_half = v + 0.5 * dt * a
        y += dt * v_half
        rub_force(y, 0.0, v_half, 0.0, W, p, out)
        v = v_half + 0.5 * dt * out[0] / m
        if y > -p.clearance and v > 0:
            break
    assert v / v0 == pytest.approx(expected, rel=2e-3)
    assert 0.5 < expected < 1.0                               # energy is lost, not all of it
