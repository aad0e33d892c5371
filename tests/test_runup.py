"""Run-up and coast-down: order tracking, Bode against the harmonic solution, critical speeds, zones.

Independent answers: known synthetic order signals; the steady harmonic solution of the same
matrices (as tests/test_model.py); the first critical speed from the modal analysis (1X meets
the forward mode); the known effect of the sweep rate on a resonance passage (the peak comes
later on a run-up, earlier on a coast-down, and lower, the faster the sweep: Lewis 1932); the
crack's 2X and 3X resonances at half and a third of the critical speed, bracketed by the
open-crack frequency (42.53 Hz, docs/model-formulas.md) and the uncracked one; zone boundaries
k / sqrt(n) computed by hand, and the zone of a known S_pp at a known speed from them.
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from hht_monitor_node.order_tracking import track_orders
from hht_monitor_node.orders import window_orders, wrap_phase_deg
from hht_monitor_node.vold_kalman import non_synchronous, track_orders_vk, vk_gain
from hht_monitor_node.zones import ZoneLimits, assess, limits_from_params, zone_status, zone_track
from rotor_sim_node.model.assembly import V, W, assemble
from rotor_sim_node.model.config import preset
from rotor_sim_node.model.critical import critical_speed
from rotor_sim_node.model.varspeed import run_profile

FS = 2000.0         # output rate of the simulated runs (Hz)
SPS = 5             # steps a sample: dt = 100 us (Newmark period error ~1e-4 at the first critical)
OPEN_CRACK_STRONG_HZ = 42.53        # docs/model-formulas.md: first bending with the crack fully open
#: ISO 7919-3 Annex A: zone boundaries S_pp = k / sqrt(n) um, n in r/min
K_AB, K_BC, K_CD = 4800.0, 9000.0, 13200.0


def _iso_zone(s_pp_um: float, speed_hz: float) -> str:
    """The zone by hand: S_pp against the boundaries k / sqrt(n) at n = 60 x speed r/min."""
    root_n = math.sqrt(60.0 * speed_hz)
    return "A" if s_pp_um < K_AB / root_n else "B" if s_pp_um < K_BC / root_n else "C" if s_pp_um < K_CD / root_n \
        else "D"


def _near_a_boundary(s_pp_um: float, speed_hz: float, rel: float = 1e-9) -> bool:
    root_n = math.sqrt(60.0 * speed_hz)
    return any(abs(s_pp_um - k / root_n) <= rel * s_pp_um for k in (K_AB, K_BC, K_CD))


def _cfg(case="healthy"):
    """The paper case at 2 % lateral damping (not the preset's 0.35 %): the ramps below are slow
    against the decay time 1/(zeta w) at the critical speed only with that much damping (at the
    preset's 0.35 % it is 1 s, and 0.1 Hz/s crosses the half-power band 2 zeta f = 0.3 Hz in 3 s:
    not quasi-steady). The integrator is tested, not the preset."""
    return preset("paper", case).replace(**{"integration.warmup_revolutions": 20.0, "damping.ratio": 0.02})


def _track(res):
    return track_orders(res.time_s, res.shaft_angle_deg, {"y": res.lateral_y_m, "z": res.lateral_z_m})


def _harmonic_y(cfg, f_hz):
    """Complex disc y amplitude of the steady unbalance response at f_hz (the frequency-domain solve)."""
    s = assemble(cfg)
    out = []
    for f in np.atleast_1d(f_hz):
        w = 2 * math.pi * f
        me = cfg.disc.mass_kg * cfg.unbalance.eccentricity_m * w * w
        F = np.zeros(s.n, complex)
        F[s.index(cfg.disc.node, V)] = me
        F[s.index(cfg.disc.node, W)] = -1j * me
        out.append(np.linalg.solve(s.K - w * w * s.M + 1j * w * (s.C + w * s.Gt), F)[s.index(cfg.disc.node, V)])
    return np.array(out)


@pytest.fixture(scope="module")
def slow():
    """Linear (healthy) rotor through the first critical speed at 0.1 Hz/s."""
    res = run_profile(_cfg(), "ramp:42:46:40", FS, steps_per_sample=SPS)
    return res, _track(res)


@pytest.fixture(scope="module")
def critical():
    return critical_speed(_cfg(), 1.0)


# ----------------------------------------------------------------------------- order tracking itself
def test_order_tracking_recovers_known_orders_through_a_ramp():
    fs = 3000.0
    t = np.arange(int(4.0 * fs)) / fs
    th = 2 * np.pi * (10.0 * t + 0.5 * 5.0 * t * t)                 # 10 -> 30 Hz
    comp = {0.5: (0.3, -40.0), 1.0: (2.0, -75.0), 2.0: (0.7, 20.0), 3.0: (0.2, -150.0)}
    x = 0.1 + sum(a * np.cos(k * th + np.radians(p)) for k, (a, p) in comp.items())
    tr = track_orders(t, np.degrees(np.mod(th, 2 * np.pi)), {"x": x})      # a wrapped keyphasor angle
    for k, (a, p) in comp.items():
        i = tr.index(k)
        assert tr.amplitude["x"][:, i] == pytest.approx(a, rel=2e-3), k
        d = wrap_phase_deg(tr.phase_deg["x"][:, i] - p + 180.0) + 180.0       # in (-180, 180]
        np.testing.assert_allclose(d, 0.0, atol=0.3)
    want_speed = np.interp(tr.time_s, t, 10.0 + 5.0 * t)
    assert tr.speed_hz == pytest.approx(want_speed, rel=1e-3)
    w = window_orders(np.degrees(th[:int(0.4 * fs)]), {"x": x[:int(0.4 * fs)]}, revolutions=4)
    assert w["x"]["1X"]["amplitude"] == pytest.approx(2.0, rel=5e-3)
    with pytest.raises(ValueError, match="shaft_angle_deg"):
        track_orders(t, np.degrees(th[::-1]), {"x": x})
    with pytest.raises(ValueError, match="orders"):
        track_orders(t, np.degrees(th), {"x": x}, orders=(0.25,), revs=2)


# ----------------------------------------------------------------------------- Vold-Kalman tracking
def test_vold_kalman_band_is_the_closed_form():
    """A tone B from the order passes with gain 1/sqrt(2), one 3B away with 1 / (1 + (sqrt(2) - 1) 3^4)
    (the filter's steady response, module notes); the order itself with gain 1."""
    fs, f, B = 2000.0, 20.0, 0.8
    t = np.arange(int(30.0 * fs)) / fs
    th = np.degrees(2 * np.pi * f * t)
    for off, want in ((0.0, 1.0), (B, 1 / math.sqrt(2)), (3 * B, 1 / (1 + (math.sqrt(2) - 1) * 81))):
        x = np.cos(2 * np.pi * (f + off) * t)
        vk = track_orders_vk(t, th, {"x": x}, orders=(1.0,), bandwidth_hz=B, min_rate_per_order=50.0)
        got = np.abs(vk.envelopes["x"][:, 0])
        sel = (vk.time_s > 10) & (vk.time_s < 20)
        # for a small step the discrete gain is the continuous closed form
        assert vk_gain(off, B, vk.fs) == pytest.approx(want, rel=2e-3)
        assert got[sel] == pytest.approx(want, rel=0.01), (off, got[sel].min(), got[sel].max())


def _runup_with_free_vibration():
    """Known orders through a 5 -> 59 Hz ramp plus a decaying free vibration at 43.9 Hz that starts when
    1X passes it (what a rotor does after its critical speed), 60 units 0-peak: larger than every order."""
    fs, T, f0, f1 = 5270.4, 24.0, 5.0, 59.0
    t = np.arange(int(T * fs)) / fs
    a = (f1 - f0) / T
    th = 2 * np.pi * (f0 * t + 0.5 * a * t * t)
    sp = f0 + a * t

    def bump(c, w):
        return np.exp(-0.5 * ((sp - c) / w) ** 2)
    amp = {0.5: 2.0 + 0 * t, 1.0: 5.0 + 20 * bump(44.5, 1.5), 2.0: 1.0 + 4 * bump(22.0, 1.0),
           3.0: 0.5 + 2 * bump(14.6, 0.7)}
    phase = {0.5: 30.0, 1.0: -60.0, 2.0: 10.0, 3.0: -120.0}
    fn, tau = 43.9, 1.0
    tc = (fn - f0) / a
    free = 60.0 * 0.5 * (1 + np.tanh((t - tc) / 0.15)) * np.exp(-np.maximum(t - tc, 0) / tau) * np.sin(2 * np.pi * fn * t)
    x = sum(amp[k] * np.cos(k * th + np.radians(phase[k])) for k in amp) + free
    return t, th, x, amp, phase, fn


def test_vold_kalman_recovers_known_orders_beside_a_free_vibration():
    t, th, x, amp, phase, fn = _runup_with_free_vibration()
    vk = track_orders_vk(t, np.degrees(th), {"x": x})
    tr = vk.track
    for i, k in enumerate(tr.orders):
        want = np.interp(tr.time_s, t, amp[k])
        ok = tr.settled[:, i]
        off = np.abs(k * tr.speed_hz - fn)                       # how far the order is from the free vibration
        err = np.abs(tr.amplitude["x"][:, i] / want - 1)
        dph = wrap_phase_deg(tr.phase_deg["x"][:, i] - phase[k] + 180.0) + 180.0
        if k != 1.0:                                             # never near 43.9 Hz while it rings
            assert err[ok].max() < 0.01, (k, err[ok].max())
            np.testing.assert_allclose(dph[ok], 0.0, atol=1.0)
        else:
            # 1X passes the free vibration: what leaks in is the filter's closed-form gain at the offset
            # (half-bandwidth sqrt(2.25 Hz/s) = 1.5 Hz) times the free vibration's amplitude then
            b1 = vk.bandwidth_hz["1X"][1]
            assert b1 == pytest.approx(1.5, rel=1e-3)
            free = 60.0 * np.exp(-np.maximum(tr.time_s - (fn - 5.0) / 2.25, 0.0))
            leak = vk_gain(off, b1, vk.fs) * free / want
            far = ok & (off > 2.0 * b1)
            assert np.all(err[far] <= 1.3 * leak[far] + 0.003), np.max(err[far] - 1.3 * leak[far])
            assert err[ok & (off > 8.0)].max() < 0.005
        if k != 0.5:                                             # 0.5X is flat: its largest value means nothing
            assert tr.peaks("x")[f"{k:g}X"]["speed_hz"] == pytest.approx({1.0: 44.5, 2.0: 22.0, 3.0: 14.6}[k],
                                                                         abs=0.3), k
    comps = non_synchronous(vk, "x")
    assert comps[0]["fixed_frequency"] and comps[0]["frequency_hz"] == pytest.approx(fn, abs=0.05)
    # the block tracker, for contrast, lets the free vibration into every order (0.5X, 2X, 3X off by > 50 %
    # after the critical speed) and takes it for the 0.5X peak
    bt = track_orders(t, np.degrees(th), {"x": x})
    for i, k in enumerate(bt.orders):
        if k != 1.0:
            assert np.max(np.abs(bt.amplitude["x"][:, i] / np.interp(bt.time_s, t, amp[k]) - 1)) > 0.5, k
    assert bt.peaks("x")["0.5X"]["speed_hz"] == pytest.approx(46.5, abs=1.0)


def test_runup_report_names_the_free_vibration_and_the_sub_critical_resonances():
    from hht_monitor_node.runup import analyze_runup, format_runup
    t, th, x, amp, phase, fn = _runup_with_free_vibration()
    rec = {"time_s": t, "shaft_angle_deg": np.degrees(th), "lateral_y_m": 1e-6 * x,
           "lateral_z_m": 1e-6 * np.roll(x, 7), "segments": [(0, t.size)], "fs_values": [5270.4],
           "source": "synthetic.npz", "clearance": None}
    rep = analyze_runup(rec, None, figures=False)
    ns = rep["non_synchronous"]["lateral_y_m"]
    assert ns[0]["frequency_hz"] == pytest.approx(fn, abs=0.05) and "not an order" in ns[0]["note"]
    # its amplitude where it is told apart from 1X, two half-bands (2 x 1.5 Hz) past it: 3 / 2.25 s after
    # the crossing, 60 exp(-1.33) = 15.8
    assert ns[0]["amplitude"] == pytest.approx(60.0 * math.exp(-3.0 / 2.25), rel=0.25)
    pk = rep["peaks"]["lateral_y_m"]
    assert pk["1X"]["kind"].startswith("critical speed (1X resonance")
    for o, s_hz, a_um in (("2X", 22.0, 5.0), ("3X", 14.6, 2.5)):
        assert pk[o]["speed_hz"] == pytest.approx(s_hz, abs=0.3) and pk[o]["amplitude"] == pytest.approx(a_um, rel=0.01)
        assert pk[o]["kind"].startswith(f"sub-critical resonance: {o} meets the critical speed at 1/{o[0]}")
    text = format_runup(rep)
    import re
    assert re.search(r"not an order: 43\.(8[5-9]|9[0-5]) Hz", text), text
    assert "sub-critical resonance: 2X" in text and "sub-critical resonance: 3X" in text
    # no order is labelled at the free vibration's time
    t_free = ns[0]["time_s"]
    assert all(not (t_free[0] <= v["time_s"] <= t_free[1]) for o, v in pk.items() if o != "1X")


def test_vold_kalman_follows_the_harmonic_solution_on_a_slow_ramp(slow):
    res, _ = slow
    vk = track_orders_vk(res.time_s, res.shaft_angle_deg, {"y": res.lateral_y_m})
    tr = vk.track
    ok = tr.settled[:, tr.index(1)]
    X = _harmonic_y(_cfg(), tr.speed_hz[ok])
    amp = tr.amplitude["y"][ok, tr.index(1)]
    ph = tr.phase_deg["y"][ok, tr.index(1)]
    err_a = np.max(np.abs(amp / np.abs(X) - 1))
    print(f"Vold-Kalman 1X against the harmonic solution: amplitude within {100 * err_a:.2f} %")
    assert err_a < 0.02
    d = ph - np.degrees(np.unwrap(np.angle(X)))
    np.testing.assert_allclose(d - 360.0 * np.round(d[0] / 360.0), 0.0, atol=3.0)


# ----------------------------------------------------------------------------- linear rotor, Bode
def test_slow_ramp_bode_equals_the_harmonic_solution(slow):
    res, tr = slow
    cfg = _cfg()
    X = _harmonic_y(cfg, tr.speed_hz)
    amp = tr.amplitude["y"][:, tr.index(1)]
    ph = tr.phase_deg["y"][:, tr.index(1)]
    err_a = np.max(np.abs(amp / np.abs(X) - 1))
    err_p = np.max(np.abs(ph - np.degrees(np.unwrap(np.angle(X)))))
    print(f"1X Bode against the harmonic solution, {tr.speed_hz.min():.2f}-{tr.speed_hz.max():.2f} Hz: "
          f"amplitude within {100 * err_a:.2f} %, phase within {err_p:.2f} deg")
    assert err_a < 0.02
    np.testing.assert_allclose(ph, np.degrees(np.unwrap(np.angle(X))), atol=3.0)


def test_slow_ramp_peak_at_the_first_critical_and_phase_through_minus_90(slow, critical):
    _, tr = slow
    assert 43.5 < critical < 44.3                               # the spec's 43.906 Hz with gyroscopics
    pk = tr.peaks("y")["1X"]
    assert not pk["at_edge"]
    assert pk["speed_hz"] == pytest.approx(critical, rel=0.005)
    o = np.argsort(tr.speed_hz)
    ph = np.interp(critical, tr.speed_hz[o], tr.phase_deg["y"][o, tr.index(1)])
    print(f"first critical {critical:.4f} Hz; 1X peak at {pk['speed_hz']:.4f} Hz "
          f"({100 * (pk['speed_hz'] / critical - 1):+.3f} %); phase at the critical {ph:.2f} deg")
    assert ph == pytest.approx(-90.0, abs=3.0)
    assert tr.phase_deg["y"][0, tr.index(1)] > -45 and tr.phase_deg["y"][-1, tr.index(1)] < -135


def test_a_fast_ramp_shifts_the_peak_late_on_run_up_and_early_on_coast_down(slow):
    _, tr_slow = slow
    f0 = tr_slow.peaks("y")["1X"]["speed_hz"]
    a0 = tr_slow.peaks("y")["1X"]["amplitude"]
    up = _track(run_profile(_cfg(), "ramp:35:52:1.7", FS, steps_per_sample=SPS)).peaks("y")["1X"]     # 10 Hz/s
    down = _track(run_profile(_cfg(), "ramp:52:35:1.7", FS, steps_per_sample=SPS)).peaks("y")["1X"]
    print(f"1X peak: 0.1 Hz/s {f0:.3f} Hz ({a0 * 1e6:.1f} um); 10 Hz/s run-up {up['speed_hz']:.3f} Hz "
          f"({up['amplitude'] * 1e6:.1f} um), coast-down {down['speed_hz']:.3f} Hz ({down['amplitude'] * 1e6:.1f} um)")
    assert up["speed_hz"] > 1.01 * f0 and down["speed_hz"] < 0.99 * f0
    assert up["amplitude"] < a0 and down["amplitude"] < a0


# ----------------------------------------------------------------------------- cracked rotor
def test_cracked_rotor_2x_and_3x_peak_where_they_cross_the_first_critical():
    cfg = _cfg("crack")
    tr = _track(run_profile(cfg, "ramp:12:25:26", FS, steps_per_sample=SPS))      # 0.5 Hz/s
    closed = {k: critical_speed(_cfg(), float(k)) for k in (2, 3)}                 # uncracked rotor
    for k, name in ((2, "2X"), (3, "3X")):
        for ch in ("y", "z"):
            pk = tr.peaks(ch, speed_range=(12.5, 24.5))[name]
            print(f"crack {name} {ch}: peak {pk['speed_hz']:.3f} Hz, critical / {k} = {closed[k]:.3f} Hz "
                  f"({100 * (pk['speed_hz'] / closed[k] - 1):+.2f} %)")
            assert not pk["at_edge"]
            assert pk["speed_hz"] == pytest.approx(closed[k], rel=0.01), (name, ch, pk)
            # a breathing crack is stiffer than an open one and softer than none
            assert OPEN_CRACK_STRONG_HZ / k * 0.995 < pk["speed_hz"] < closed[k] * 1.005, (name, ch)
    # and the crack's 2X resonance is a real resonance: well above its level away from it
    i2 = tr.index(2)
    far = tr.amplitude["y"][np.abs(tr.speed_hz - 18.0) < 0.3, i2].mean()
    assert tr.peaks("y")["2X"]["amplitude"] > 5 * far


# ----------------------------------------------------------------------------- zones
def test_zone_boundaries_and_levels_with_known_inputs():
    lim = ZoneLimits()
    f = 50.0                                        # 3000 r/min
    b = lim.boundaries_um(f)
    assert (b["A/B"], b["B/C"], b["C/D"]) == pytest.approx((K_AB / math.sqrt(3000), K_BC / math.sqrt(3000),
                                                            K_CD / math.sqrt(3000)))
    th = np.linspace(0, 4 * np.pi, 800, endpoint=False)
    for spp, zone, level in ((50.0, "A", "OK"), (100.0, "B", "OK"), (200.0, "C", "WARN"), (300.0, "D", "ERROR")):
        y = -1e-4 + 0.5 * spp * 1e-6 * np.cos(th)            # static sag + 1X: S_pp = spp in y
        z = 0.25 * spp * 1e-6 * np.sin(th)
        r = assess(y, z, f, lim)
        assert r["probes"]["Y"]["s_pp_um"] == pytest.approx(spp, rel=1e-4)
        assert r["probes"]["Z"]["s_pp_um"] == pytest.approx(spp / 2, rel=1e-4)
        assert (r["zone"], r["level"], r["probe_max"]) == (zone, level, "Y")
        assert _iso_zone(spp, f) == zone and r["probes"]["Z"]["zone"] == _iso_zone(spp / 2, f)
    # a probe at 45 deg sees y cos 45 + z sin 45
    y, z = 1e-5 * np.cos(th), 1e-5 * np.sin(th)
    r = assess(y, z, 20.0, probes=(("X45", 45.0),))
    assert r["probes"]["X45"]["s_pp_um"] == pytest.approx(20.0, rel=1e-4)
    assert r["in_speed_range"] is True                        # 1200 r/min: inside 1000 .. 30000
    for speed_hz, inside in ((10.0, False), (1000 / 60, True), (500.0, True), (501.0, False)):
        assert assess(y, z, speed_hz)["in_speed_range"] is inside, speed_hz      # 600, 1000, 30000, 30060 r/min
    # alarm and trip factors
    strict = ZoneLimits(alarm_factor=0.5, trip_factor=0.5)
    r = assess(-1e-4 + 0.5 * 100e-6 * np.cos(th), 0 * th, f, strict)          # 100 um > 0.5 x B/C = 82 um
    assert r["alarm"] and not r["trip"] and r["level"] == "WARN" and r["zone"] == "B"
    st = zone_status(r, hardware_id="rotor")
    v = {kv["key"]: kv["value"] for kv in st["values"]}
    assert st["level"] == 1 and st["name"] == "hht_monitor_node: rotor shaft vibration" and "zone B" in st["message"]
    assert float(v["s_pp_um.Y"]) == pytest.approx(100.0, rel=1e-4) and v["zone"] == "B"
    assert float(v["limit_um.B/C"]) == pytest.approx(9000 / math.sqrt(3000), rel=1e-5)
    assert limits_from_params({"zones.k_ab": 4000.0}).k_ab == 4000.0
    with pytest.raises(ValueError, match="zones.k_bc"):
        ZoneLimits(k_bc=100.0)
    with pytest.raises(ValueError, match="speed_hz"):
        assess(y, z, -1.0)


def test_zone_track_of_a_run(slow):
    res, _ = slow
    zt = zone_track(res.time_s, res.shaft_angle_deg, res.lateral_y_m, res.lateral_z_m)
    i = int(np.argmax(zt["s_pp_um"]["Y"]))
    assert zt["speed_hz"][i] == pytest.approx(44.0, abs=0.3)
    amp = np.abs(_harmonic_y(_cfg(), zt["speed_hz"][i]))[0]
    assert zt["s_pp_um"]["Y"][i] == pytest.approx(2e6 * amp, rel=0.03)    # S_pp = 2 x the 1X amplitude
    # at the peak the harmonic S_pp (434 um at 44 Hz) is beyond the C/D boundary 13200 / sqrt(2640) = 257 um
    assert 2e6 * amp > K_CD / math.sqrt(60.0 * zt["speed_hz"][i]) and zt["zone"][i] == "D"
    # every revolution's zone is the one its S_pp (the larger of the two probes) and speed give by hand
    worst = np.maximum(zt["s_pp_um"]["Y"], zt["s_pp_um"]["Z"])
    assert len(zt["zone"]) == len(zt["speed_hz"]) == worst.size > 1000
    checked = 0
    for zone, spp, f in zip(zt["zone"], worst, zt["speed_hz"]):
        if not _near_a_boundary(spp, f):
            assert zone == _iso_zone(spp, f), (zone, spp, f)
            checked += 1
    assert checked >= worst.size - 3
    assert {"B", "C", "D"} <= set(zt["zone"]) <= set("ABCD")          # 42 -> 46 Hz climbs to D and back


# ----------------------------------------------------------------------------- the monitor through a ramp
def test_monitor_keeps_analysing_through_a_speed_change_at_a_fixed_rate():
    from hht_monitor_node.pipeline import MonitorPipeline
    from rotor_sim_node.chunks import stream_to_chunks
    from rotor_sim_node.model.speed_stream import make_stream
    cfg = preset("paper", "crack").replace(**{"integration.warmup_revolutions": 5.0,
                                              "integration.steps_per_degree": 10})
    s = make_stream(cfg, "reduced", output_rate_hz=5270.4, max_accel_hz_s=4.0)
    pipe = MonitorPipeline(torsional_hz=95.35)      # as a user gives it from the rotor's modal analysis
    out, y, z = [], [], []
    for i in range(120):                             # 2 s: 14.64 -> 18 Hz from chunk 20 on
        if i == 20:
            s.set_speed(18.0)
        c = s.next(90)
        vib, _ = stream_to_chunks(c, s.sample_rate_hz)
        assert vib.channels[-1] == "speed_hz" and vib.units[-1] == "Hz"
        assert vib.first_index == 90 * i
        y.append(vib.data[:, vib.channels.index("lateral_y")])
        z.append(vib.data[:, vib.channels.index("lateral_z")])
        out += pipe.feed(vib)
    y, z = np.concatenate(y), np.concatenate(z)
    assert pipe.n_discarded == 0 and pipe.event_counts["fs_changed"] == 0
    assert [r.index for r in out] == list(range(len(out))) and len(out) >= 7
    assert out[0].f_rot == pytest.approx(14.64) and out[-1].f_rot == pytest.approx(18.0, rel=1e-3)
    for r in out:
        assert r.fs == s.sample_rate_hz
        o = r.orders["lateral_y"]
        assert set(o) == {"0.5X", "1X", "2X", "3X"} and o["1X"]["amplitude"] > 0
        assert r.zones["speed_hz"] == pytest.approx(r.f_rot)
        # S_pp of the window's own samples (vertical and horizontal probe), and the zone they give by hand:
        # a few tens of um against an A/B boundary of 146-162 um at 14.64-18 Hz, so zone A
        w = slice(r.first_index, r.last_index + 1)
        spp = {"Y": 1e6 * np.ptp(y[w]), "Z": 1e6 * np.ptp(z[w])}
        assert {k: r.zones["probes"][k]["s_pp_um"] for k in spp} == pytest.approx(spp, rel=1e-9)
        assert r.zones["zone"] == _iso_zone(max(spp.values()), r.f_rot) == "A", (r.index, spp, r.f_rot)
    from hht_monitor_node import messages as M
    d = json.loads(M.fault_fields(out[-1])["data"])
    assert d["orders"]["lateral_y"]["2X"]["amplitude"] > 0 and d["zones"]["zone"] == out[-1].zones["zone"] == "A"


# ----------------------------------------------------------------------------- the command
def _run_cli(argv):
    from rotor_hht.cli import main
    return main(argv)


def test_runup_cli_npz_and_mcap(tmp_path, capsys):
    from msgs_util.cdr import chunk_to_cdr
    from msgs_util.mcap_write import McapRecorder
    from msgs_util.topics import MSG_TYPE, VIBRATION_TOPIC
    from rotor_sim_node.chunks import stream_to_chunks
    from rotor_sim_node.model.speed_stream import make_stream
    cfg = preset("paper", "rub").replace(**{"integration.warmup_revolutions": 5.0})
    res = run_profile(cfg, "ramp:14:20:1.5", FS, steps_per_sample=10)
    npz = tmp_path / "ramp.npz"
    from rotor_sim_node.model.config import dump_yaml
    np.savez(npz, sample_rate_hz=res.sample_rate_hz, config_yaml=dump_yaml(res.config), **res.arrays())
    assert _run_cli(["runup", str(npz), "--out-dir", str(tmp_path / "a"), "--json", "--no-figures"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["direction"] == "run-up" and rep["speed_hz"]["start"] == pytest.approx(14.0, abs=0.5)
    assert set(rep["peaks"]["lateral_y_m"]) == {"0.5X", "1X", "2X", "3X"}
    assert rep["peaks"]["lateral_y_m"]["1X"]["unit"] == "um 0-pk"
    # no revolution's S_pp exceeds that of the whole record (3.9 um in y, 4.5 um in z: static sag plus a few
    # um of unbalance response), far below the lowest A/B boundary of the run, 4800 / sqrt(60 x 20 Hz) = 139 um
    bound_um = 1e6 * max(np.ptp(res.lateral_y_m), np.ptp(res.lateral_z_m))
    assert bound_um < K_AB / math.sqrt(60.0 * 20.0)
    assert max(rep["zones"]["s_pp_max_um"].values()) <= bound_um + 1e-3
    assert rep["zones"]["worst_zone"] == "A" and not rep["zones"]["alarm"] and not rep["zones"]["trip"]
    n_rev = sum(rep["zones"]["revolutions_in_zone"].values())
    assert n_rev > 20 and rep["zones"]["revolutions_in_zone"] == {"A": n_rev, "B": 0, "C": 0, "D": 0}
    assert rep["clearance_um"] == pytest.approx(107.0)                    # from the simulator's configuration
    assert json.loads((tmp_path / "a" / "runup.json").read_text())["peaks"] == rep["peaks"]
    # the same kind of run through the node's stream, recorded to MCAP, with the HHS against time
    s = make_stream(cfg, "reduced", output_rate_hz=2000.0, max_accel_hz_s=4.0)
    mcap = tmp_path / "ramp.mcap"
    ptp = {"lateral_y": [np.inf, -np.inf], "lateral_z": [np.inf, -np.inf]}
    with McapRecorder(mcap, flush_every_s=None) as rec:
        rec.register_topic(VIBRATION_TOPIC, MSG_TYPE)
        s.set_speed(20.0)
        for i in range(34):                         # 1.5 s
            vib, _ = stream_to_chunks(s.next(90), s.sample_rate_hz)
            rec.add_raw(VIBRATION_TOPIC, MSG_TYPE, chunk_to_cdr(vib), 10**9 + i * 45_000_000)
            for ch, mm in ptp.items():
                x = vib.data[:, vib.channels.index(ch)]
                mm[:] = [min(mm[0], x.min()), max(mm[1], x.max())]
    assert _run_cli(["runup", str(mcap), "--out-dir", str(tmp_path / "b"), "--clearance-um", "107"]) == 0
    text = capsys.readouterr().out
    assert "run-up" in text and "1X" in text and "zones: worst A," in text
    for f in ("ramp_bode_y.png", "ramp_bode_z.png", "ramp_polar_1x.png", "ramp_waterfall.png", "ramp_centreline.png",
              "ramp_orbit_1x_peak.png", "ramp_zones.png", "ramp_hhs_time.png"):
        assert (tmp_path / "b" / f).read_bytes()[:4] == b"\x89PNG", f
    again = json.loads((tmp_path / "b" / "runup.json").read_text())
    assert again["clearance_um"] == pytest.approx(107.0) and again["sample_rates_hz"] == [2000.0]
    bound_um = 1e6 * max(hi - lo for lo, hi in ptp.values())           # S_pp of the whole recording
    assert bound_um < K_AB / math.sqrt(60.0 * 20.0)
    assert max(again["zones"]["s_pp_max_um"].values()) <= bound_um + 1e-3 and again["zones"]["worst_zone"] == "A"
    assert _run_cli(["runup", str(tmp_path / "none.npz"), "--out-dir", str(tmp_path / "c")]) == 2
    err = capsys.readouterr().err
    assert "none.npz" in err and "Traceback" not in err


def test_a_resonance_turns_the_phase_and_a_held_maximum_does_not():
    """phase_turn_deg on known curves: a single mode's frequency response H = 1 / (1 - r^2 + 2 i zeta r)
    turns by 90 deg between its half-power points (tan of the phase = 2 zeta r / (1 - r^2) is -+1 there,
    to first order in zeta), so it counts as a resonance (>= RESONANCE_PHASE_DEG); a maximum of the same
    shape with a constant phase (what a stator holding the orbit gives) turns by 0 and does not."""
    from hht_monitor_node.runup import RESONANCE_PHASE_DEG, phase_turn_deg
    f_c, zeta = 43.9, 0.02
    sp = np.linspace(30.0, 60.0, 3001)
    r = sp / f_c
    h = 1.0 / (1.0 - r * r + 2j * zeta * r)
    ph = np.degrees(np.unwrap(np.angle(h)))
    turn = phase_turn_deg(sp, np.abs(h), ph, sp[np.argmax(np.abs(h))])
    assert turn == pytest.approx(90.0, abs=2.0) and turn >= RESONANCE_PHASE_DEG
    assert phase_turn_deg(sp, np.abs(h), np.full(sp.size, -40.0), f_c) == 0.0
    shuffled = np.random.default_rng(3).permutation(sp.size)           # blocks in any speed order
    assert phase_turn_deg(sp[shuffled], np.abs(h)[shuffled], ph[shuffled], f_c) == pytest.approx(turn)
