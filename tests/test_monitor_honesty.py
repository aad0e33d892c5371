"""The monitor outside its own simulator: features that stay bounded, orders counted only above the noise floor,
no rub without contact evidence, an honest "unknown" (novelty) and the per-machine baseline.

Known signals throughout: a 1X orbit whirling either way, a 2X that is a straight line (no whirl, what
strongly anisotropic supports or another simulator's crack give), white noise, a train of impacts.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from hht_monitor_node.baseline import SIGMA_MIN, Baseline
from hht_monitor_node.detector import UNKNOWN, Detector, DetectorConfig, classify_window, contact_evidence
from hht_monitor_node.features import FEATURE_KEYS, FeatureConfig, invalid_features, window_features
from hht_monitor_node.novelty import RANGE_FACTOR, NoveltyModel

F_ROT = 14.64
FS = 360.0 * F_ROT
N = 1440
TH = 2 * np.pi * np.arange(N) / 360.0


def _noisy(x, snr_db, rng):
    if snr_db is None:
        return x
    return x + rng.standard_normal(x.size) * np.std(x) * 10 ** (-snr_db / 20)


def _impacts(per_rev: int = 1, width_deg: float = 2.0) -> np.ndarray:
    """A train of short half-sine pulses, ``per_rev`` a revolution (contact impulses)."""
    x = np.zeros(N)
    w = int(width_deg)
    for k in range(0, N, 360 // per_rev):
        x[k:k + w] += np.sin(np.pi * (np.arange(w) + 0.5) / w)
    return x


# ----------------------------------------------------------------------------- bounded features

def test_a_noise_free_window_is_analysed_and_every_feature_is_bounded():
    """A noise-free window (round-off floor ~1e-30) gets finite features; the floor is the stated one, so a
    ratio to it is at most the band's share over 10^(floor_db / 10), not 1e24."""
    y = np.cos(TH) + 0.2 * np.cos(2 * TH + 0.3)
    z = np.sin(TH) + 0.2 * np.sin(2 * TH + 0.3)
    f = window_features(y, z, None, FS, F_ROT)
    bad = invalid_features(f)
    assert not bad, bad
    cap = 1.0 / FeatureConfig().floor_share
    for k in ("lat_high_snr", "lat_comb_snr", "lat_subharmonic_snr"):
        assert 0.0 <= f[k] <= cap, (k, f[k])
    # nothing but 1X and 2X: an empty band stands at the floor (ratio 1), as in a noisy window
    for k in ("lat_high_snr", "lat_comb_snr", "lat_subharmonic_snr"):
        assert f[k] == pytest.approx(1.0, abs=1e-3), (k, f[k])
    # the 2X whirl ratio is the closed form: the 2X orbit is a forward circle of radius 0.2 over a 1X of 1
    assert f["lat_2x_whirl"] == pytest.approx(0.2, rel=1e-9)
    assert f["lat_2x_major"] == pytest.approx(0.2, rel=1e-9)
    # a forward 2X of 0.2 lies where a crack's and a misaligned coupling's 2X both lie (the healthy class of the
    # tuning space has misalignments): whatever the class, no rub without contact
    assert classify_window(f).decision not in ("rub", "crack_rub")


@pytest.mark.parametrize("sign", [1.0, -1.0])
@pytest.mark.parametrize("snr_db", [None, 30.0])
def test_a_1x_orbit_is_healthy_whichever_way_it_whirls(sign, snr_db):
    """A 1X-only orbit, forward or backward (a probe mounted the other way, a shaft turning the other way):
    healthy, in both lateral modes; the backward ratio is bounded by 1 and the 2X features are 0 (below the
    floor), not ratios of noise to a vanishing forward 1X."""
    rng = np.random.default_rng(3)
    y, z = _noisy(np.cos(TH), snr_db, rng), _noisy(sign * np.sin(TH), snr_db, rng)
    f = window_features(y, z, None, FS, F_ROT)
    assert 0.0 <= f["lat_1x_backward"] <= 1.0
    assert f["lat_1x_backward"] == pytest.approx(0.0 if sign > 0 else 1.0, abs=0.01)
    for k in ("lat_2x_whirl", "lat_2x_major", "lat_3x_whirl", "lat_3x_major", "lat_2x_1x", "lat_3x_1x"):
        assert f[k] == 0.0, (k, f[k])
    d = classify_window(f)
    assert d.decision == "healthy", d.as_dict()


def test_an_order_counts_only_above_the_noise_floor():
    """A 2X at -80 dB of the 1X under 30 dB of noise is not in the window (0); a 2X at 0.3 of the 1X is, and
    its amplitude ratio is 0.3 within the noise's few per cent."""
    rng = np.random.default_rng(4)
    for a2, want in ((1e-4, 0.0), (0.3, 0.3)):
        y = _noisy(np.cos(TH) + a2 * np.cos(2 * TH), 30.0, rng)
        z = _noisy(np.sin(TH) + a2 * np.sin(2 * TH), 30.0, rng)
        f = window_features(y, z, None, FS, F_ROT)
        if want == 0.0:
            assert f["lat_2x_1x"] == 0.0 and f["lat_2x_whirl"] == 0.0 and f["lat_2x_major"] == 0.0
        else:
            assert f["lat_2x_1x"] == pytest.approx(want, rel=0.05)
            assert f["lat_2x_major"] == pytest.approx(want, rel=0.05)


@pytest.mark.parametrize("order", [2, 3])
@pytest.mark.parametrize("a,b,sense", [(0.3, 0.3, 1.0), (0.3, 0.3, -1.0), (0.3, 0.0, 1.0), (0.3, 0.1, 1.0),
                                       (0.3, 0.1, -1.0), (0.2, 0.15, 1.0)])
def test_the_roundness_of_an_order_is_its_minor_over_major_semi_axis(order, a, b, sense):
    """The k-th order's orbit an ellipse of semi-axes a (along y) and b (along z), traced forward or backward,
    over a forward 1X circle of 1: the roundness is b / a whichever way it whirls (1 a circle, 0 a straight
    line), the major ratio is a, the whirl ratio is b forward and 0 backward; noise-free, so closed forms."""
    y = np.cos(TH) + a * np.cos(order * TH + 0.4)
    z = np.sin(TH) + sense * b * np.sin(order * TH + 0.4)
    f = window_features(y, z, None, FS, F_ROT)
    assert f[f"lat_{order}x_roundness"] == pytest.approx(b / a, rel=1e-6, abs=1e-9)
    assert f[f"lat_{order}x_major"] == pytest.approx(a, rel=1e-6)
    assert f[f"lat_{order}x_whirl"] == pytest.approx(b if sense > 0 else 0.0, rel=1e-6, abs=1e-9)


def test_the_roundness_of_an_order_below_the_floor_is_zero():
    """A 3X at -80 dB of the 1X under 30 dB of noise is not in the window: its roundness is 0, not the
    roundness of a noise ellipse (which is anywhere in [0, 1])."""
    rng = np.random.default_rng(5)
    y = _noisy(np.cos(TH) + 1e-4 * np.cos(3 * TH), 30.0, rng)
    z = _noisy(np.sin(TH) + 1e-4 * np.sin(3 * TH), 30.0, rng)
    f = window_features(y, z, None, FS, F_ROT)
    assert f["lat_3x_roundness"] == 0.0 and f["lat_2x_roundness"] == 0.0


# ----------------------------------------------------------------------------- contact evidence

def test_the_comb_of_white_noise_is_one_and_an_impact_train_stands_far_above():
    """White noise alone: the comb feature is the mean of exponentially distributed bin powers over their mean
    less the two largest of ~130 lines, 0.9 +- 0.15 (below the 1.5 of contact evidence in 40 windows of 40); a
    train of impacts once a revolution (every order excited) stands far above at 30 dB."""
    vals = []
    for seed in range(40):
        rng = np.random.default_rng(seed)
        y = np.cos(TH) + 0.05 * rng.standard_normal(N)
        z = np.sin(TH) + 0.05 * rng.standard_normal(N)
        vals.append(window_features(y, z, None, FS, F_ROT)["lat_comb_snr"])
    vals = np.array(vals)
    assert 0.75 < vals.mean() < 1.05, vals.mean()
    assert vals.max() < DetectorConfig().contact_comb_snr, vals.max()
    rng = np.random.default_rng(1)
    imp = _impacts()
    y = _noisy(np.cos(TH) + imp, 30.0, rng)
    z = _noisy(np.sin(TH) + 0.3 * imp, 30.0, rng)
    f = window_features(y, z, None, FS, F_ROT)
    assert f["lat_comb_snr"] > 5 * DetectorConfig().contact_comb_snr, f["lat_comb_snr"]
    assert any("comb" in e for e in contact_evidence(f, "lateral"))


@pytest.mark.parametrize("snr_db", [None, 40.0, 30.0, 20.0])
def test_a_smooth_2x_straight_line_is_never_a_rub(snr_db):
    """The 2X of another simulator's crack (or of a misaligned coupling): a straight line, smooth and periodic,
    no impacts, no high orders. Without contact evidence it is never rub or crack_rub (healthy, crack or
    unknown: a misalignment's 2X is a line too, and a healthy machine in the tuning space)."""
    rng = np.random.default_rng(7)
    y = _noisy(np.cos(TH) + 0.3 * np.cos(2 * TH + 0.4), snr_db, rng)
    z = _noisy(np.sin(TH), snr_db, rng)
    f = window_features(y, z, None, FS, F_ROT)
    assert contact_evidence(f, "lateral") == []
    d = classify_window(f)
    assert d.decision not in ("rub", "crack_rub"), d.as_dict()


def test_a_rub_score_without_contact_evidence_is_not_a_rub(paper_lateral):
    """The paper's rub, lateral only: a rub with its contact evidence; with the evidence thresholds out of reach
    the same window is unknown and says why, and crack_rub without evidence is crack."""
    f_rub, f_cr = paper_lateral
    d = classify_window(f_rub)
    assert d.decision == "rub" and d.contact, d.as_dict()
    strict = DetectorConfig(contact_comb_snr=1e6, contact_subharmonic_snr=1e6, contact_tors_comb_snr=1e6,
                            contact_ring_peak=1e9)
    d = classify_window(f_rub, strict)
    assert d.decision == UNKNOWN and "without contact evidence" in d.reason, d.as_dict()
    d = classify_window(f_cr, strict)
    assert d.decision == "crack" and "without contact evidence" in d.reason, d.as_dict()


@pytest.fixture(scope="module")
def paper_lateral():
    from _sim import recorded_arrays
    out = []
    for case in ("rub", "crack_rub"):
        a, fs = recorded_arrays(case, 4)
        out.append(window_features(a["lateral_y_m"], a["lateral_z_m"], None, fs, F_ROT,
                                   shaft_angle_deg=a["shaft_angle_deg"]))
    return out


# ----------------------------------------------------------------------------- novelty

def _toy_model(limit=2.0):
    """Two features, identity standardisation (c = 0, s = 1 in log10), classes at z = (0, 0) and (3, 0) with unit
    precision: the distance is the Euclidean distance to the nearer mean."""
    eye = np.eye(2).tolist()
    return NoveltyModel(features=("a", "b"), center=(0.0, 0.0), scale=(1.0, 1.0), z_min=(-10.0, -10.0),
                        z_max=(10.0, 10.0), floor=1e-12, classes={"h": {"mean": [0, 0], "precision": eye},
                                                                   "c": {"mean": [3, 0], "precision": eye}},
                        limit=limit)


def test_the_novelty_distance_is_the_mahalanobis_distance_to_the_nearest_class():
    m = _toy_model()
    r = m.assess({"a": 10 ** 2.5, "b": 10 ** 0.0})           # z = (2.5, 0): 0.5 from class c
    assert r["nearest"] == "c" and r["distance"] == pytest.approx(0.5) and not r["novel"]
    r = m.assess({"a": 10 ** 1.5, "b": 10 ** 4.0})           # z = (1.5, 4): sqrt(1.5^2 + 16) from either
    assert r["distance"] == pytest.approx(math.sqrt(1.5 ** 2 + 16), abs=1e-3) and r["novel"]
    assert r["farthest"] == "b"
    assert not m.assess({"a": 10 ** 1.5, "b": 10 ** 4.0}, factor=0.0)["novel"]        # 0: never
    # clipped to the tuning range: a value beyond it counts as the extreme, not farther
    assert m.assess({"a": 1.0, "b": 10 ** 50})["distance"] == pytest.approx(10.0, abs=1e-3)


def test_a_window_unlike_every_tuning_class_is_unknown_with_the_reason():
    """A window whose combination of features no class held: the score models would force a class, the
    novelty model says unknown, names the feature and keeps the fault states as they were."""
    rng = np.random.default_rng(5)
    # a 1X with strong 2X and 3X straight lines and a comb of impacts but no sub-harmonics, at 30 dB
    y = _noisy(np.cos(TH) + 0.8 * np.cos(2 * TH) + 0.8 * np.cos(3 * TH) + 0.5 * _impacts(3), 30.0, rng)
    z = _noisy(np.sin(TH), 30.0, rng)
    f = window_features(y, z, None, FS, F_ROT)
    d = classify_window(f)
    nov = d.novelty
    assert nov is not None and nov["limit"] > 0
    tight = DetectorConfig(novelty_factor=1e-3)
    d = classify_window(f, tight)
    assert d.decision == UNKNOWN and "unlike every class" in d.reason and nov["farthest"] in d.reason
    det = Detector(tight)
    before = dict(det.active)
    assert det.update(f).decision == UNKNOWN and det.active == before


def test_an_order_ratio_beyond_twice_the_largest_fitted_on_is_novel_though_clipping_hides_it():
    """Clipped, any value beyond the tuning range counts as the extreme seen (distance 0 here); an order ratio
    over RANGE_FACTOR x the largest value fitted on is novel all the same, a noise-floor ratio is not."""
    eye = np.eye(2).tolist()
    m = NoveltyModel(features=("lat_2x_1x", "lat_high_snr"), center=(0.0, 0.0), scale=(0.5, 0.5),
                     z_min=(-2.0, -2.0), z_max=(0.6, 0.6), floor=1e-6,
                     classes={"c": {"mean": [0.6, 0.6], "precision": eye}}, limit=3.0)
    highest = 10 ** 0.3                                   # c + s z_max = 0.3 decades: 2.0 (as the space's 2X)
    at_edge = m.assess({"lat_2x_1x": highest, "lat_high_snr": highest})
    assert at_edge["distance"] == pytest.approx(0.0, abs=1e-9) and not at_edge["novel"]
    assert at_edge["beyond"] is None
    just_in = m.assess({"lat_2x_1x": 0.99 * RANGE_FACTOR * highest, "lat_high_snr": 1e6})
    assert not just_in["novel"] and just_in["distance"] == pytest.approx(0.0, abs=1e-9)
    r = m.assess({"lat_2x_1x": 7.06, "lat_high_snr": 1.0e6})
    assert r["distance"] == pytest.approx(0.0, abs=1e-9) and r["novel"]
    assert r["beyond"] == {"feature": "lat_2x_1x", "value": 7.06, "highest": pytest.approx(highest, rel=1e-6)}
    assert not m.assess({"lat_2x_1x": 7.06, "lat_high_snr": 1.0}, factor=0.0)["novel"]      # 0: never


def test_a_2x_seven_times_the_1x_is_unknown_not_the_strongest_crack():
    """A 2X seven times the 1X (a severe coupling misalignment: the independent simulator's, a backward 2X
    circle), far beyond the 2X of the tuning space (at most half the 1X from a misalignment, twice from a
    crack): unknown, with the reason naming the ratio, not crack."""
    rng = np.random.default_rng(6)
    y = _noisy(np.cos(TH) + 7.0 * np.cos(2 * TH + 0.2), 30.0, rng)
    z = _noisy(np.sin(TH) - 7.0 * np.sin(2 * TH + 0.2), 30.0, rng)
    f = window_features(y, z, None, FS, F_ROT)
    assert f["lat_2x_1x"] == pytest.approx(7.0, rel=0.02)
    d = classify_window(f)
    assert d.decision == UNKNOWN, d.as_dict()
    assert d.novelty["beyond"]["feature"] in ("lat_2x_1x", "lat_2x_major") and "largest it was fitted on" in d.reason


def test_the_paper_cases_are_not_novel():
    """The paper's four cases (noise-free, not in the tuning space) lie within the novelty limit."""
    from _sim import recorded_arrays
    for case in ("healthy", "crack", "rub", "crack_rub"):
        a, fs = recorded_arrays(case, 4)
        f = window_features(a["lateral_y_m"], a["lateral_z_m"], a["torsional_rad"], fs, F_ROT,
                            shaft_angle_deg=a["shaft_angle_deg"])
        d = classify_window(f)
        assert d.decision == case and not d.novelty["novel"], d.as_dict()


# ----------------------------------------------------------------------------- baseline

def test_the_baseline_learns_n_windows_then_reports_the_change_in_its_own_spread():
    b = Baseline(3)
    names = ("a", "b")
    rows = [np.array([0.0, 1.0]), np.array([1.0, 1.0]), np.array([2.0, 1.0])]      # a: mean 1, std sqrt(2/3)
    states = [b.update(r, names, "lateral")["state"] for r in rows]
    assert states == ["learning 1/3", "learning 2/3", "ready"]
    r = b.update(np.array([1.0 + 2 * math.sqrt(2 / 3), 1.3]), names, "lateral")
    # a moved by 2 of its std; b (constant in the baseline) by 0.3 / SIGMA_MIN = 1.2
    want = math.sqrt((2.0 ** 2 + (0.3 / SIGMA_MIN) ** 2) / 2)
    assert r["change"] == pytest.approx(want, abs=1e-3)
    assert r["largest"] == "a" and r["largest_change"] == pytest.approx(2.0, abs=0.01)
    assert b.update(np.zeros(2), names, "full")["change"] is None                   # another mode: no change
    stored = Baseline.from_dict(b.as_dict())
    assert stored.update(np.array([1.0, 1.0]), names, "lateral")["change"] == pytest.approx(0.0, abs=1e-6)


def test_the_detector_reports_the_change_from_its_baseline():
    rng = np.random.default_rng(9)
    det = Detector(DetectorConfig(baseline_windows=4))
    for i in range(4):
        y, z = _noisy(np.cos(TH), 30.0, rng), _noisy(np.sin(TH), 30.0, rng)
        d = det.update(window_features(y, z, None, FS, F_ROT))
    assert d.baseline["state"] == "ready"
    y, z = _noisy(np.cos(TH), 30.0, rng), _noisy(np.sin(TH), 30.0, rng)
    same = det.update(window_features(y, z, None, FS, F_ROT)).baseline["change"]
    y = _noisy(np.cos(TH) + 0.3 * np.cos(2 * TH), 30.0, rng)
    z = _noisy(np.sin(TH) + 0.3 * np.sin(2 * TH), 30.0, rng)
    moved = det.update(window_features(y, z, None, FS, F_ROT)).baseline
    assert same < 3.0 and moved["change"] > 3 * same, (same, moved)


def test_bad_baseline_input_is_one_clear_error():
    with pytest.raises(ValueError, match="baseline_windows"):
        Baseline(-1)
    with pytest.raises(ValueError, match="baseline"):
        Baseline(2).as_dict()
    with pytest.raises(ValueError, match="baseline"):
        Detector(baseline=[1, 2])
    with pytest.raises(ValueError, match="DetectorConfig.novelty_factor"):
        DetectorConfig(novelty_factor=-1.0)


def test_every_feature_key_is_known():
    """The new comb feature is among the keys the detector checks."""
    assert "lat_comb_snr" in FEATURE_KEYS


def test_a_free_vibration_between_the_orders_is_contact_evidence_and_noise_is_not():
    """White noise: the strongest bin between the synchronous lines is ~8 x their median, below 30 in 40 windows
    of 40; a tone at 3.37X (a natural frequency rung by contacts at irregular times, not synchronous) 30 dB
    below the 1X stands far above: contact evidence."""
    cfg = DetectorConfig()
    vals = []
    for seed in range(40):
        rng = np.random.default_rng(100 + seed)
        y = np.cos(TH) + 0.05 * rng.standard_normal(N)
        z = np.sin(TH) + 0.05 * rng.standard_normal(N)
        vals.append(window_features(y, z, None, FS, F_ROT)["lat_ring_peak"])
    assert 3 < np.median(vals) < 15 and max(vals) < cfg.contact_ring_peak, vals
    rng = np.random.default_rng(2)
    ring = 0.03 * np.cos(3.37 * TH + 0.2)
    y = np.cos(TH) + ring + 0.005 * rng.standard_normal(N)
    z = np.sin(TH) + 0.005 * rng.standard_normal(N)
    f = window_features(y, z, None, FS, F_ROT)
    assert f["lat_ring_peak"] > 10 * cfg.contact_ring_peak, f["lat_ring_peak"]
    assert any("free vibration" in e for e in contact_evidence(f, "lateral", cfg))


def test_a_noise_free_stream_is_analysed_window_by_window():
    """A noise-free recording (a simulation's, or a clean synthetic one) goes through the pipeline: every complete
    window gets a decision, none is discarded for a non-finite feature."""
    from hht_monitor_node.pipeline import run_arrays
    n = 360 * 17
    ang = np.arange(n, dtype=float)
    th = np.deg2rad(ang)
    arrays = {"time_s": ang / FS, "shaft_angle_deg": ang, "lateral_y_m": 1e-5 * np.cos(th),
              "lateral_z_m": 1e-5 * np.sin(th)}
    results, pipe = run_arrays(arrays, FS)
    assert len(results) == 4 and pipe.n_discarded == 0
    assert all(r.decision == "healthy" for r in results), [r.decision for r in results]
