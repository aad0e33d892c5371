"""Fault features and decision: paper cases, the physics of the features, noise, periodicity, hysteresis,
invalid windows with their reasons."""
from __future__ import annotations

import math

import numpy as np
import pytest

from hht_monitor_node.detector import (
    CLASSES,
    LEVELS,
    MODE_NOTES,
    SILENT_TORSION_NOTE,
    Decision,
    Detector,
    DetectorConfig,
    InvalidWindow,
    ScoreModel,
    classify_window,
    level_of,
    mode_of,
)
from hht_monitor_node.features import (
    FEATURE_KEYS,
    FeatureConfig,
    compute_features,
    drop_torsional,
    invalid_features,
    window_features,
)

F_ROT = 14.64
FS = 360.0 * F_ROT
N = 1440
TN = 95.35          # the torsional mode of the synthetic signals below (Hz)


@pytest.fixture(scope="module")
def paper_windows():
    """Four revolutions after the preset's warm-up of each paper case (reduced model, no noise)."""
    from _sim import simulate_arrays
    out = {}
    for case in CLASSES:
        a, fs = simulate_arrays(case, 4)
        out[case] = (a["lateral_y_m"], a["lateral_z_m"], a["torsional_rad"], fs, F_ROT, a["shaft_angle_deg"])
    return out


def _features(win, **kw):
    y, z, t, fs, f_rot, ang = win
    return window_features(y, z, t, fs, f_rot, shaft_angle_deg=ang, **kw)


@pytest.mark.parametrize("case", CLASSES)
def test_paper_cases_are_classified_correctly(paper_windows, case):
    """The paper's cases are not in the tuning space (design cases): the default path decides them."""
    f = _features(paper_windows[case])
    d = classify_window(f)
    assert d.decision == case, d.as_dict()
    assert d.level == LEVELS[case]
    if case == "healthy":         # the uncracked rotor without rub does not twist (1e-19 rad): flat
        assert f["torsional_status"] == "flat" and d.mode == "lateral" and "flat" in d.note
    else:
        assert f["tors_tn_source"] == "estimated" and d.mode == "full" and d.note == ""


def test_the_paper_rub_case_without_torsion_is_rub(paper_windows):
    """A design case (not tuned on): the noise-free paper rub read without its torsional channel is rub from
    the lateral rules alone (with the lightly damped preset's rub, 1/2X 10.7 %, it scored crack too)."""
    y, z, _t, fs, f_rot, ang = paper_windows["rub"]
    assert classify_window(window_features(y, z, None, fs, f_rot, shaft_angle_deg=ang)).decision == "rub"


def test_paper_features_tell_the_faults_apart(paper_windows):
    f = {c: _features(w) for c, w in paper_windows.items()}
    # the crack whirls forward at 2X (elliptic); rub harmonics are straight lines. crack_rub rubs over a
    # long arc of every revolution, and the contact turns its 2X backward (|Q-2| 1.37 um > |Q+2| 0.85 um):
    # no forward whirl left, but a strong 2X
    assert f["crack"]["lat_2x_whirl"] > 0.2
    assert f["crack_rub"]["lat_2x_whirl"] == 0.0 and f["crack_rub"]["lat_2x_major"] > 0.5
    assert f["rub"]["lat_2x_whirl"] < 0.01 and f["healthy"]["lat_2x_whirl"] < 1e-6
    # the rub rings the torsional mode (the estimate finds it); the crack twists at 1X and 2X
    assert f["rub"]["tors_ring_share"] > 0.5 and f["rub"]["torsional_hz"] == pytest.approx(TN, rel=0.02)
    assert f["crack"]["tors_1x_share"] + f["crack"]["tors_2x_share"] > 0.9
    assert f["crack"]["tors_ring_share"] < 0.05
    # contact impulses put the lateral response at high orders; a healthy rotor has only 1X
    assert f["rub"]["lat_high_snr"] > 10 * max(f["healthy"]["lat_high_snr"], 1.0)
    assert f["healthy"]["lat_1x_share"] > 0.999


def _synthetic(modulation: float, *, noise: float = 0.01, seed: int = 0, kick: bool = True):
    """Healthy lateral orbit (sag + 1X) and a torsional ring at TN restarted once per revolution."""
    rng = np.random.default_rng(seed)
    n = np.arange(N)
    t = n / FS
    th = 2 * np.pi * F_ROT * t
    r = 1e-6
    y = -1.06e-4 + r * np.cos(th) + noise * r * rng.standard_normal(N)
    z = r * np.sin(th) + noise * r * rng.standard_normal(N)
    s = np.mod(t, 1.0 / F_ROT)
    env = np.exp(-0.02 * 2 * np.pi * TN * s) if kick else 1.0 + modulation * np.cos(th)
    tor = 1e-6 * env * np.sin(2 * np.pi * TN * s) + noise * 1e-6 * rng.standard_normal(N)
    return y, z, tor


def test_a_torsional_ring_once_per_revolution_is_rub_evidence():
    y, z, tor = _synthetic(0.0)
    f = window_features(y, z, tor, FS, F_ROT)
    assert f["tn_method"] == "ring_down" and f["torsional_hz"] == pytest.approx(TN, rel=0.01)
    assert f["tors_ring_share"] > 0.5
    d = classify_window(f)
    quiet = classify_window(window_features(y, z, 1e-9 * np.random.default_rng(4).standard_normal(N), FS, F_ROT))
    # the ring alone (a lateral response without any contact signature) raises the rub odds by > 20x, and the
    # torsional terms are what raise it; a real rub also shows laterally (the paper cases above)
    def odds(p):
        return (p / (1 - p))
    assert odds(d.scores["rub"]) > 20 * odds(quiet.scores["rub"])
    tors = {e["feature"]: e["contribution"] for e in d.evidence["rub"] if e["feature"].startswith("tors_")}
    assert tors["tors_ring_share"] > 0.2 and sum(tors.values()) > 2.0


def test_the_users_torsional_frequency_is_used_as_given():
    f = window_features(*_synthetic(0.0), FS, F_ROT, torsional_hz=90.0)
    assert f["tors_tn_source"] == "config" and f["torsional_hz"] == 90.0 and f["tn_order"] == pytest.approx(
        90.0 / F_ROT)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_noise_alone_gets_no_decision_and_says_why(seed):
    rng = np.random.default_rng(seed)
    y, z, t = (rng.standard_normal(N) for _ in range(3))
    f = window_features(y * 1e-6, z * 1e-6, t * 1e-6, FS, F_ROT)
    assert f["lat_1x_share"] < 0.01
    with pytest.raises(InvalidWindow, match=r"no rotor response at 1X: lat_1x_share = .* < min_1x_share = 0.01"):
        classify_window(f)


def test_healthy_rotor_with_a_torsional_tone_is_no_fault():
    """The default path (torsional natural frequency estimated from the window) on a noisy healthy
    rotor whose torsional channel carries a steady tone at the torsional mode (no restart per
    revolution: nothing rings it, no contact), 10 % noise on every channel. The tuning space holds no
    healthy rotor that twists (the simulator's does not), so with the torsional channel the window is
    unknown, as novel, never a fault; the lateral rules alone call it healthy."""
    rng = np.random.default_rng(0)
    n = np.arange(N)
    th = 2 * np.pi * F_ROT * n / FS
    y = -1.06e-4 + 1e-6 * np.cos(th) + 0.1e-6 * rng.standard_normal(N)
    z = 1e-6 * np.sin(th) + 0.1e-6 * rng.standard_normal(N)
    t = 1e-6 * np.cos(2 * np.pi * TN * n / FS + 0.3) + 0.1e-6 * rng.standard_normal(N)
    f = window_features(y, z, t, FS, F_ROT, torsional_hz=None)
    assert f["tors_tn_source"] == "estimated"
    d = classify_window(f)
    assert d.decision == "unknown" and d.novelty["novel"] and not d.contact, d.as_dict()
    d = classify_window(drop_torsional(f))
    assert d.decision == "healthy" and d.mode == "lateral", d.as_dict()


def test_healthy_rotor_with_noise_is_healthy():
    y, z, _ = _synthetic(0.0, noise=0.1)
    t = 1e-9 * np.random.default_rng(5).standard_normal(N)           # the torsional channel sees only noise
    f = window_features(y, z, t, FS, F_ROT)
    assert abs(f["tors_signal_share"]) < 0.05
    d = classify_window(f)
    assert d.decision == "healthy", d.as_dict()
    assert d.mode == "lateral" and d.note == SILENT_TORSION_NOTE


def test_features_are_scale_free(paper_windows):
    """Scaling every channel (with its measurement noise, 40 dB: the noise floor the ratio features use is
    then the sensor's, not the round-off of a noise-free periodic signal) leaves every feature as it is."""
    y, z, t, fs, f_rot, ang = paper_windows["crack_rub"]
    rng = np.random.default_rng(7)
    y, z, t = (x + 0.01 * np.std(x) * rng.standard_normal(x.size) for x in (y, z, t))
    a = window_features(y, z, t, fs, f_rot, shaft_angle_deg=ang)
    b = window_features(3 * y, 3 * z, 1e3 * t, fs, f_rot, shaft_angle_deg=ang)
    for k in FEATURE_KEYS:
        assert b[k] == pytest.approx(a[k], rel=1e-6, abs=1e-9), k


#: features that are energy shares or ratios of orders (not the ratios to a numerical noise floor, which at
#: 1e-12 of the signal is no property of the motion)
_MOTION_FEATURES = ("lat_1x_share", "lat_2x_1x", "lat_3x_1x", "lat_2x_whirl", "lat_2x_major", "lat_3x_whirl",
                    "lat_3x_major", "lat_2x_roundness", "lat_3x_roundness", "lat_1x_backward", "lat_subharmonic_share",
                    "tors_1x_share", "tors_2x_share",
                    "tors_high_share", "tors_ring_share", "tors_tn_share", "tn_agreement", "torsional_hz")


@pytest.mark.parametrize("case, period", [("crack", 1), ("rub", 2)])
def test_a_window_one_period_later_gives_the_same_features_and_decision(case, period):
    """The crack case is period 1 and the rub case period 2 (docs/rub_regime.md, tests/test_rub_period2.py):
    the window that starts one period of the motion later holds the same samples (to the decay of the
    warm-up transient, 1e-4 of the signal) at a shaft angle 360 x period deg higher, so its features and
    decision are the first window's."""
    from _sim import simulate_arrays
    a, fs = simulate_arrays(case, 4 + period)
    shift = 360 * period

    def feats(start):
        sl = slice(start, start + N)
        return window_features(a["lateral_y_m"][sl], a["lateral_z_m"][sl], a["torsional_rad"][sl], fs, F_ROT,
                               shaft_angle_deg=a["shaft_angle_deg"][sl])

    y = a["lateral_y_m"]
    assert np.max(np.abs(y[shift:shift + N] - y[:N])) < 1e-3 * np.ptp(y[:N])      # the motion is periodic
    f0, f1 = feats(0), feats(shift)
    for k in _MOTION_FEATURES:
        assert f1[k] == pytest.approx(f0[k], rel=2e-3, abs=1e-4), k
    d0, d1 = classify_window(f0), classify_window(f1)
    assert d0.decision == d1.decision == case, (d0.as_dict(), d1.as_dict())
    for fault in ("crack", "rub"):
        assert d1.scores[fault] == pytest.approx(d0.scores[fault], abs=0.01), fault


def test_every_feature_the_models_use_is_finite(paper_windows):
    models = DetectorConfig().models
    for case, w in paper_windows.items():
        f, hhts = compute_features(*w[:5], shaft_angle_deg=w[5])
        mode = mode_of(f)[0]
        used = sorted({k for m in models[mode].values() for k in m.features})
        assert invalid_features(f, used) == {}
        assert set(hhts) == ({"lateral_y", "lateral_z", "torsional"} if mode == "full" else {"lateral_y", "lateral_z"})
        # undefined values are NaN, never a silent 0: the modulation of an empty ring band (no ring)
        nan = set(invalid_features(f))
        assert nan <= {"tn_damping_ratio", "tors_tn_mod_depth", "tors_tn_mod_order", "tors_tn_mod_periodicity"}
        assert ("tors_tn_mod_depth" in nan) == (f.get("tors_tn_share") == 0.0), case


def test_a_non_finite_feature_makes_the_window_invalid_with_its_reason(paper_windows):
    f = _features(paper_windows["crack"])
    used = "lat_2x_whirl"
    assert used in DetectorConfig().models["full"]["crack"].features
    bad = dict(f, **{used: float("nan")})
    with pytest.raises(InvalidWindow, match=rf"features not usable: {used} not finite \(nan\)"):
        classify_window(bad)
    with pytest.raises(InvalidWindow, match=rf"{used} not computed"):
        classify_window({k: v for k, v in f.items() if k != used})


def test_without_the_torsional_channel_the_lateral_rules_decide(paper_windows):
    y, z, t, fs, f_rot, ang = paper_windows["rub"]
    f = window_features(y, z, None, fs, f_rot, shaft_angle_deg=ang)
    assert f["torsional_status"] == "absent" and "tors_ring_share" not in f
    d = classify_window(f)
    assert d.mode == "lateral" and d.note == "torsional channel absent: lateral rules only"
    assert d.scores["rub"] > 0.9, d.as_dict()           # the rub is found from the lateral channels alone
    # a flat torsional channel is treated as absent, and the note says so
    f = window_features(y, z, np.zeros_like(t), fs, f_rot, shaft_angle_deg=ang)
    assert f["torsional_status"] == "flat"
    assert classify_window(f).note == "torsional channel flat in this window: lateral rules only"
    # the lateral features do not depend on the torsional channel
    full = window_features(y, z, t, fs, f_rot, shaft_angle_deg=ang)
    lat = drop_torsional(full)
    assert lat == {k: v for k, v in f.items() if k != "torsional_status"} | {"torsional_status": "absent"}


def test_mode_of_the_channels():
    assert mode_of({"channels": "lateral_y,lateral_z,torsional", "tors_signal_share": 0.5}) == ("full", "")
    assert mode_of({"channels": "lateral_y,lateral_z,torsional", "tors_signal_share": 0.05}) == (
        "lateral", SILENT_TORSION_NOTE)
    assert mode_of({"channels": "lateral_y"})[0] == "one_probe"
    assert mode_of({"channels": "lateral_y,torsional", "tors_signal_share": 1.0}) == (
        "one_probe_torsional", MODE_NOTES["one_probe_torsional"])


def test_hysteresis_prevents_flapping():
    seq = [0.45, 0.55] * 10                     # borderline: flaps around decide = 0.5
    det = Detector()
    held = [det.step({"crack": 0.0, "rub": s}) for s in seq]
    assert set(held) == {"healthy"}             # the first 0.45 sets "inactive"; 0.55 never exceeds enter
    det = Detector()
    held = [det.step({"crack": 0.0, "rub": s}) for s in [0.55] + seq]
    assert set(held) == {"rub"}                 # ... and once active, 0.45 never falls below leave
    det = Detector()                            # confirm = 2: a change needs two windows beyond enter / leave
    out = [det.step({"crack": s, "rub": 0.0}) for s in (0.3, 0.65, 0.45, 0.7, 0.61, 0.39, 0.55, 0.3, 0.2)]
    assert out == ["healthy", "healthy", "healthy", "healthy", "crack", "crack", "crack", "crack", "healthy"]
    det.reset()
    assert det.step({"crack": 0.55, "rub": 0.55}) == "crack_rub"       # the first window after a reset: decide
    det = Detector(DetectorConfig(confirm=1))
    out = [det.step({"crack": s, "rub": 0.0}) for s in (0.3, 0.65, 0.45, 0.41, 0.39, 0.55, 0.61)]
    assert out == ["healthy", "crack", "crack", "crack", "healthy", "healthy", "crack"]
    with pytest.raises(ValueError, match="DetectorConfig.confirm = 0"):
        DetectorConfig(confirm=0)


def test_score_model_is_the_logistic_of_its_terms():
    m = ScoreModel(features=("a", "b"), center=(0.0, -1.0), scale=(1.0, 2.0), weights=(2.0, -1.0), bias=0.5,
                   z_min=(-3.0, -3.0), z_max=(3.0, 3.0))
    s, terms = m.score({"a": 10.0, "b": 0.1})                  # z = (1, 0): logit 0.5 + 2 - 0
    assert s == pytest.approx(1.0 / (1.0 + math.exp(-2.5)))
    assert [t["contribution"] for t in terms] == pytest.approx([2.0, 0.0])
    assert terms[0]["fired"] and not terms[1]["fired"] and terms[0]["threshold"] == 1.0
    s2, _ = m.score({"a": 1e30, "b": 0.1})                     # z clipped to the range it was fitted on
    assert s2 == pytest.approx(1.0 / (1.0 + math.exp(-6.5)))
    with pytest.raises(ValueError, match="ScoreModel.weights"):
        ScoreModel(features=("a",), center=(0.0,), scale=(1.0,), weights=(1.0, 2.0), bias=0.0)


def test_evidence_names_features(paper_windows):
    d = classify_window(_features(paper_windows["crack"])).as_dict()
    feats = {e["feature"] for e in d["evidence"]["crack"]}
    assert "lat_2x_whirl" in feats and "lat_2x_1x" in feats
    assert any(f.startswith("crack:") for f in d["fired"]), d["fired"]
    assert sum(e["contribution"] for e in d["evidence"]["crack"]) > 0


def test_levels():
    assert [level_of(c) for c in CLASSES] == ["OK", "WARN", "WARN", "ERROR"]
    d = Decision("crack_rub", "ERROR", {"crack": 1.0, "rub": 1.0}, {"crack": [], "rub": []})
    assert d.level_code == 2
    with pytest.raises(ValueError, match="decision = 'broken'"):
        level_of("broken")


def test_bad_configuration_is_one_clear_error():
    with pytest.raises(ValueError, match=r"DetectorConfig.enter/decide/leave = \(0.3, 0.5, 0.4\)"):
        DetectorConfig(enter=0.3)
    with pytest.raises(ValueError, match="FeatureConfig.tn_band = 0.9"):
        FeatureConfig(tn_band=0.9)
    with pytest.raises(ValueError, match="models"):
        DetectorConfig(models={"weird": {}})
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
    with pytest.raises(ValueError, match="lateral_y = 'a flat signal'"):
        window_features(np.full(N, 1e-4), z, t, FS, F_ROT)
    with pytest.raises(ValueError, match=r"window = '2 revolution\(s\)'"):
        window_features(y[:720], z[:720], t[:720], FS, F_ROT)
