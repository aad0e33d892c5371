"""Fault onset streams (detection delay, false alarms) and the IMF-stability statistics."""
from __future__ import annotations

import numpy as np
import pytest


def test_a_rub_that_starts_mid_stream_is_flagged_and_a_healthy_stream_is_quiet():
    from rotor_hht.studies.onset import healthy_stream, onset_stream
    r = onset_stream("rub_onset", 0, 30.0, pre=2, post=3)
    assert r["first_contact_window"] == r["onset_window"]           # contact starts in the window of the change
    assert r["delay_windows"] is not None and 0 <= r["delay_windows"] <= 3
    assert r["flagged_before"] == 0
    assert [w["index"] for w in r["windows"]] == list(range(r["windows"][0]["index"], r["onset_window"] + 4))
    h = healthy_stream(1, 30.0, minutes=0.1)
    assert h["windows"] >= 8 and h["contact_samples"] == 0
    assert h["alarms"] == 0 and h["windows_not_healthy"] == 0


def test_bad_scenario_is_one_clear_error():
    from rotor_hht.studies.onset import onset_stream, run_onset
    with pytest.raises(ValueError, match="scenario = 'nope' is invalid"):
        onset_stream("nope", 0, 30.0)
    with pytest.raises(ValueError, match="hours = 0 is invalid"):
        run_onset(hours=0)


def test_imf_statistics_of_known_decompositions():
    from rotor_hht.studies.imf_stability import decompose, window_stats
    n = 1440
    th = 2 * np.pi * 4 * np.arange(n) / n                       # four revolutions
    one = np.cos(th)
    two = np.cos(8 * th)
    # 1X alone in the second IMF: purity 1; split in halves over two IMFs: purity 1/4 (power of half the amplitude)
    s = window_stats(np.array([two, one]), one + two, th)
    assert s == {"n_imf": 2, "onex_imf": 1, "onex_purity": pytest.approx(1.0)}
    s = window_stats(np.array([0.5 * one, 0.5 * one + two]), one + two, th)
    assert s["onex_purity"] == pytest.approx(0.25)
    # the monitor's EMD separates a tone at 1X from one at 8X
    imfs = decompose((one + two) / np.std(one + two), "emd", 360.0 * 14.64, 14.64)
    st = window_stats(imfs, (one + two) / np.std(one + two), th)
    assert st["onex_purity"] > 0.95
    with pytest.raises(ValueError, match="method = 'x' is invalid"):
        decompose(one, "x", 1.0, 1.0)


def test_masked_sifting_with_order_masks_separates_the_orders():
    from hht_monitor_node.hht import hht
    from hht_monitor_node.hht.emd import emd, order_mask_freqs, resolve_options
    from rotor_hht.studies.imf_stability import window_stats
    n, fs, f_rot = 1440, 360.0 * 14.64, 14.64
    th = 2 * np.pi * 4 * np.arange(n) / n
    x = np.cos(th) + 0.5 * np.cos(2 * th + 0.4) + 0.2 * np.cos(7 * th)
    masks = order_mask_freqs(fs, f_rot)
    assert masks[0] == pytest.approx(32 * np.sqrt(2) * f_rot / fs) and len(masks) == 7
    imfs, res = emd(x, method="mask", mask_freqs=masks)
    assert imfs.shape == (7, n) and np.allclose(imfs.sum(axis=0) + res, x)
    assert window_stats(imfs, x, th)["onex_purity"] > 0.75         # 1X mostly in one IMF, 2X in another
    r = hht(x, fs, **resolve_options({"method": "mask"}, fs, f_rot))
    assert r.n_imf == 7
    with pytest.raises(ValueError, match="mask_freqs = None is invalid"):
        emd(x, method="mask")
