"""Confounding faults and supports (config.Bearings flexible, config.Misalignment, config.Bow;
docs/model.md): each against an answer known without the code (closed forms, limits, the
textbook behaviour of anisotropic supports), on every integration path."""
from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from rotor_hht.cli import main
from rotor_sim_node.model.config import ConfigError, dump_yaml, from_dict, load_yaml, preset
from rotor_sim_node.model.modal import natural_frequencies
from rotor_sim_node.model.newmark import make_integrator
from rotor_sim_node.model.simulate import run
from rotor_sim_node.model.varspeed import run_profile

# the paper rotor (docs/model-formulas.md §5): E, D, L, rho, disc mass at mid-span
E, D, L, RHO, MD = 2.08e11, 0.025, 0.7, 7850.0, 6.0
EI = E * math.pi * D**4 / 64
KS = 48 * EI / L**3                          # mid-span stiffness of the pinned shaft
MS = RHO * math.pi * D**2 / 4 * L            # shaft mass, 2.70 kg


def _flexible(kyy, kzz=None, **more):
    ch = {"bearings.model": "flexible", "bearings.k_yy_n_m": kyy, "bearings.k_zz_n_m": kyy if kzz is None else kzz}
    ch.update(more)
    return preset("paper", "healthy").replace(**ch)


def _series_frequency_hz(kb):
    """Rayleigh quotient of the disc on the shaft on two springs kb: the disc's deflection is the
    springs' share a = k/(2 kb) (uniform) plus the shaft's bending (static mid-span shape phi,
    int phi = 5/8, int phi^2 = 17/35 of the length), with 1/k = 1/k_s + 1/(2 kb)."""
    k = 1.0 / (1.0 / KS + 1.0 / (2.0 * kb))
    a = k / (2.0 * kb)
    share = a * a + 2 * a * (1 - a) * 5 / 8 + (1 - a) ** 2 * 17 / 35
    return math.sqrt(k / (MD + MS * share)) / (2 * math.pi)


def _lateral(cfg, speed_hz=0.01):
    f = natural_frequencies(cfg, speed_hz=speed_hz, max_hz=300.0)
    return sorted(f["forward"] + f["backward"])


def _order(y, z, theta, k):
    """Forward and backward complex amplitudes of order k of the disc orbit r = y + i z over whole
    revolutions: r = A_f e^{i k theta} + A_b e^{-i k theta} + ..."""
    r = np.asarray(y) + 1j * np.asarray(z)
    return np.mean(r * np.exp(-1j * k * theta)), np.mean(r * np.exp(1j * k * theta))


def _theta(res):
    w = 2 * math.pi * res.config.speed_hz
    return w * (res.start_time_s + res.time_s)


# ------------------------------------------------------------------------------------------- bearings
def test_closed_form_reproduces_the_rigid_rotor():
    """The Rayleigh estimate of the closed form is within 0.3 % of the paper's 43.906 Hz (§5) in the
    rigid limit, so it can judge the flexible bearings."""
    assert _series_frequency_hz(1e15) == pytest.approx(43.906, rel=3e-3)


@pytest.mark.parametrize("kb", [2e6, 5e6, 2e7])
def test_isotropic_flexible_bearings_lower_the_first_frequency_as_the_closed_form(kb):
    f = _lateral(_flexible(kb))
    rigid = _lateral(preset("paper", "healthy"))[0]
    assert f[0] < rigid
    # the closed form's drop relative to the rigid limit, within 0.5 % of the frequency
    expected = rigid * _series_frequency_hz(kb) / _series_frequency_hz(1e15)
    assert f[0] == pytest.approx(expected, rel=1e-3)
    assert f[1] == pytest.approx(f[0], rel=1e-4)           # isotropic: the pair stays together


def test_stiff_bearings_give_the_rigid_rotor_and_soft_ones_the_bounce_of_the_total_mass():
    rigid = _lateral(preset("paper", "healthy"))[:2]
    assert _lateral(_flexible(1e13))[:2] == pytest.approx(rigid, rel=1e-5)
    kb = 1e3                                   # rigid-body bounce of disc and shaft on 2 kb
    bounce = math.sqrt(2 * kb / (MD + MS)) / (2 * math.pi)
    assert _lateral(_flexible(kb))[0] == pytest.approx(bounce, rel=5e-3)


def test_anisotropic_bearings_split_the_first_frequency_each_near_its_isotropic_value():
    ky, kz = 2e6, 2e7
    f = _lateral(_flexible(ky, kz))
    assert f[0] == pytest.approx(_series_frequency_hz(ky) * 43.906 / _series_frequency_hz(1e15), rel=1e-3)
    assert f[1] == pytest.approx(_series_frequency_hz(kz) * 43.906 / _series_frequency_hz(1e15), rel=1e-3)
    assert f[1] - f[0] > 2.0


@pytest.mark.parametrize("model", ["full", "reduced"])
def test_anisotropic_bearings_whirl_backward_between_the_split_criticals(model):
    """Unbalance response on anisotropic supports (e.g. Friswell et al., Dynamics of Rotating Machines): below
    both criticals the 1X orbit is forward, between them elliptic and backward (light damping)."""
    base = _flexible(5e5, 1e8, **{"damping.ratio": 0.005, "integration.warmup_revolutions": 2.0,
                                  "integration.steps_per_degree": 10})
    fy, fz = _lateral(base)[:2]
    assert fz - fy > 5.0
    for speed, backward in ((0.5 * fy, False), (0.5 * (fy + fz), True)):
        res = run(base.replace(speed_hz=speed), 2, model=model)
        af, ab = _order(res.lateral_y_m, res.lateral_z_m, _theta(res), 1)
        assert (abs(ab) > abs(af)) == backward, (speed, abs(af), abs(ab))
        minor_over_major = abs(abs(af) - abs(ab)) / (abs(af) + abs(ab))
        assert minor_over_major < 0.9                          # an ellipse, not a circle


def test_bearing_damping_damps_the_bearing_mode():
    """A damper c at each bearing on the soft-support bounce mode: zeta = 2 c / (2 sqrt(2 kb m))."""
    from rotor_sim_node.model.assembly import assemble
    from rotor_sim_node.model.modal import modes
    kb, c = 1e3, 2.0
    cfg = _flexible(kb, **{"bearings.c_yy_n_s_m": c, "bearings.c_zz_n_s_m": c, "damping.ratio": 0.0,
                           "damping.torsional_ratio": 0.0})
    m = modes(assemble(cfg), 0.01, damped=True)[0]
    assert m.damping_ratio == pytest.approx(2 * c / (2 * math.sqrt(2 * kb * (MD + MS))), rel=1e-2)


# ------------------------------------------------------------------------------------------- bow
def _bow_cfg(amp, phase_deg=0.0, **more):
    ch = {"speed_hz": 1.0, "unbalance.eccentricity_m": 0.0, "bow.amplitude_m": amp, "bow.phase_deg": phase_deg,
          "integration.warmup_revolutions": 1.0, "integration.steps_per_degree": 2}
    ch.update(more)
    return preset("paper", "healthy").replace(**ch)


@pytest.mark.parametrize("model, more", [("full", {}), ("reduced", {}), ("full", {"damping.form": "modal"}),
                                         ("full", {"bearings.model": "flexible", "bearings.k_yy_n_m": 1e7,
                                                   "bearings.k_zz_n_m": 3e7})])
def test_bow_response_far_below_the_critical_is_the_bow(model, more):
    """At 1 Hz (1/44 of the first critical) the elastic forces K (q - q_b) leave q = q_b: the disc's 1X
    orbit is the bow (within 1 %), at the bow's angle (measured as the unbalance's phase), and linear."""
    amp, ph = 2e-5, 60.0
    more = {"unbalance.phase_deg": 20.0, **more}
    res = run(_bow_cfg(amp, ph, **more), 2, model=model)
    af, ab = _order(res.lateral_y_m, res.lateral_z_m, _theta(res), 1)
    assert abs(af) == pytest.approx(amp, rel=1e-2)
    assert math.degrees(np.angle(af)) == pytest.approx(ph, abs=0.5)
    assert abs(ab) < 1e-2 * amp
    res2 = run(_bow_cfg(2 * amp, ph, **more), 2, model=model)
    af2, _ = _order(res2.lateral_y_m, res2.lateral_z_m, _theta(res2), 1)
    assert af2 == pytest.approx(2 * af, rel=1e-6)


def test_bow_at_variable_speed_is_the_bow_at_low_speed():
    cfg = _bow_cfg(1e-5, -30.0)
    res = run_profile(cfg, "constant:1.0:2.0", output_rate_hz=360.0, steps_per_sample=2)
    n = 720
    th = np.radians(res.shaft_angle_deg[:n])
    af, _ = _order(res.lateral_y_m[:n], res.lateral_z_m[:n], th, 1)
    assert abs(af) == pytest.approx(1e-5, rel=1e-2)
    assert math.degrees(np.angle(af)) == pytest.approx(-30.0, abs=0.5)


def test_bow_adds_to_the_unbalance_in_phase():
    """Bow and unbalance in phase: below the critical both responses are in phase with the force, so
    the 1X amplitudes add (the bow's is the bow, the unbalance's (w/w_n)^2 e / (1 - (w/w_n)^2)-like)."""
    cfg = _bow_cfg(1e-5, 0.0, speed_hz=5.0)
    ub_only = _bow_cfg(0.0, speed_hz=5.0, **{"unbalance.eccentricity_m": 1e-5})
    both = cfg.replace(**{"unbalance.eccentricity_m": 1e-5})
    a = [_order(r.lateral_y_m, r.lateral_z_m, _theta(r), 1)[0] for r in (run(c, 2) for c in (cfg, ub_only, both))]
    assert a[2] == pytest.approx(a[0] + a[1], rel=1e-6)
    assert abs(a[2]) > abs(a[0]) > abs(a[1])


# ------------------------------------------------------------------------------------------- misalignment
def _mis_cfg(parallel, angular, **more):
    ch = {"bearings.model": "flexible", "bearings.k_yy_n_m": 1e7, "bearings.k_zz_n_m": 1e7,
          "unbalance.eccentricity_m": 0.0, "misalignment.parallel_m": parallel, "misalignment.angular_rad": angular,
          "misalignment.direction_deg": 30.0, "integration.warmup_revolutions": 2.0,
          "integration.steps_per_degree": 10}
    ch.update(more)
    return preset("paper", "healthy").replace(**ch)


@pytest.mark.parametrize("model", ["full", "reduced"])
def test_misalignment_response_is_at_2x_without_1x_and_linear(model):
    res = run(_mis_cfg(1e-4, 0.0), 2, model=model)
    th = _theta(res)
    a1 = _order(res.lateral_y_m, res.lateral_z_m, th, 1)
    a2 = _order(res.lateral_y_m, res.lateral_z_m, th, 2)
    two_x = abs(a2[0]) + abs(a2[1])
    assert two_x > 1e-9
    assert abs(a1[0]) + abs(a1[1]) < 1e-6 * two_x
    # a force along a fixed direction: a line orbit (equal forward and backward parts) along 30 deg
    # up to the small gyroscopic and damping ellipse
    assert abs(a2[0]) == pytest.approx(abs(a2[1]), rel=0.05)
    res2 = run(_mis_cfg(2e-4, 0.0), 2, model=model)
    b2 = _order(res2.lateral_y_m, res2.lateral_z_m, _theta(res2), 2)
    assert b2[0] == pytest.approx(2 * a2[0], rel=1e-6) and b2[1] == pytest.approx(2 * a2[1], rel=1e-6)


def test_misalignment_at_variable_speed_is_at_2x_of_the_shaft_angle():
    """The variable-speed step takes the 2X loads at the profile's shaft angle theta(t)."""
    cfg = _mis_cfg(1e-4, 0.0, speed_hz=10.0)
    res = run_profile(cfg, "constant:10.0:0.2", output_rate_hz=3600.0, steps_per_sample=10)
    n = 720                                          # two revolutions at one sample per degree
    th = np.radians(res.shaft_angle_deg[:n])
    a1 = _order(res.lateral_y_m[:n], res.lateral_z_m[:n], th, 1)
    a2 = _order(res.lateral_y_m[:n], res.lateral_z_m[:n], th, 2)
    two_x = abs(a2[0]) + abs(a2[1])
    assert two_x > 1e-9
    assert abs(a1[0]) + abs(a1[1]) < 1e-6 * two_x


def test_misalignment_axial_response_is_at_2x_and_the_thrust_spring_deflection():
    """The axial 2X force k_a r_c alpha at the drive end, far below the axial mode (sqrt(k_xx/m) = 1.7 kHz),
    moves the whole shaft by F / k_xx: at the disc u = k_a r_c alpha / k_xx cos 2 theta (within 1 %)."""
    from rotor_sim_node.model.assembly import U
    cfg = _mis_cfg(0.0, 2e-3)
    integ = make_integrator(cfg, "full")
    iu = integ.sys.index(cfg.disc.node, U)
    integ.advance(360)
    u = []
    for _ in range(360):
        integ.advance(1)
        u.append(integ.state()[0][iu])
    w = 2 * math.pi * cfg.speed_hz
    th = w * (integ.t - integ.dt * integ.spd * np.arange(359, -1, -1))      # the shaft angle of each sample
    u = np.array(u)
    c2 = 2 * np.mean(u * np.exp(-2j * th))
    c1 = 2 * np.mean(u * np.exp(-1j * th))
    mis = cfg.misalignment
    expected = mis.axial_stiffness_n_m * mis.coupling_radius_m * mis.angular_rad / cfg.bearings.k_xx_n_m
    assert abs(c2) == pytest.approx(expected, rel=1e-2)
    assert abs(np.angle(c2)) < 0.02                      # in phase with cos 2 theta
    assert abs(c1) < 1e-6 * abs(c2)


# ------------------------------------------------------------------------------------------- configuration
@pytest.mark.parametrize("field, value", [
    ("bearings.k_yy_n_m", 1e7), ("bearings.c_zz_n_s_m", 100.0), ("bearings.k_xx_n_m", 1e8)])
def test_a_flexible_field_with_rigid_bearings_is_one_error_naming_it(field, value):
    with pytest.raises(ConfigError, match=field.replace(".", r"\.") + ".*rigid"):
        preset("paper", "healthy").replace(**{field: value})


def test_a_misalignment_the_rigid_bearings_would_swallow_is_an_error():
    with pytest.raises(ConfigError, match=r"misalignment\.parallel_m.*rigid"):
        preset("paper", "healthy").replace(**{"misalignment.parallel_m": 1e-4})
    with pytest.raises(ConfigError, match=r"misalignment\.angular_rad.*rigid"):
        preset("paper", "healthy").replace(**{"misalignment.angular_rad": 1e-3})


@pytest.mark.parametrize("data, field", [
    ({"bearings": {"model": "soft"}}, "bearings.model"),
    ({"bearings": {"model": "flexible", "k_yy_n_m": 0.0}}, "bearings.k_yy_n_m"),
    ({"bearings": {"model": "flexible", "c_yy_n_s_m": -1.0}}, "bearings.c_yy_n_s_m"),
    ({"bow": {"amplitude_m": -1e-6}}, "bow.amplitude_m"),
    ({"misalignment": {"angular_rad": 0.5}}, "misalignment.angular_rad"),
    ({"bearings": {"k_zz_n_m": 5e7}}, "bearings.k_zz_n_m"),
])
def test_bad_values_exit_2_from_the_cli_with_one_line_naming_the_field(tmp_path, capsys, data, field):
    with pytest.raises(ConfigError, match=field.replace(".", r"\.")):
        from_dict(data)
    p = tmp_path / "bad.yaml"
    p.write_text(yaml.safe_dump(data))
    assert main(["simulate", "--config", str(p), "--out", str(tmp_path / "r.npz")]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "error:" in lines[0] and field in lines[0], err


def test_config_prints_the_new_fields_and_reads_them_back(tmp_path, capsys):
    assert main(["config", "--preset", "paper", "--case", "healthy"]) == 0
    text = capsys.readouterr().out
    printed = yaml.safe_load(text)
    assert printed["bearings"]["model"] == "rigid" and "k_yy_n_m" in printed["bearings"]
    assert printed["misalignment"]["parallel_m"] == 0.0 and printed["bow"]["amplitude_m"] == 0.0
    cfg = _mis_cfg(1e-4, 1e-3, **{"bow.amplitude_m": 3e-6, "bow.phase_deg": 45.0, "bearings.c_yy_n_s_m": 50.0})
    p = tmp_path / "c.yaml"
    p.write_text(dump_yaml(cfg))
    assert load_yaml(p) == cfg
    assert main(["config", "--config", str(p)]) == 0
    assert yaml.safe_load(capsys.readouterr().out) == yaml.safe_load(dump_yaml(cfg))
