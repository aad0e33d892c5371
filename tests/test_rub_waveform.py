"""Periodicity measures of the rub-regime maps on known signals, and the study's bookkeeping."""
import math

import numpy as np
import pytest

from rotor_hht.studies import rub_waveform as P

TH = np.radians(np.arange(360 * 16))          # 16 revolutions, one sample per degree


def test_period_of_known_signals():
    one = np.cos(TH) + 0.3 * np.sin(3 * TH)
    two = one + 0.05 * np.cos(TH / 2 + 0.3)
    four = two + 0.02 * np.cos(TH / 4)
    assert P.period(one) == 1 and P.period(two) == 2 and P.period(four) == 4
    assert P.period(np.cos(TH * math.sqrt(2) / 3)) == 0              # quasi-periodic: none <= 8
    # the mismatch of a period-2 signal one revolution apart: max |2 * 0.05 cos(..)| / rms
    rms = np.sqrt(np.mean((two - two.mean()) ** 2))
    assert P.mismatch(two, 1) == pytest.approx(0.1 / rms, rel=1e-3)
    assert P.mismatch(two, 2) < 1e-12


def test_half_x_ratio_and_half_orders():
    y = 1e-4 + 1e-6 * np.cos(TH) + 0.08e-6 * np.cos(TH / 2) + 0.03e-6 * np.sin(2.5 * TH)
    assert P.half_x_ratio(y) == pytest.approx(0.08, rel=1e-9)
    assert P.half_order_ratio(y) == pytest.approx(0.08, rel=1e-9)
    o, a = P.order_amplitudes(y)
    assert a[np.argmin(np.abs(o - 2.5))] == pytest.approx(0.03e-6, rel=1e-9)
    with pytest.raises(ValueError, match="whole multiples"):
        P.half_x_ratio(y[:360 * 3])                                  # 1/2X not on a bin


def test_poincare_and_contact_spans():
    y = np.cos(TH / 2)
    assert np.allclose(P.poincare(y), [(-1) ** k for k in range(16)])
    c = np.zeros(720, dtype=bool)
    c[[10, 11, 12, 40, 359, 360 + 100, 360 + 101]] = True
    assert P.contact_spans(c) == [[(10, 12), (40, 40), (359, 359)], [(100, 101)]]
    with pytest.raises(ValueError, match="whole revolutions"):
        P.poincare(np.zeros(100))


def test_interference_and_preset_bookkeeping():
    """h = offset - 0.159 um (spec: sag + orbit 0.16 um short of the clearance), and the study's
    PRESET is the config preset, so `preset_numerics` checks what users run."""
    from rotor_hht.studies.rub_regime import PRESET, _cfg, interference_m
    from rotor_sim_node.model.config import preset
    h0 = interference_m(_cfg({"changes": {"rub.offset_y_m": 0.0}}))
    assert h0 == pytest.approx(-0.16e-6, abs=0.01e-6)
    h1 = interference_m(_cfg({"changes": {"rub.offset_y_m": 1.0e-6}}))
    assert h1 - h0 == pytest.approx(1.0e-6, rel=1e-6)
    cfg = preset("paper", "rub")
    assert PRESET == {"damping.ratio": cfg.damping.ratio, "damping.torsional_ratio": cfg.damping.torsional_ratio,
                      "rub.offset_y_m": cfg.rub.offset_y_m}


def test_maps_are_well_formed():
    import json

    from rotor_hht.studies.rub_regime import MAP_TITLES, MAPS, map_points
    for name in MAPS:
        pts = map_points(name)["points"]
        keys = [json.dumps(p, sort_keys=True) for p in pts]
        assert len(set(keys)) == len(keys) and name in MAP_TITLES
    with pytest.raises(ValueError, match="map = 'nope' is invalid"):
        map_points("nope")


def test_one_point_runs_serially_on_the_engine(tmp_path):
    from rotor_hht.engine import run_batches
    from rotor_hht.studies.rub_regime import evaluate_batch
    pt = {"changes": {"damping.ratio": 0.02, "rub.offset_y_m": 0.5e-6}, "min_warm": 2, "n_tau": 0,
          "revolutions": 4}
    (rec,) = run_batches(evaluate_batch, [pt], workers=0)
    assert rec["warmup_revolutions"] == 2 and len(rec["poincare_y_m"]) == 4
    assert rec["contact_fraction"] > 0 and "error" not in rec
