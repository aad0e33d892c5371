"""The confounders of the evaluation space: drawn as stated, probes read what their mounting sees, the monitor's
probe geometry undoes it, a misalignment and a bow sized as drawn."""
from __future__ import annotations

import math

import numpy as np
import pytest

from rotor_hht.studies.space_cases import make_space_cases, rotor_config
from rotor_hht.studies.space_confounders import (
    CONFOUNDER_RANGES,
    Confounders,
    _order_amplitude,
    apply_supports,
    draw_confounders,
    geometry,
    probe_readings,
    with_misalignment_and_bow,
)


def test_the_confounders_are_drawn_at_the_stated_rates_and_ranges():
    cs = [draw_confounders(3, i) for i in range(2000)]
    assert cs[17] == draw_confounders(3, 17) and cs[17] != draw_confounders(4, 17)
    n = len(cs)

    def share(pred):
        return sum(map(pred, cs)) / n

    # binomial: 4 standard deviations
    for got, p in ((share(lambda c: c.misalignment_2x_1x > 0), 0.2), (share(lambda c: c.bow_1x > 0), 0.2),
                   (share(lambda c: c.rotation == "ccw" or c.probe_angles_deg != (0.0, 90.0)), 0.5),
                   (share(lambda c: c.support_factor > 0), 0.5 + 0.5 * 0.2)):
        assert abs(got - p) < 4 * math.sqrt(p * (1 - p) / n), (got, p)
    assert all(c.support_factor > 0 for c in cs if c.misalignment_2x_1x > 0)      # misalignment needs supports
    lo, hi = CONFOUNDER_RANGES["anisotropy"]
    assert all(lo <= c.anisotropy <= hi for c in cs if c.support_factor > 0)
    lo, hi = CONFOUNDER_RANGES["support_factor"]
    assert all(lo <= c.support_factor <= hi for c in cs if c.support_factor > 0)


def test_the_space_without_confounders_is_the_plain_space():
    a, b = make_space_cases(8, 2), make_space_cases(8, 2, confounders=False)
    for x, y in zip(a, b):
        assert x.confounders == draw_confounders(2, x.index) and y.confounders == Confounders()
        assert (x.length_m, x.speed_ratio, x.crack_depth, x.rub_margin) == (y.length_m, y.speed_ratio, y.crack_depth,
                                                                            y.rub_margin)


@pytest.mark.parametrize("angles,rotation", [((-45.0, 45.0), "cw"), ((45.0, -45.0), "ccw"), ((90.0, 0.0), "ccw"),
                                            ((30.0, 120.0), "cw")])
def test_probes_read_the_projection_and_the_monitor_geometry_undoes_it(angles, rotation):
    """p_i = r . u_i with u_i the probe's direction (clockwise from vertical seen from the drive end; z to the right
    for a cw shaft, to the left for ccw); the monitor's ProbeGeometry gives y, z back to 1e-12."""
    th = np.linspace(0, 4 * np.pi, 721)
    y, z = np.cos(th) + 0.3 * np.cos(2 * th), np.sin(th) - 0.1 * np.sin(3 * th)
    conf = Confounders(probe_angles_deg=angles, rotation=rotation)
    p1, p2 = probe_readings(y, z, conf)
    # the first probe's reading by hand: the vertical (y) and horizontal components of its direction
    a = math.radians(angles[0])
    right = z if rotation == "cw" else -z
    assert np.allclose(p1, y * math.cos(a) + right * math.sin(a), atol=1e-15)
    yy, zz = geometry(conf).to_rotor_frame(p1, p2)
    assert np.max(np.abs(yy - y)) < 1e-12 and np.max(np.abs(zz - z)) < 1e-12
    default = Confounders()
    assert probe_readings(y, z, default)[0] is y


def test_the_supports_are_the_stated_multiple_of_the_shafts_stiffness():
    c = make_space_cases(1, 2)[0]
    conf = Confounders(support_factor=5.0, anisotropy=2.0)
    cfg = apply_supports(rotor_config(c)[0], conf)
    sh = cfg.shaft
    ks = 48 * sh.youngs_modulus_pa * math.pi * sh.diameter_m ** 4 / 64 / sh.length_m ** 3
    assert cfg.bearings.model == "flexible"
    assert cfg.bearings.k_yy_n_m == pytest.approx(5 * ks) and cfg.bearings.k_zz_n_m == pytest.approx(2.5 * ks)


def test_a_misalignment_and_a_bow_are_sized_as_drawn():
    """The misalignment's 2X is the drawn fraction of the 1X (the response is linear in the offset); the bow is the
    drawn multiple of the 1X response."""
    from rotor_sim_node.model.simulate import run
    c = make_space_cases(1, 2)[0]
    base = apply_supports(rotor_config(c)[0], Confounders(support_factor=5.0, anisotropy=2.0))
    conf = Confounders(support_factor=5.0, anisotropy=2.0, misalignment_2x_1x=0.3, misalignment_deg=40.0,
                       bow_1x=0.5, bow_deg=10.0)
    free = run(base, revolutions=8, model="reduced")
    a1 = _order_amplitude(free.lateral_y_m, free.lateral_z_m, free.shaft_angle_deg, 1)
    cfg = with_misalignment_and_bow(base, conf, 8)
    assert cfg.bow.amplitude_m == pytest.approx(0.5 * a1)
    mis = run(cfg.replace(**{"bow.amplitude_m": 0.0}), revolutions=8, model="reduced")
    a2 = _order_amplitude(mis.lateral_y_m, mis.lateral_z_m, mis.shaft_angle_deg, 2)
    assert a2 == pytest.approx(0.3 * a1, rel=0.05)
