"""Speed profiles and the variable-speed integrator (run-up, coast-down: docs/runup.md).

Independent answers: closed-form integrals of the profiles checked by quadrature, the
unbalance force as minus the mass times the second derivative of the eccentric position
(finite differences), the quasi-static torsional twist of a shaft driven at a constant
angular acceleration (strength of materials), step-halving convergence of Newmark, and
the constant-speed path, which a constant profile must reproduce.
"""
from __future__ import annotations

import math
import re

import numpy as np
import pytest
from scipy.integrate import quad

from rotor_sim_node.model import _kernels as kr
from rotor_sim_node.model import _varspeed_kernels as vk
from rotor_sim_node.model._records import new_record
from rotor_sim_node.model.config import ConfigError, preset
from rotor_sim_node.model.simulate import Stream, run
from rotor_sim_node.model.speed_profile import SpeedProfile, parse_profile, profile_eval_py
from rotor_sim_node.model.speed_stream import VariableSpeedStream, make_stream
from rotor_sim_node.model.varspeed import run_profile


# ----------------------------------------------------------------------------- profiles
def test_profiles_speed_and_exact_angle():
    ramp = parse_profile("ramp:5:50:20")
    assert (ramp.initial_hz, ramp.final_hz, ramp.duration_s, ramp.max_hz) == (5.0, 50.0, 20.0, 50.0)
    assert ramp.accel_hz_s(7.0) == pytest.approx(2.25)
    coast = parse_profile("coast:50:5:4")
    assert coast.duration_s == pytest.approx(4 * math.log(10))
    assert coast.final_hz == pytest.approx(5.0, rel=1e-12) and coast.speed_hz(2.0) == pytest.approx(50 * math.exp(-0.5))
    assert coast.accel_hz_s(2.0) == pytest.approx(-50 * math.exp(-0.5) / 4)
    table = SpeedProfile.piecewise([0, 2, 5, 6], [10, 30, 30, 20])
    for prof in (ramp, coast, table, parse_profile("constant:14.64:3")):
        for t in (0.0, 0.3, 1.7, 2.0, 4.9, prof.duration_s, prof.duration_s + 3.0):
            want = 2 * math.pi * quad(lambda x, p=prof: float(p.speed_hz(x)), 0.0, t, limit=200,
                                      points=[p for p in (2.0, 5.0, prof.duration_s) if p < t])[0]
            assert float(prof.angle_rad(t)) == pytest.approx(want, rel=1e-10, abs=1e-9), (prof.spec, t)
    assert float(table.speed_hz(100.0)) == 20.0 and float(table.speed_hz(-1.0)) == 10.0   # held before and after
    assert float(ramp.angle_rad(-2.0)) == pytest.approx(-2 * math.pi * 5 * 2)


def test_profile_table_file(tmp_path):
    f = tmp_path / "run.csv"
    f.write_text("# a run-up and a hold\ntime_s,speed_hz\n0, 5\n10, 25 \n12\t25\n")
    prof = parse_profile(str(f))
    assert prof.duration_s == 12.0 and prof.final_hz == 25.0
    assert float(prof.speed_hz(5.0)) == pytest.approx(15.0, rel=1e-14)


@pytest.mark.parametrize("spec, needle", [
    ("ramp:5:50", "ramp:F0:F1:T"),
    ("ramp:5:-1:20", "speed_profile.end_hz"),
    ("ramp:5:50:0", "speed_profile.duration_s"),
    ("ramp:nan:50:3", "speed_profile.start_hz"),
    ("coast:5:50:3", "below the start speed"),
    ("constant:20", "constant:F:T"),
    ("warp:1:2:3", "an existing table file"),
    ("", "speed_profile"),
])
def test_bad_profiles_name_the_field(spec, needle):
    with pytest.raises(ConfigError, match=needle.replace("(", r"\(").replace(")", r"\)")):
        parse_profile(spec)


@pytest.mark.parametrize("body, needle", [
    ("0 5\n1\n", "line 2"),
    ("0 5\n2 10\n2 12\n", "row 3 time_s"),
    ("1 5\n2 10\n", "row 1 time_s"),
    ("0 5\n2 abc\n", "line 2"),
    ("0 5\n", "at least two"),
    ("0 5\n2 0\n", "row 2 speed_hz"),
])
def test_bad_table_files(tmp_path, body, needle):
    f = tmp_path / "bad.txt"
    f.write_text(body)
    with pytest.raises(ConfigError, match=needle):
        parse_profile(str(f))


def test_cli_rejects_a_bad_profile_without_traceback(capsys, tmp_path):
    from rotor_hht.cli import main
    rc = main(["simulate", "--speed-profile", "ramp:5:50:-2", "--out", str(tmp_path / "x.npz")])
    err = capsys.readouterr().err
    assert rc == 2 and "speed_profile.duration_s" in err and "Traceback" not in err
    rc = main(["simulate", "--speed-profile", "ramp:5:50:2", "--output-rate-hz", "100",
               "--out", str(tmp_path / "x.npz")])
    assert rc == 2 and "output_rate_hz" in capsys.readouterr().err


def test_kernel_profile_is_the_python_twin():
    ramp = SpeedProfile.ramp(10, 30, 2)
    tab = np.vstack([ramp.table(0.0, 1.0)[:1],
                     SpeedProfile.coast(30, 12, 1.5).table(2.0, float(ramp.angle_rad(2.0)) + 1.0)])
    tab[0, 3] = 2 * math.pi * 10.0          # the ramp's acceleration, rad/s^2
    ps = new_record(vk.PROFILE)
    rng = np.random.default_rng(3)
    for t in np.sort(rng.uniform(-1.0, 6.0, 200)):
        vk.profile_eval(tab, t, ps)
        th, w, a = profile_eval_py(tab, np.array([t]))
        assert (ps.theta, ps.omega, ps.accel) == pytest.approx((th[0], w[0], a[0]), rel=1e-13, abs=1e-12)
    vk.profile_eval(tab, 2.0, ps)            # at the corner: the mean of the two accelerations
    assert ps.accel == pytest.approx(0.5 * (2 * math.pi * 10.0 - 2 * math.pi * 30 / 1.5))


def test_unbalance_force_is_mass_times_acceleration_of_the_eccentric_mass():
    """F = -m e d2/dt2 (cos phi, sin phi), phi = theta(t) + phase: radial m e w^2 and tangential m e w'."""
    prof = SpeedProfile.ramp(5.0, 40.0, 3.0)
    me, ph = 6.0 * 1.0597e-5, math.radians(30.0)
    ub = new_record(kr.UNBALANCE, me=me, cos_phase=math.cos(ph), sin_phase=math.sin(ph))
    fl = np.zeros(2)

    def second_derivative(t, h):
        pos = [np.array([math.cos(float(prof.angle_rad(x)) + ph), math.sin(float(prof.angle_rad(x)) + ph)])
               for x in (t - h, t, t + h)]
        return (pos[0] - 2 * pos[1] + pos[2]) / h ** 2

    for t in (0.4, 1.3, 2.7):
        th, w, a = (float(v[0]) for v in profile_eval_py(prof.table(), np.array([t])))
        vk.unbalance_at(th, w, a, ub, fl)
        h = 2e-4          # Richardson: (4 D(h/2) - D(h)) / 3 is accurate to O(h^4)
        want = -me * (4 * second_derivative(t, h / 2) - second_derivative(t, h)) / 3
        assert fl == pytest.approx(want, rel=1e-7)
        assert abs(me * a) > 1e-3 * abs(me * w * w)          # the tangential part is really there


# ----------------------------------------------------------------------------- integration
def _quiet(case="healthy", **extra):
    ch = {"integration.warmup_revolutions": 2.0}
    ch.update(extra)
    return preset("paper", case).replace(**ch)


def test_constant_profile_reproduces_the_constant_speed_path():
    """At 14.64 Hz and 5270.4 Hz a sample is a degree: the new path equals the old one (crack included).
    The constant-speed output labels sample k (taken at (k + 1) / fs after the warm-up) with angle k deg,
    the fixed-rate output labels time and angle from the profile start, so the rows differ by one."""
    cfg = _quiet("crack")
    a = run(cfg, 1, model="full")
    b = run_profile(cfg, "constant:14.64:0.07", 5270.4)
    dyn = np.ptp(a.lateral_y_m)
    assert np.max(np.abs(a.lateral_y_m[:359] - b.lateral_y_m[1:360])) < 1e-7 * dyn
    assert np.max(np.abs(a.torsional_rad[:359] - b.torsional_rad[1:360])) < 1e-7 * np.ptp(a.torsional_rad)
    np.testing.assert_array_equal(a.crack_open_fraction[:359], b.crack_open_fraction[1:360])


def test_shaft_angle_is_the_integral_of_the_speed_channel():
    res = run_profile(_quiet(), "ramp:10:30:0.5", 2000.0, steps_per_sample=2)
    t = res.time_s
    assert np.all(np.diff(t) == pytest.approx(1 / 2000.0)) and res.sample_rate_hz == 2000.0
    # the speed is linear in time, so the trapezoidal rule integrates it exactly
    trap = np.concatenate(([0.0], np.cumsum(0.5 * (res.speed_hz[1:] + res.speed_hz[:-1]) * np.diff(t)))) * 360.0
    np.testing.assert_allclose(res.shaft_angle_deg, trap, atol=1e-9)
    assert res.speed_hz[0] == 10.0 and res.speed_hz[-1] == pytest.approx(30.0)


def test_angular_acceleration_twists_the_shaft_as_statics_says():
    """Driven at the end x = 0 with a constant angular acceleration a, the shaft carries the torque
    T(x) = a (I_p [x < x_d] + rho J (L - x)), so the disc lags the drive by
    a / (G J) (I_p x_d + rho J (L x_d - x_d^2 / 2)) (linear torsion elements are nodally exact)."""
    cfg = _quiet(**{"gravity.model": "off"})
    res = run_profile(cfg, "ramp:10:20:2", 2000.0, steps_per_sample=2)
    sh, dk = cfg.shaft, cfg.disc
    G = sh.youngs_modulus_pa / (2 * (1 + sh.poisson_ratio))
    J = math.pi * sh.diameter_m ** 4 / 32
    L, xd = sh.length_m, dk.node * sh.length_m / sh.n_elements
    a = 2 * math.pi * 5.0
    want = -a / (G * J) * (dk.polar_inertia_kg_m2 * xd + sh.density_kg_m3 * J * (L * xd - xd * xd / 2))
    late = (res.time_s > 1.2) & (res.time_s < 1.95)       # the start transient (95 Hz, zeta 2 %) has decayed
    assert np.mean(res.torsional_rad[late]) == pytest.approx(want, rel=1e-5)
    assert np.ptp(res.torsional_rad[late]) < 1e-4 * abs(want)


def test_step_halving_converges_at_second_order():
    """Newmark average acceleration: halving the step divides the error by about 4, lateral and torsional
    (the acceleration jumps at the ramp's start and end; at those corners the kernel takes the mean)."""
    cfg = _quiet()
    runs = {s: run_profile(cfg, "ramp:40:46:1", 2000.0, steps_per_sample=s) for s in (2, 4, 8, 32)}
    ref = runs[32]
    for ch in ("lateral_y_m", "torsional_rad"):
        err = [np.max(np.abs(getattr(runs[s], ch) - getattr(ref, ch))) for s in (2, 4, 8)]
        print(f"{ch}: max error at 2, 4, 8 steps a sample {err}; ratios {err[0] / err[1]:.2f}, {err[1] / err[2]:.2f}")
        assert err[0] / err[1] > 3.5 and err[1] / err[2] > 3.5, (ch, err)


def test_gyroscopic_acceleration_term_is_small_as_estimated():
    """w' Gt q against w Gt q': of order w' / (w omega_n) ~ 1e-3 here, so switching it on changes little."""
    cfg = _quiet()
    a = run_profile(cfg, "ramp:40:46:0.5", 2000.0, steps_per_sample=4)
    b = run_profile(cfg, "ramp:40:46:0.5", 2000.0, steps_per_sample=4, gyro_accel=True)
    d = np.max(np.abs(a.lateral_y_m - b.lateral_y_m)) / np.ptp(a.lateral_y_m)
    assert 0 < d < 1e-3


# ----------------------------------------------------------------------------- the stream
def test_stream_ramps_at_a_fixed_rate_and_is_the_old_stream_before():
    cfg = _quiet()
    s = make_stream(cfg, "reduced", output_rate_hz=5270.4, max_accel_hz_s=10.0)
    ref = Stream(cfg, model="reduced")
    assert isinstance(s, VariableSpeedStream) and s.sample_rate_hz == ref.sample_rate_hz
    a, b = s.next(360), ref.next(360)
    for k in ("lateral_y_m", "lateral_z_m", "torsional_rad", "shaft_angle_deg", "time_s"):
        np.testing.assert_array_equal(a[k], b[k])
    s.set_speed(16.0)
    parts = [s.next(90) for _ in range(14)]
    c = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    assert s.sample_rate_hz == ref.sample_rate_hz                      # the rate never changes
    np.testing.assert_array_equal(c["sample_index"], np.arange(360, 360 + 1260))
    dt = 1.0 / s.sample_rate_hz
    ramp = c["speed_hz"] < 16.0 - 1e-9
    assert np.diff(c["speed_hz"])[ramp[1:]] == pytest.approx(10.0 * dt, rel=1e-6)     # 10 Hz/s
    assert c["speed_hz"][-1] == pytest.approx(16.0) and not s.ramping
    ang = np.concatenate([a["shaft_angle_deg"], c["shaft_angle_deg"]])
    w = np.concatenate([np.full(360, 14.64), c["speed_hz"]])
    inc = 360.0 * 0.5 * (w[1:] + w[:-1]) * dt          # exact where the speed is linear over the sample
    corner = np.flatnonzero(np.diff(np.diff(w)) != 0)     # ... not in the sample where the ramp starts / ends
    smooth = np.ones(inc.size, bool)
    for k in corner:
        smooth[max(0, k - 1):k + 3] = False
    np.testing.assert_allclose(np.diff(ang)[smooth], inc[smooth], rtol=1e-9)
    np.testing.assert_allclose(np.diff(ang), inc, rtol=2e-5)
    y = np.concatenate([a["lateral_y_m"], c["lateral_y_m"]])
    assert np.max(np.abs(np.diff(y[350:370]))) < 3 * np.max(np.abs(np.diff(y[:350])))   # no jump at the switch
    with pytest.raises(ConfigError, match="speed_hz"):
        s.check_speed(5270.4 / 4)
    s.max_accel_hz_s = 0.0
    s.set_speed(15.0)                                                  # a jump of the speed, at the same rate
    d = s.next(90)
    assert d["speed_hz"] == pytest.approx(15.0, rel=1e-14) and s.sample_rate_hz == ref.sample_rate_hz


def test_plain_stream_when_no_output_rate():
    assert type(make_stream(_quiet(), "reduced", output_rate_hz=0, lazy=True)) is Stream


def test_node_parameters_exist():
    from rotor_sim_node.params import node_specs
    own = {s.name: s for s in node_specs()}
    assert own["output_rate_hz"].default == 5270.4 and own["output_rate_hz"].read_only
    assert own["max_accel_hz_s"].default > 0 and not own["max_accel_hz_s"].read_only


def test_divergence_at_variable_speed_names_the_dof_in_its_own_unit():
    """The case of test_model's divergence test (static sag beyond the clearance, a coarse step) on the
    variable-speed path: one error naming the worst DOF, a rotation against its bound in rad and a
    displacement against the metre bound, never a rotation compared with a length."""
    from rotor_sim_node.model.newmark import SimulationDiverged
    cfg = preset("paper", "rub").replace(**{"rub.stator_stiffness_n_m": 1e14, "rub.offset_y_m": 3e-6,
                                            "integration.steps_per_degree": 2,
                                            "integration.warmup_revolutions": 4})
    with pytest.raises(SimulationDiverged) as exc:
        run_profile(cfg, "constant:14.64:0.5", 5270.4)
    msg = str(exc.value)
    assert "speed 14.64 Hz" in msg, msg
    m = re.search(r"node \d+ (axial u|lateral v \(y\)|lateral w \(z\)|torsion thx|rotation th[yz]) = "
                  r"\S+ (m|rad) \(limit (\S+) (m|rad)", msg)
    assert m, msg
    assert m.group(2) == m.group(4)                       # value and bound in the same unit
    assert (m.group(2) == "rad") == (m.group(1) in ("torsion thx", "rotation thy", "rotation thz"))
    if m.group(2) == "rad":
        assert float(m.group(3)) == 0.5
