"""Fault features and decision: paper cases, synthetic rub signatures, noise, determinism, hysteresis."""
from __future__ import annotations

import math

import numpy as np
import pytest

from hht_monitor_node.detector import (
    CLASSES,
    LEVELS,
    Decision,
    Detector,
    DetectorConfig,
    Rule,
    classify_window,
    evidence,
    level_of,
)
from hht_monitor_node.features import (
    FEATURE_KEYS,
    PAPER_TORSIONAL_HZ,
    FeatureConfig,
    compute_features,
    estimate_torsional_frequency,
    window_features,
)

F_ROT = 14.64
FS = 360.0 * F_ROT
N = 1440


@pytest.fixture(scope="module")
def paper_windows():
    """Four revolutions after the preset's warm-up of each paper case (reduced model, no noise)."""
    from rotor_sim_node.model.config import preset
    from rotor_sim_node.model.simulate import run
    out = {}
    for case in CLASSES:
        cfg = preset("paper", case).replace(**{"integration.model": "reduced"})
        r = run(cfg, revolutions=4, model="reduced")
        out[case] = (r.lateral_y_m, r.lateral_z_m, r.torsional_rad, r.sample_rate_hz, cfg.speed_hz,
                     r.shaft_angle_deg)
    return out


def _features(win, **kw):
    y, z, t, fs, f_rot, ang = win
    return window_features(y, z, t, fs, f_rot, torsional_hz=kw.pop("torsional_hz", PAPER_TORSIONAL_HZ),
                           shaft_angle_deg=ang, **kw)


@pytest.mark.parametrize("case", CLASSES)
def test_paper_cases_are_classified_correctly(paper_windows, case):
    d = classify_window(_features(paper_windows[case]))
    assert d.decision == case, d.as_dict()
    assert d.level == LEVELS[case]


@pytest.mark.parametrize("case", CLASSES)
def test_paper_cases_with_the_estimated_torsional_frequency(paper_windows, case):
    f = _features(paper_windows[case], torsional_hz=None)
    assert f["tors_tn_source"] == "estimated"
    assert classify_window(f).decision == case


def test_paper_features_tell_the_faults_apart(paper_windows):
    f = {c: _features(w) for c, w in paper_windows.items()}
    # the crack whirls at 2X (elliptic, forward); rub harmonics are straight lines. With the period-2
    # preset (issue 13: lateral zeta 0.35 %) crack_rub rubs 11 % of this window, not periodically, and
    # the contact's straight-line 2X flattens the crack's 2X ellipse: minor axis 0.14 x 1X (the same
    # from a plain FFT of y + iz), against 0.50 for the crack alone and 0.002 for the rub alone
    assert f["crack"]["lat_2x_whirl"] > 0.2 and f["crack_rub"]["lat_2x_whirl"] > 0.1
    assert f["crack_rub"]["lat_2x_whirl"] > 20 * f["rub"]["lat_2x_whirl"]
    assert f["rub"]["lat_2x_whirl"] < 0.01 and f["healthy"]["lat_2x_whirl"] < 1e-6
    # the rub rings the torsional mode, modulated at 1/2X: the preset's rub is period-2 (issue 13), so
    # the contacts, and the ring they excite, repeat every two revolutions (the paper's Fig. 5)
    assert f["rub"]["tors_tn_share"] > 0.5
    assert f["rub"]["tors_tn_mod_order"] == 0.5 and f["rub"]["tors_tn_mod_depth"] > 0.3
    assert f["crack"]["tors_tn_share"] < 0.01
    assert f["crack_rub"]["tors_tn_lateral"] > 10 * f["crack"]["tors_tn_lateral"]
    # the crack's torsional response: strong 1X and 2X
    assert f["crack"]["tors_12_share"] > 0.9 and f["crack"]["tors_2x_1x"] > 0.3
    # rub bursts repeat once per contact, near the same shaft angle
    assert f["rub"]["burst_rate"] >= 0.75 and f["rub"]["burst_angles_deg"]
    assert f["healthy"]["burst_rate"] == 0.0 and f["healthy"]["if1x_fluct"] < 0.01


def _synthetic(modulation: float, *, noise: float = 0.01, seed: int = 0):
    """Healthy lateral orbit (sag + 1X) and a torsional tone at the torsional frequency, AM at 1X."""
    rng = np.random.default_rng(seed)
    n = np.arange(N)
    th = 2 * np.pi * F_ROT * n / FS
    r = 1e-6
    y = -1.06e-4 + r * np.cos(th) + noise * r * rng.standard_normal(N)
    z = r * np.sin(th) + noise * r * rng.standard_normal(N)
    a = 1e-6 * (1.0 + modulation * np.cos(th))
    t = a * np.cos(2 * np.pi * PAPER_TORSIONAL_HZ * n / FS + 0.3) + noise * 1e-6 * rng.standard_normal(N)
    return y, z, t


def test_modulated_tone_at_the_torsional_frequency_flags_rub():
    f = window_features(*_synthetic(0.6), FS, F_ROT, torsional_hz=PAPER_TORSIONAL_HZ)
    assert f["tors_tn_share"] > 0.5          # the AM swings the IF a little out of the +-12 % band
    assert 0.4 < f["tors_tn_mod_depth"] < 1.0   # in-band envelope: deepens where the IF leaves the band
    assert f["tors_tn_mod_order"] == 1.0
    d = classify_window(f)
    assert d.decision == "rub" and d.scores["rub"] > 0.7, d.as_dict()
    assert "rub:tors_tn_mod_depth" in d.fired


def test_steady_tone_at_the_torsional_frequency_is_not_rub():
    f = window_features(*_synthetic(0.0), FS, F_ROT, torsional_hz=PAPER_TORSIONAL_HZ)
    assert f["tors_tn_share"] > 0.9 and f["tors_tn_mod_depth"] < 0.1
    d = classify_window(f)
    assert d.decision == "healthy" and d.scores["rub"] < 0.2, d.as_dict()


def test_estimated_torsional_frequency_of_a_ringing_mode():
    _, _, t = _synthetic(0.6)
    f, share = estimate_torsional_frequency(t, FS, F_ROT)
    assert f == pytest.approx(PAPER_TORSIONAL_HZ, rel=0.02) and share > 0.5


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_noise_alone_is_healthy(seed):
    rng = np.random.default_rng(seed)
    y, z, t = (rng.standard_normal(N) for _ in range(3))
    f = window_features(y * 1e-6, z * 1e-6, t * 1e-6, FS, F_ROT, torsional_hz=PAPER_TORSIONAL_HZ)
    assert f["lat_1x_share"] < 0.01
    d = classify_window(f)
    assert d.decision == "healthy", d.as_dict()
    f = window_features(y * 1e-6, z * 1e-6, t * 1e-6, FS, F_ROT)          # estimated frequency too
    assert classify_window(f).decision == "healthy"


@pytest.mark.xfail(strict=True, reason="known: with the torsional frequency estimated from a noisy healthy "
                   "window the detector reports a fault (issue 14, the default path's accuracy)")
def test_healthy_rotor_with_noise_is_healthy_with_estimated_frequency():
    d = classify_window(window_features(*_synthetic(0.0, noise=0.1), FS, F_ROT, torsional_hz=None))
    assert d.decision == "healthy", d.as_dict()


def test_healthy_rotor_with_noise_is_healthy():
    y, z, _ = _synthetic(0.0, noise=0.1)
    t = 1e-9 * np.random.default_rng(5).standard_normal(N)
    d = classify_window(window_features(y, z, t, FS, F_ROT, torsional_hz=PAPER_TORSIONAL_HZ))
    assert d.decision == "healthy", d.as_dict()


def test_features_are_scale_free(paper_windows):
    y, z, t, fs, f_rot, ang = paper_windows["crack_rub"]
    a = window_features(y, z, t, fs, f_rot, torsional_hz=PAPER_TORSIONAL_HZ)
    b = window_features(3 * y, 3 * z, 3 * t, fs, f_rot, torsional_hz=PAPER_TORSIONAL_HZ)
    for k in FEATURE_KEYS:
        assert b[k] == pytest.approx(a[k], rel=1e-6, abs=1e-9), k


def test_decisions_are_deterministic(paper_windows):
    w = paper_windows["crack_rub"]
    a, b = _features(w), _features(w)
    assert a == b
    assert classify_window(a).as_dict() == classify_window(b).as_dict()
    det1, det2 = Detector(), Detector()
    assert [det1.update(a).as_dict() for _ in range(3)] == [det2.update(b).as_dict() for _ in range(3)]


def test_every_feature_is_finite(paper_windows):
    for w in paper_windows.values():
        f, hhts = compute_features(*w[:5], torsional_hz=PAPER_TORSIONAL_HZ, shaft_angle_deg=w[5])
        assert all(math.isfinite(f[k]) for k in FEATURE_KEYS)
        assert set(hhts) == {"lateral_y", "lateral_z", "torsional"}


def test_hysteresis_prevents_flapping():
    seq = [0.45, 0.55] * 10                     # borderline: flaps around decide = 0.5
    pure = [classify_window_from_scores(s) for s in seq]
    assert len(set(pure)) == 2
    det = Detector()
    held = [det.step({"crack": 0.0, "rub": s}) for s in seq]
    assert set(held) == {"healthy"}             # the first 0.45 sets "inactive"; 0.55 never exceeds enter
    det = Detector()
    held = [det.step({"crack": 0.0, "rub": s}) for s in [0.55] + seq]
    assert set(held) == {"rub"}                 # ... and once active, 0.45 never falls below leave
    det = Detector()
    out = [det.step({"crack": s, "rub": 0.0}) for s in (0.3, 0.65, 0.45, 0.41, 0.39, 0.55, 0.61)]
    assert out == ["healthy", "crack", "crack", "crack", "healthy", "healthy", "crack"]
    det.reset()
    assert det.step({"crack": 0.55, "rub": 0.55}) == "crack_rub"


def classify_window_from_scores(s: float) -> str:
    return "rub" if s >= DetectorConfig().decide else "healthy"


def test_detector_update_reports_window_and_held_decision(paper_windows):
    det = Detector()
    healthy = _features(paper_windows["healthy"])
    rub = dict(healthy, tors_tn_share=0.105, tors_tn_mod_depth=0.5)      # a borderline rub window
    assert det.update(healthy).decision == "healthy"
    d = det.update(rub)
    assert 0.5 <= d.scores["rub"] <= 0.6
    assert d.window_decision == "rub" and d.decision == "healthy"


def test_evidence_ramp():
    assert evidence(0.08, 0.08, 2.0) == pytest.approx(0.5)
    assert evidence(0.16, 0.08, 2.0) == pytest.approx(0.9)
    assert evidence(0.04, 0.08, 2.0) == pytest.approx(0.1)
    assert evidence(0.0, 0.08, 2.0) == 0.0 and evidence(float("nan"), 0.08, 2.0) == 0.0
    assert evidence(1e300, 1e-300, 1.0001) == pytest.approx(1.0)


def test_levels():
    assert [level_of(c) for c in CLASSES] == ["OK", "WARN", "WARN", "ERROR"]
    d = Decision("crack_rub", "ERROR", {"crack": 1.0, "rub": 1.0}, {"crack": [], "rub": []})
    assert d.level_code == 2
    with pytest.raises(ValueError, match="decision = 'broken'"):
        level_of("broken")


def test_evidence_names_features_and_thresholds(paper_windows):
    d = classify_window(_features(paper_windows["crack"])).as_dict()
    rules = {e["feature"]: e for e in d["evidence"]["crack"]}
    e = rules["lat_2x_whirl"]
    assert e["fired"] and e["threshold"] == DetectorConfig().crack_2x_whirl.threshold
    assert e["ratio"] == pytest.approx(e["value"] / e["threshold"])
    assert {"tors_tn_share", "tors_tn_lateral", "tors_tn_mod_depth", "burst_energy"} == {
        x["feature"] for x in d["evidence"]["rub"]}


def test_bad_configuration_is_one_clear_error():
    with pytest.raises(ValueError, match=r"DetectorConfig.enter/decide/leave = \(0.3, 0.5, 0.4\)"):
        DetectorConfig(enter=0.3)
    with pytest.raises(ValueError, match=r"Rule\(x\).threshold = -1"):
        Rule("x", -1.0)
    with pytest.raises(ValueError, match="FeatureConfig.tn_band = 0.9"):
        FeatureConfig(tn_band=0.9)
    with pytest.raises(ValueError, match="FeatureConfig.tn_search_hz"):
        FeatureConfig(tn_search_hz=(300.0, 20.0))
    with pytest.raises(ValueError, match="config = 'x'"):
        classify_window({}, "x")
    with pytest.raises(ValueError, match="features = 'list' is invalid"):
        classify_window([])


def test_bad_signals_are_one_clear_error():
    y, z, t = _synthetic(0.0)
    with pytest.raises(ValueError, match=r"lateral_y contains .*nan.* first at sample 3"):
        window_features(np.where(np.arange(N) == 3, np.nan, y), z, t, FS, F_ROT)
    with pytest.raises(ValueError, match=r"lateral_y, lateral_z, torsional = \(1440, 1439, 1440\)"):
        window_features(y, z[:-1], t, FS, F_ROT)
    with pytest.raises(ValueError, match="f_rot = 1000.0"):
        window_features(y, z, t, FS, 1000.0)
    with pytest.raises(ValueError, match="torsional_hz = -1"):
        window_features(y, z, t, FS, F_ROT, torsional_hz=-1)
    with pytest.raises(ValueError, match="shaft_angle_deg"):
        window_features(y, z, t, FS, F_ROT, shaft_angle_deg=np.zeros(5))


def test_flat_channels_give_zeros_not_nan():
    zero = np.zeros(N)
    y, z, _ = _synthetic(0.0)
    f = window_features(y, z, zero, FS, F_ROT, torsional_hz=PAPER_TORSIONAL_HZ)
    assert f["tors_tn_share"] == 0.0 and f["tors_1x"] == 0.0
    assert classify_window(f).decision == "healthy"
