"""Rotor-stator rub: force law, energy, convergence, the paper preset's contact."""
import math

import numpy as np
import pytest
from scipy.signal import butter, hilbert, sosfiltfilt

from rotor_hht.benchmarks.sim_bench import contact_windows
from rotor_sim_node.model.config import preset
from rotor_sim_node.model.newmark import FullIntegrator
from rotor_sim_node.model.rub import rub_force, rub_force_py, rub_params
from rotor_sim_node.model.simulate import run


def _params(**kw):
    cfg = preset("paper", "rub").replace(**{f"rub.{k}": v for k, v in kw.items()})
    return rub_params(cfg)


W = 2 * math.pi * preset("paper", "rub").speed_hz      # the shaft speed of the rub case, rad/s


def test_force_law_directions():
    p = _params(offset_y_m=0.0)
    rng = np.random.default_rng(3)
    out = np.zeros(5)
    for _ in range(200):
        ang = rng.uniform(0, 2 * math.pi)
        e = p.clearance * (1 + rng.uniform(1e-4, 1e-2))
        y, z = e * math.cos(ang), e * math.sin(ang)
        yd, zd = rng.normal(scale=1e-3, size=2)
        fy, fz, mx, pen, fn = rub_force_py(y, z, yd, zd, W, p)
        assert rub_force(y, z, yd, zd, W, p, out)
        assert np.allclose(out, (fy, fz, mx, pen, fn), rtol=1e-9, atol=0)   # hypot vs sqrt
        n = np.array([y, z]) / e
        t = np.array([-z, y]) / e
        f = np.array([fy, fz])
        assert fn == pytest.approx(p.stiffness * (e - p.clearance))
        assert f @ n == pytest.approx(-fn)                       # normal force towards the stator centre
        slip = W * p.radius + (zd * y - yd * z) / e              # surface speed relative to the stator
        assert f @ t == pytest.approx(-np.sign(slip) * p.friction * fn)   # friction opposes slip
        assert mx == pytest.approx(-np.sign(slip) * p.radius * p.friction * fn)
        assert f @ t * slip <= 0.0                               # friction power never positive
    # spin +x with the usual small whirl: torque opposes the spin
    assert rub_force_py(p.clearance * 1.001, 0.0, 0.0, 0.0, W, p)[2] < 0


def test_friction_direction_is_zero_at_zero_slip():
    p = _params(offset_y_m=0.0)
    e = p.clearance * 1.01
    zd = -W * p.radius            # whirl velocity cancels the surface speed at (e, 0)
    fy, fz, mx, pen, fn = rub_force_py(e, 0.0, 0.0, zd, W, p)
    assert fn > 0 and fz == 0.0 and mx == 0.0
    out = np.zeros(5)
    rub_force(e, 0.0, 0.0, zd, W, p, out)
    assert out[1] == 0.0 and out[2] == 0.0


def test_no_contact_no_force():
    p = _params()
    assert rub_force_py(0.0, -p.clearance * 0.5, 1.0, 1.0, W, p)[:3] == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("model", ["full", "reduced"])
def test_large_clearance_equals_no_rub(model):
    base = preset("paper", "healthy").replace(**{"integration.warmup_revolutions": 2})
    far = base.replace(**{"rub.enabled": True, "rub.clearance_m": 1e-2})
    a, b = run(base, 2, model=model), run(far, 2, model=model)
    assert not b.contact.any()
    assert np.array_equal(a.lateral_y_m, b.lateral_y_m) and np.array_equal(a.torsional_rad, b.torsional_rad)


@pytest.fixture(scope="module")
def rub_full():
    return run(preset("paper", "rub"), 8, model="full")


@pytest.fixture(scope="module")
def crack_rub_full():
    """crack_rub at the preset (period-1): three trajectories with the stator offset changed in the 9th
    digit, pooled as a motion that was not periodic would need (at the preset they coincide)."""
    cfg = preset("paper", "crack_rub")
    return [run(cfg.replace(**{"rub.offset_y_m": cfg.rub.offset_y_m * (1 + 1e-9 * k)}), 8, model="full")
            for k in range(3)]


def _mean_contact_angle_deg(contact) -> float:
    ang = np.radians(np.flatnonzero(contact) % 360)
    return float(np.degrees(np.angle(np.mean(np.exp(1j * ang)))) % 360)


def test_paper_preset_rubs_intermittently(rub_full, crack_rub_full):
    """rub (period 2): contact in every revolution, in one span starting 90-200 deg, for part of it, near
    bottom dead centre (unbalance along gravity at 180 deg, the response lagging a little). crack_rub: the
    same over the pooled trajectories, and the crack lengthens contact."""
    w = contact_windows(rub_full.contact)
    assert all(x is not None and 90 < x[0] < 200 for x in w)
    assert 0.005 < rub_full.contact.mean() < 0.5 and 150 < _mean_contact_angle_deg(rub_full.contact) < 230
    pooled = np.concatenate([r.contact for r in crack_rub_full])
    assert all(x is not None for r in crack_rub_full for x in contact_windows(r.contact))   # every revolution
    assert 0.005 < pooled.mean() < 0.5 and 150 < _mean_contact_angle_deg(pooled) < 230
    onsets = [x[0] for r in crack_rub_full for x in contact_windows(r.contact)]
    assert 20 < np.median(onsets) < 200
    assert pooled.mean() > 2 * rub_full.contact.mean()                 # the crack lengthens contact


def test_centred_stator_never_touches():
    """Spec §4: with the disc weight only, sag + orbit stay 0.16 um short of the clearance."""
    res = run(preset("paper", "rub").replace(**{"rub.offset_y_m": 0.0}), 2, model="full")
    assert not res.contact.any()
    assert -res.penetration_m.max() == pytest.approx(0.16e-6, abs=0.05e-6)


def test_friction_power_is_never_positive_in_a_run():
    cfg = preset("paper", "rub").replace(**{"integration.warmup_revolutions": 2})
    integ = FullIntegrator(cfg)
    integ.advance(360 * 2)
    p, w = integ.lf.rub, integ.lf.unbalance.omega
    seen = 0
    for _ in range(360):
        integ.advance(1)
        q, v = integ.state()
        lam = integ.lf.Lambda
        y, z = lam[:2] @ q
        yd, zd = lam[:2] @ v
        fy, fz, mx, pen, fn = rub_force_py(y, z, yd, zd, w, p)
        if fn > 0:
            seen += 1
            ey, ez = y - p.offset_y, z - p.offset_z
            e = math.hypot(ey, ez)
            slip = w * p.radius + (zd * ey - yd * ez) / e
            ft = fy * (-ez / e) + fz * (ey / e)
            assert ft * slip <= 0.0 and mx * w <= 0.0
    assert seen > 0


@pytest.mark.parametrize("case", ["rub", "crack_rub"])
def test_step_halving_keeps_contact_onsets(case):
    """rub (period-2) and crack_rub (period-1) are periodic at the preset: compared after the warm-up."""
    cfg = preset("paper", case)
    a = run(cfg, 4, model="full")
    b = run(cfg.replace(**{"integration.steps_per_degree": 100}), 4, model="full")
    wa, wb = contact_windows(a.contact), contact_windows(b.contact)
    for x, y in zip(wa, wb):
        assert abs(x[0] - y[0]) <= 1                           # onset angle within 1 degree


def test_reduced_contact_windows_within_two_degrees(rub_full):
    red = run(preset("paper", "rub"), 8, model="reduced")
    for x, y in zip(contact_windows(rub_full.contact), contact_windows(red.contact)):
        assert abs(x[0] - y[0]) <= 2 and abs(x[1] - y[1]) <= 2


def test_torsional_ring_is_excited_by_the_contacts_and_modulated_by_half_x(rub_full):
    """Rub is the only torsional excitation: the torsional mode rings, excited by the contacts.

    Envelope of the torsional signal band-passed around the torsional natural frequency f_t
    (+-35 Hz; the zero-phase filter smears the envelope both ways: an impulse's envelope is still 86 %
    of its peak 20 samples before it, 19 % 60 samples before, so a decay is read up to 60 samples
    before the next contact). The motion is
    period-2, so the envelope repeats after two revolutions but not after one (the ring is
    modulated by 1/2X; f_t = 6.51X sits on the half order 6.5X). In every pair of revolutions
    the contact group raises it (peak soon after the last contact); between contacts it decays,
    at least at half the damping's rate e^(-zeta w t).
    """
    from rotor_sim_node.model.modal import natural_frequencies
    cfg = rub_full.config
    ft = natural_frequencies(cfg)["torsional"][0]
    fs = rub_full.sample_rate_hz
    x = rub_full.torsional_rad
    spec = np.abs(np.fft.rfft(x - x.mean()))
    freqs = np.fft.rfftfreq(len(x), 1 / fs)
    hi = freqs > 30
    assert abs(freqs[hi][np.argmax(spec[hi])] - ft) < 8.0         # strongest content near f_t
    sos = butter(4, [ft - 35, ft + 35], btype="band", fs=fs, output="sos")
    env = np.abs(hilbert(sosfiltfilt(sos, x)))
    rev = x.reshape(-1, 360)
    assert np.max(np.abs(rev[2:] - rev[:-2])) < 1e-3 * x.std()     # the torsion is period-2 ...
    assert np.max(np.abs(rev[1:] - rev[:-1])) > 0.1 * x.std()      # ... not period-1
    mid = env[720:-720].reshape(-1, 360)                           # away from the filter's ends
    assert np.max(np.abs(mid[2:] - mid[:-2])) < 0.01 * mid.mean()   # and so is the ring's envelope:
    assert np.max(np.abs(mid[1:] - mid[:-1])) > 0.05 * mid.mean()   # modulated by 1/2X
    c = rub_full.contact
    zeta = cfg.damping.torsional_ratio
    for pair in (1, 3, 5):
        rises = []
        for rev in (pair, pair + 1):
            idx = np.nonzero(c[rev * 360:(rev + 1) * 360])[0] + rev * 360
            nxt = np.nonzero(c[(rev + 1) * 360:(rev + 2) * 360])[0][0] + (rev + 1) * 360
            seg = env[idx[-1]:nxt - 60]
            k = int(np.argmax(seg))
            rises.append(k < 60 and seg[k] > 1.1 * env[idx[0]:idx[-1]].min())
            tail = seg[k:]
            t = len(tail) / fs
            assert tail[-1] / tail[0] < math.exp(-0.5 * zeta * 2 * math.pi * ft * t)
        assert any(rises)                                          # the contacts excite it
