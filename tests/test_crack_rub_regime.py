"""The crack_rub maps of the rub-regime study: contact arcs, the paper-like target, the map definitions,
and two real points whose answer is known without the maps (permanent contact, no contact)."""
import json

import numpy as np
import pytest

from rotor_hht.studies import crack_rub_regime as C
from rotor_hht.studies import rub_regime as R
from rotor_hht.studies import rub_waveform as W


def _contact(revs):
    """Contact samples from per-revolution lists of (first, last) degree spans."""
    c = np.zeros(360 * len(revs), dtype=bool)
    for k, spans in enumerate(revs):
        for a, b in spans:
            c[360 * k + a:360 * k + b + 1] = True
    return c


def test_contact_arcs_count_a_span_through_zero_once():
    a = W.contact_arcs(_contact([[(60, 290)], [(0, 20), (100, 102), (300, 359)]]))
    # revolution 2: 300-359 and 0-20 are one 81-degree arc through 0 deg, plus a bounce
    assert a["spans_per_rev"] == [1, 2]
    assert a["longest_arc_deg"] == [81, 231]
    assert a["arc_last_deg"] == [300, 20]
    full = W.contact_arcs(np.ones(720, dtype=bool))
    assert full["spans_per_rev"] == [1, 1] and full["longest_arc_deg"] == [360, 360]
    none = W.contact_arcs(np.zeros(720, dtype=bool))
    assert none["spans_per_rev"] == [0, 0] and none["arc_last_deg"] is None


def _rec(period=1, spans=(1, 1), arc=(230, 230), revs_in_contact=4, contact=0.6):
    return {"period": period, "spans_per_rev": list(spans), "longest_arc_deg": list(arc),
            "revolutions_in_contact": revs_in_contact, "poincare_y_m": [0.0] * 4, "contact_fraction": contact}


def test_paper_like_target():
    assert C.paper_like(_rec())                                        # the paper: one 230-degree arc, period 1
    assert not C.paper_like(_rec(spans=(3, 3))) and C.long_arc_period1(_rec(spans=(3, 3)))   # bounces beside it
    assert not C.paper_like(_rec(period=2))
    assert not C.paper_like(_rec(arc=(100, 100)))                      # too short
    assert not C.paper_like(_rec(arc=(360, 360), contact=1.0))         # permanent contact
    assert not C.paper_like(_rec(revs_in_contact=3))                   # a revolution without contact
    assert not C.paper_like({**_rec(), "error": "diverged"})


def test_map_definitions_cover_the_stated_ranges():
    offsets = sorted({p["changes"]["rub.offset_y_m"] for p in R.map_points("crack_rub_offset_zeta_rayleigh")["points"]})
    assert offsets[0] == pytest.approx(-4e-6) and offsets[-1] == pytest.approx(3e-6) and len(offsets) == 71
    for name in C.CRACK_RUB_MAPS:
        pts = R.map_points(name)["points"]
        keys = [json.dumps(p, sort_keys=True) for p in pts]
        assert len(set(keys)) == len(keys) and name in C.CRACK_RUB_TITLES and name.startswith("crack_rub_")
        assert all(p["changes"]["damping.torsional_ratio"] == 0.02 for p in pts)
        cases = {p["case"] for p in pts}
        if "_joint_" in name:               # each setting once with each case
            assert cases == {"rub", "crack_rub"}
            n = {c: {json.dumps(p["changes"], sort_keys=True) for p in pts if p["case"] == c} for c in cases}
            assert n["rub"] == n["crack_rub"]
        else:
            assert cases == {"crack_rub"}

    def values(name, field):
        return sorted({p["changes"][field] for p in R.map_points(name)["points"]})
    zetas = values("crack_rub_offset_zeta_rayleigh", "damping.ratio")
    assert len(zetas) == 11 and zetas[0] == 0.0025 and zetas[-1] == 0.06 and set(R.ZETAS) <= set(zetas)
    assert values("crack_rub_offset_zeta_modal", "damping.form") == ["modal"]
    assert values("crack_rub_offset_cs_z2", "rub.contact_damping_n_s_m") == R.CS
    speeds = values("crack_rub_offset_speed_z035", "speed_hz")
    assert len(speeds) == 11 and speeds[0] == pytest.approx(0.95 * 14.64, abs=1e-3) \
        and speeds[-1] == pytest.approx(1.05 * 14.64, abs=1e-3)


def _run(offset_m):
    pt = {"case": "crack_rub", "changes": {"damping.ratio": 0.02, "damping.torsional_ratio": 0.02,
                                           "rub.offset_y_m": offset_m}, "revolutions": 8}
    (rec,) = R.evaluate_batch([pt])
    assert "error" not in rec
    return rec


def test_stator_far_above_is_permanent_contact():
    """Stator 5 um above the bearing line: the cracked disc (sag 105.8 um, clearance 107 um) stays pressed
    into it all the time, one 360-degree arc, and that is not the paper's regime."""
    r = _run(5e-6)
    assert r["contact_fraction"] == 1.0 and r["spans_per_rev"] == [1, 1] and r["longest_arc_deg"] == [360, 360]
    assert r["period"] == 1 and not C.paper_like(r) and C._classes(r) == 3


def test_stator_far_below_never_touches_and_is_period_1():
    """Stator 50 um below: the cracked orbit (radius about 12 um) never reaches it: the breathing crack
    alone, period-1 (harmonics of 1X only, no 1/2X)."""
    r = _run(-50e-6)
    assert r["contact_fraction"] == 0.0 and r["spans_per_rev"] == [0, 0] and r["arc_last_deg"] is None
    assert r["period"] == 1 and r["half_x_ratio"] < 1e-6 and r["interference_m"] < -40e-6
    assert "longest arc" not in C.summarise_crack_rub("x", [r])        # no contact: no arc to report
