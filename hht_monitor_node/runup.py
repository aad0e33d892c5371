"""Run-up / coast-down analysis of a recording: tracked orders, peaks, zones, figures, JSON.

    rec = load_runup("ramp.npz")                  # or a .mcap with /rotor/vibration
    rep = analyze_runup(rec, "out/runup")         # JSON-ready dict; figures in out/runup

From the keyphasor angle and the time of each sample (any sample rate, fixed or not):

* orders 1/2X, 1X, 2X, 3X of each lateral channel (and torsion) against speed, tracked with the
  Vold-Kalman filter (:mod:`hht_monitor_node.vold_kalman`, bandwidth from the sweep rate), and per
  order the peak (speed, amplitude, phase) and what it is: the critical speed (1X resonance), a
  sub-critical resonance (2X, 3X at 1/2, 1/3 of it), negligible, or at the edge of the run;
* what the orders do not explain: components at a fixed frequency while the speed changes (the
  free vibration of a mode after a critical speed), reported as such, never as an order;
* the shaft-vibration zone per revolution (:mod:`hht_monitor_node.zones`) and the worst;
* figures: Bode (vertical, horizontal), polar 1X, waterfall in orders and in Hz, shaft
  centreline, orbit at the 1X peak with the clearance circle when it is known, zones against
  speed, and the Hilbert-Huang spectrum of the whole run against time.

A recording with missing samples is cut into its contiguous stretches; each is tracked on its
own (no revolution spans a gap). The clearance comes from the caller, or from a simulator
recording's ``config_yaml`` (then the figures say it is the simulator's configuration).
"""
from __future__ import annotations

import json
import math
import zipfile
from pathlib import Path

import numpy as np

from msgs_util.errors import fail

from .order_tracking import OrderTrack
from .orders import CHANNEL_NAMES, DEFAULT_ORDERS, order_label, unwrap_angle_deg, wrap_phase_deg
from .vold_kalman import DEFAULT_BANDWIDTH_FACTOR, DEFAULT_MIN_BANDWIDTH_HZ, non_synchronous, track_orders_vk
from .zones import ZoneLimits, zone_track

__all__ = ["load_runup", "analyze_runup", "format_runup"]

_WIRE = {"shaft_angle": "shaft_angle_deg", "lateral_y": "lateral_y_m", "lateral_z": "lateral_z_m",
         "torsional": "torsional_rad", "speed_hz": "speed_hz"}


def _clearance_from_yaml(text: str, enabled_only: bool = True):
    """(clearance m, stator centre (y, z) m) of a simulator configuration; with ``enabled_only`` only
    when its rub is on (else the configured clearance all the same: no stator is modelled then)."""
    try:
        import yaml
        cfg = yaml.safe_load(text) or {}
        rub = cfg.get("rub", {})
        if (rub.get("enabled") or not enabled_only) and rub.get("clearance_m"):
            return float(rub["clearance_m"]), (float(rub.get("offset_y_m", 0.0)), float(rub.get("offset_z_m", 0.0)))
    except Exception:  # noqa: BLE001 - an unreadable configuration just gives no clearance
        return None
    return None


def load_runup(path) -> dict:
    """Arrays of a recording (``.npz`` from ``rotor-hht simulate``, ``.mcap`` with /rotor/vibration):
    ``time_s``, ``shaft_angle_deg``, ``lateral_y_m``, ``lateral_z_m``, ``torsional_rad`` (, ``speed_hz``),
    ``segments`` (contiguous stretches, [start, end)), ``fs_values``, ``source``, ``clearance``."""
    p = Path(path)
    if not p.is_file():
        fail("file", str(p), "an existing .npz or .mcap file")
    suf = p.suffix.lower()
    if suf == ".npz":
        with open(p, "rb") as fh:
            magic = fh.read(4)
        if magic != b"PK\x03\x04":
            fail("file", str(p), f"a .npz archive as 'rotor-hht simulate' writes (this file starts with {magic!r}, "
                                  "not a zip archive's b'PK\\x03\\x04')")
        arr = {}
        try:
            with np.load(p, allow_pickle=False) as d:
                for k in d.files:
                    try:
                        arr[k] = np.asarray(d[k])
                    except ValueError as exc:
                        if "allow_pickle" in str(exc) or "Object arrays" in str(exc):
                            fail("file", str(p), f"numeric arrays as 'rotor-hht simulate' writes them (its array "
                                                  f"{k!r} holds Python objects, which are not read)")
                        raise
        except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile) as exc:
            if str(exc).startswith("file = "):
                raise
            fail("file", str(p), f"a readable .npz archive as 'rotor-hht simulate' writes ({type(exc).__name__}: "
                                  f"{exc})")
        for k in ("shaft_angle_deg", "lateral_y_m", "lateral_z_m"):
            if k not in arr:
                fail("file", str(p), f"a recording with {k} (has {', '.join(sorted(arr))})")
        n = arr["shaft_angle_deg"].size
        if "time_s" in arr and np.ndim(arr["time_s"]) == 1:
            t = np.asarray(arr["time_s"], dtype=float)
        elif "sample_rate_hz" in arr:
            t = np.arange(n) / float(arr["sample_rate_hz"])
        else:
            fail("file", str(p), "a recording with time_s or sample_rate_hz")
        fs = float(arr["sample_rate_hz"]) if "sample_rate_hz" in arr and np.ndim(arr["sample_rate_hz"]) == 0 \
            else float(1.0 / np.median(np.diff(t)))
        rec = {"time_s": t, "segments": [(0, n)], "fs_values": [fs], "source": p.name, "clearance": None}
        for k in ("shaft_angle_deg", "lateral_y_m", "lateral_z_m", "torsional_rad", "speed_hz"):
            if k in arr and np.ndim(arr[k]) == 1:
                rec[k] = np.asarray(arr[k], dtype=float)
        if "config_yaml" in arr:
            rec["clearance"] = _clearance_from_yaml(str(arr["config_yaml"]))
            rec["configured_clearance"] = _clearance_from_yaml(str(arr["config_yaml"]), enabled_only=False)
        return rec
    if suf == ".mcap":
        from msgs_util.mcap_read import load_stream
        st = load_stream(p)
        d = st["data"]
        for w in ("shaft_angle", "lateral_y", "lateral_z"):
            if w not in d:
                fail("file", str(p), f"a /rotor/vibration stream with channel {w!r}")
        idx = np.asarray(d["sample_index"])
        cuts = np.flatnonzero(np.diff(idx) != 1) + 1
        bounds = np.concatenate(([0], cuts, [idx.size])).astype(int)
        rec = {"time_s": np.asarray(d["time"], dtype=float), "segments": list(zip(bounds[:-1], bounds[1:])),
               "fs_values": list(st["fs_values"]), "source": p.name, "clearance": None,
               "missing_samples": int(st["report"]["missing_samples"])}
        for w, k in _WIRE.items():
            if w in d:
                rec[k] = np.asarray(d[w], dtype=float)
        return rec
    fail("file", str(p), "a .npz or .mcap recording")


def _merge(tracks: list[OrderTrack]) -> OrderTrack:
    if len(tracks) == 1:
        return tracks[0]
    t0 = tracks[0]
    settled = None if any(t.settled is None for t in tracks) else np.concatenate([t.settled for t in tracks])
    return OrderTrack(orders=t0.orders, speed_hz=np.concatenate([t.speed_hz for t in tracks]), settled=settled,
                      time_s=np.concatenate([t.time_s for t in tracks]),
                      angle_deg=np.concatenate([t.angle_deg for t in tracks]),
                      amplitude={c: np.concatenate([t.amplitude[c] for t in tracks]) for c in t0.amplitude},
                      phase_deg={c: np.concatenate([t.phase_deg[c] for t in tracks]) for c in t0.phase_deg},
                      revs=t0.revs, points_per_rev=t0.points_per_rev)


def _segments(rec: dict, revs: int, points_per_rev: int):
    """The stretches long enough for one block of ``revs`` revolutions."""
    out = []
    for a, b in rec["segments"]:
        if b - a < 8:
            continue
        th = unwrap_angle_deg(rec["shaft_angle_deg"][a:b])
        if th[-1] - th[0] >= 360.0 * (revs + 1):
            out.append((a, b))
    if not out:
        fail("recording", rec.get("source"), f"a contiguous stretch of at least {revs + 1} revolutions")
    return out


#: a recording whose speed changes by less than this fraction of its highest speed is no run-up
MIN_SPEED_CHANGE = 0.01


def revolution_speeds(time_s, angle_deg) -> tuple[np.ndarray, np.ndarray]:
    """(time s, speed Hz) of every whole revolution: the keyphasor's 360-deg crossings, interpolated."""
    th = unwrap_angle_deg(angle_deg)
    t = np.asarray(time_s, dtype=float)
    k = np.arange(math.ceil(th[0] / 360.0), math.floor(th[-1] / 360.0) + 1)
    tc = np.interp(360.0 * k, th, t)
    return 0.5 * (tc[1:] + tc[:-1]), 1.0 / np.diff(tc)


def check_speed_change(rec: dict, segs, min_change: float = MIN_SPEED_CHANGE) -> tuple[float, float]:
    """(lowest, highest) revolution speed; a ValueError naming the file when the speed hardly changes."""
    speeds = np.concatenate([revolution_speeds(rec["time_s"][a:b], rec["shaft_angle_deg"][a:b])[1]
                             for a, b in segs])
    lo, hi = float(np.min(speeds)), float(np.max(speeds))
    if hi - lo < min_change * hi:
        fail("file", rec.get("source"),
              f"a run-up or coast-down, the speed changing by at least {100 * min_change:g} % of its highest value "
              f"(this recording: {lo:.4g} .. {hi:.4g} Hz, a change of {100 * (hi - lo) / hi:.2f} %; for a "
              "constant-speed recording use 'rotor-hht analyze')")
    return lo, hi


#: an order whose largest amplitude is below this fraction of the channel's largest order is negligible
NEGLIGIBLE = 1e-3
#: a kX peak at speed s is a resonance of a critical speed f_c when |k s / f_c - 1| is below this
RESONANCE_TOL = 0.06
#: a residual component is reported when it exceeds this fraction of the channel's largest order
NON_SYNC_THRESHOLD = 0.02
#: a 1X maximum is a resonance (a critical speed) only when the 1X phase turns through it: by at least this
#: much between the speeds where the amplitude is down to 1/sqrt(2) of the peak on either side (one mode
#: turns by 90 deg there, 180 through the whole resonance); a maximum the stator sets does not turn
RESONANCE_PHASE_DEG = 60.0


def phase_turn_deg(speed_hz, amplitude, phase_deg, s_hz: float) -> float:
    """How far (deg) an order's phase turns across its local peak at speed ``s_hz``: between the nearest
    blocks on either side, in speed, where the amplitude is below 1/sqrt(2) of the peak's (the run's first
    or last block where it never falls that low)."""
    o = np.argsort(speed_hz)
    sp, a, ph = np.asarray(speed_hz)[o], np.asarray(amplitude)[o], np.asarray(phase_deg)[o]
    j = int(np.argmin(np.abs(sp - s_hz)))
    low = a < a[j] / np.sqrt(2.0)
    left = np.flatnonzero(low[:j])
    right = np.flatnonzero(low[j + 1:])
    i0 = int(left[-1]) if left.size else 0
    i1 = j + 1 + int(right[0]) if right.size else sp.size - 1
    return float(abs(ph[i1] - ph[i0]))


def _classify(tr: OrderTrack, c: str, free_hz: list, criticals) -> tuple[dict, dict, dict]:
    """Per order of channel ``c``: the peak (largest value) and the resonances (local peaks) with what
    they are; and the natural frequencies (Hz) the classification used: for a lateral channel its 1X
    resonance speed, the free vibrations found in it and the model's critical speeds (``criticals``:
    ``order`` x ``speed_hz``); for the torsional channel the free vibrations found in it (a lateral
    critical speed is no torsional resonance)."""
    lateral = c != "torsional_rad"
    what_c = "critical speed" if lateral else "torsional natural frequency"
    from scipy.signal import find_peaks
    sp = tr.speed_hz
    amp = tr.amplitude[c]
    if tr.settled is not None:                  # the tracking filter's start and end do not count
        ok = tr.settled & np.any(tr.settled, axis=0, keepdims=True) | ~np.any(tr.settled, axis=0, keepdims=True)
        amp = np.where(ok, amp, 0.0)
    top = float(np.max(amp)) or 1.0
    pk = tr.peaks(c)
    crit = {}
    p1 = pk.get("1X")
    i1 = tr.index(1.0)

    def turn(s_hz: float) -> float:
        return phase_turn_deg(sp, amp[:, i1], tr.phase_deg[c][:, i1], s_hz)
    if (lateral and p1 is not None and not p1["at_edge"] and float(np.max(amp[:, i1])) >= NEGLIGIBLE * top
            and turn(p1["speed_hz"]) >= RESONANCE_PHASE_DEG):
        crit["1X resonance"] = p1["speed_hz"]
    for f in free_hz:
        crit[f"free vibration {f:.2f} Hz"] = f
    if lateral:
        for f in sorted({round(float(cc.get("order", 1.0)) * float(cc["speed_hz"]), 4) for cc in criticals or ()}):
            crit[f"model critical {f:.2f} Hz"] = f
    order_sp = np.argsort(sp)

    def what(k: float, s_hz: float) -> str:
        if k == 1.0 and lateral and turn(s_hz) < RESONANCE_PHASE_DEG:
            return (f"the largest 1X here, not a resonance: its phase turns by {turn(s_hz):.0f} deg across it "
                    f"(a critical speed turns by about 90 deg between the half-power points; >= "
                    f"{RESONANCE_PHASE_DEG:g} deg counts), e.g. a stator holding the orbit")
        for name0, f_c in crit.items():
            name = name0 if "Hz" in name0 else f"{name0} at {f_c:.2f} Hz"
            if abs(k * s_hz / f_c - 1.0) < RESONANCE_TOL:
                if k == 1.0 and lateral:
                    ring = [f"{f:.2f}" for f in free_hz if abs(f / s_hz - 1.0) < RESONANCE_TOL]
                    return "critical speed (1X resonance" + (f"; the free vibration after it rings at "
                                                              f"{', '.join(ring)} Hz)" if ring else ")")
                if k > 1 and abs(k - round(k)) < 1e-9 and lateral:
                    return (f"sub-critical resonance: {k:g}X meets the critical speed at 1/{k:g} of it "
                            f"({k:g} x {s_hz:.2f} = {k * s_hz:.2f} Hz; {name})")
                return f"{k:g}X meets the {what_c} ({k:g} x {s_hz:.2f} = {k * s_hz:.2f} Hz; {name})"
        return "a peak of this order, not at a multiple of a critical speed found"

    peaks, res = {}, {}
    for i, k in enumerate(tr.orders):
        lab = order_label(k)
        a = amp[:, i]
        v = dict(pk[lab])
        if float(a.max()) < NEGLIGIBLE * top:
            v["kind"] = f"negligible (below {NEGLIGIBLE:g} of the channel's largest order)"
            v["negligible"] = True
            peaks[lab], res[lab] = v, []
            continue
        v["negligible"] = False
        v["kind"] = ("rising at the edge of the run (no resonance inside it)" if v["at_edge"]
                     else what(k, v["speed_hz"]))
        peaks[lab] = v
        found = []
        idx, _ = find_peaks(np.r_[-np.inf, a[order_sp], -np.inf], prominence=0.2 * float(a.max()))
        for j in idx - 1:
            jj = int(order_sp[j])
            if jj in (0, sp.size - 1):
                continue
            kind = what(k, float(sp[jj]))
            if kind.startswith("a peak"):
                continue                        # only the resonances are listed besides the peak
            found.append({"speed_hz": float(sp[jj]), "amplitude": float(a[jj]),
                          "phase_deg": float(tr.phase_deg[c][jj, i]), "time_s": float(tr.time_s[jj]), "kind": kind})
        res[lab] = found
    return peaks, res, crit


def _note(x: dict, orders) -> str:
    if x["fixed_frequency"]:
        return ("a fixed frequency while the speed changes: the free vibration of a mode, not an order (its "
                "amplitude where no order is within two filter bands of it)")
    if x["kind"] == "untracked order":
        if x["order_estimate"] < 0.5 * min(orders):
            return "slower than the lowest tracked order: a drift of the mean position, not an order"
        return f"follows the speed at about {x['order_estimate']:.3g}X: an order that is not tracked"
    return "too short to tell whether it follows the speed"


def analyze_runup(rec: dict, out_dir=None, *, revs: int = 2, points_per_rev: int = 64, orders=DEFAULT_ORDERS,
                  zone_limits: ZoneLimits | None = None, clearance_m: float | None = None,
                  stator_centre_m=(0.0, 0.0), figures: bool = True, hhs: bool = True, criticals=None,
                  criticals_note: str = "", bandwidth_factor: float = DEFAULT_BANDWIDTH_FACTOR,
                  bandwidth_hz: float | None = None) -> dict:
    """Orders, peaks, zones and figures of a run (``rec`` from :func:`load_runup`); returns the report.

    The orders are tracked with the Vold-Kalman filter (:func:`hht_monitor_node.vold_kalman.track_orders_vk`,
    bandwidth from the sweep rate, or ``bandwidth_hz``); what they leave is searched for non-synchronous
    components (:func:`hht_monitor_node.vold_kalman.non_synchronous`), reported as such. ``revs`` and
    ``points_per_rev`` set the blocks of the waterfall in orders. ``criticals``: optional
    [{speed_hz, label}] marked on the Bode plots (``criticals_note`` says where they come from, e.g.
    the simulator's model: inside knowledge).
    """
    chans = [c for c in CHANNEL_NAMES if c in rec]
    segs = _segments(rec, revs, points_per_rev)
    check_speed_change(rec, segs)
    vks, comps_by = [], {c: [] for c in chans}
    for a, b in segs:
        kw = dict(orders=orders, bandwidth_factor=bandwidth_factor, bandwidth_hz=bandwidth_hz)
        args = (rec["time_s"][a:b], rec["shaft_angle_deg"][a:b], {c: rec[c][a:b] for c in chans})
        first = track_orders_vk(*args, **kw)
        # what the orders leave: components at a fixed frequency are estimated again jointly with the orders
        found = {c: non_synchronous(first, c, threshold=NON_SYNC_THRESHOLD) for c in chans}
        fixed, spans = [], []
        for c in chans:
            for x in found[c]:
                if not x["fixed_frequency"]:
                    continue
                near = [i for i, f in enumerate(fixed) if abs(x["frequency_hz"] - f) <= 0.5]
                if near:                        # the same mode seen in another channel: the union of the spans
                    i = near[0]
                    spans[i] = (min(spans[i][0], x["time_s"][0]), max(spans[i][1], x["time_s"][1]))
                else:
                    fixed.append(x["frequency_hz"])
                    spans.append(tuple(x["time_s"]))
        # it may start up to half a detection block before the first block that shows it
        spans = [(a0 - 0.5 * (b0 - a0) / max(1, round(b0 - a0)), b0 + 1.0) for a0, b0 in spans]
        vk = track_orders_vk(*args, fixed_hz=fixed, fixed_spans=spans, **kw) if fixed else first
        vks.append(vk)
        for c in chans:
            for x in found[c]:
                if x["fixed_frequency"]:
                    j = int(np.argmin([abs(x["frequency_hz"] - f) for f in vk.fixed_hz]))
                    e = np.abs(vk.fixed[c][:, j])
                    e = np.where(vk.settled_mask, e, 0.0) if np.any(vk.settled_mask) else e
                    # the residual's amplitude misses what the orders took near them; the joint estimate
                    # has it where no order is near: the larger of the two
                    x = dict(x, amplitude=max(float(e.max()), x["amplitude"]))
                comps_by[c].append(x)
    tr = _merge([v.track for v in vks])
    sp = tr.speed_hz
    direction = "run-up" if sp[-1] > sp[0] * 1.01 else "coast-down" if sp[-1] < sp[0] * 0.99 else "up and down"
    bw = {lab: (min(v.bandwidth_hz[lab][0] for v in vks), max(v.bandwidth_hz[lab][1] for v in vks))
          for lab in vks[0].bandwidth_hz}
    report = {"source": rec.get("source"), "direction": direction,
              "speed_hz": {"start": float(sp[0]), "end": float(sp[-1]), "min": float(sp.min()), "max": float(sp.max())},
              "duration_s": float(rec["time_s"][-1] - rec["time_s"][0]), "segments": len(segs),
              "sample_rates_hz": [float(f) for f in rec.get("fs_values", [])],
              "missing_samples": int(rec.get("missing_samples", 0)),
              "order_tracking": {"method": "Vold-Kalman filter (second generation, p = 2, orders estimated jointly)",
                                 "bandwidth": ("fixed" if bandwidth_hz is not None else
                                               f"half-bandwidth B_k = max({DEFAULT_MIN_BANDWIDTH_HZ:g} Hz, "
                                               f"{bandwidth_factor:g} x sqrt(k x |sweep rate|))"),
                                 "bandwidth_hz": {k: [round(v[0], 4), round(v[1], 4)] for k, v in bw.items()},
                                 "points": tr.n, "point": "one per revolution", "amplitude": "0-peak",
                                 "phase": "deg to the keyphasor, a lag, in (-360, 0]",
                                 "negligible": f"an order below {NEGLIGIBLE:g} of the channel's largest",
                                 "resonance_tolerance": RESONANCE_TOL,
                                 "resonance_phase_turn_deg": RESONANCE_PHASE_DEG},
              "peaks": {}, "resonances": {}, "critical_speeds_hz": {}, "non_synchronous": {}, "figures": []}
    for c in chans:
        name, unit, micro = CHANNEL_NAMES[c]
        comps = comps_by[c]
        free = sorted({round(x["frequency_hz"], 2) for x in comps if x["fixed_frequency"]})
        pk, res, crit = _classify(tr, c, free, criticals)

        def _r(v):
            return {"speed_hz": round(v["speed_hz"], 4), "speed_rpm": round(60.0 * v["speed_hz"], 1),
                    "amplitude": round(v["amplitude"] * 1e6, 4), "unit": micro + " 0-pk",
                    "phase_deg": round(float(wrap_phase_deg(v["phase_deg"])), 2), "time_s": round(v["time_s"], 4)}
        report["peaks"][c] = {lab: dict(_r(v), at_edge=v["at_edge"], kind=v["kind"], negligible=v["negligible"])
                              for lab, v in pk.items()}
        report["resonances"][c] = {lab: [dict(_r(v), kind=v["kind"]) for v in lst] for lab, lst in res.items() if lst}
        report["critical_speeds_hz"][c] = {k: round(v, 4) for k, v in crit.items()}
        report["non_synchronous"][c] = [
            {"frequency_hz": round(x["frequency_hz"], 3), "amplitude": round(x["amplitude"] * 1e6, 4),
             "unit": micro + " 0-pk", "time_s": [round(v, 3) for v in x["time_s"]],
             "speed_hz": [round(v, 3) for v in x["speed_hz"]], "kind": x["kind"], "note": _note(x, orders)}
            for x in comps]
    # zones per revolution (each contiguous stretch)
    lim = zone_limits or ZoneLimits()
    zt = {"speed_hz": [], "time_s": [], "s_pp_um": {}, "zone": [], "limits_um": {}}
    for a, b in segs:
        z = zone_track(rec["time_s"][a:b], rec["shaft_angle_deg"][a:b], rec["lateral_y_m"][a:b],
                       rec["lateral_z_m"][a:b], lim)
        zt["speed_hz"] += z["speed_hz"]
        zt["time_s"] += z["time_s"]
        zt["zone"] += z["zone"]
        for k, v in z["s_pp_um"].items():
            zt["s_pp_um"].setdefault(k, []).extend(v)
        for k, v in z["limits_um"].items():
            zt["limits_um"].setdefault(k, []).extend(v)
    zt["standard"] = lim.standard
    worst = max(zt["zone"], key=lambda s: "ABCD?".index(s)) if zt["zone"] else None
    smax = {k: max(v) for k, v in zt["s_pp_um"].items()} if zt["s_pp_um"] else {}
    i_max = int(np.argmax(np.max(np.array(list(zt["s_pp_um"].values())), axis=0))) if zt["zone"] else None
    report["zones"] = {"worst_zone": worst, "s_pp_max_um": {k: round(v, 3) for k, v in smax.items()},
                       "at_speed_hz": None if i_max is None else round(zt["speed_hz"][i_max], 4),
                       "alarm": bool(any(max(v[i] for v in zt["s_pp_um"].values()) >= zt["limits_um"]["alarm"][i]
                                         for i in range(len(zt["zone"])))),
                       "trip": bool(any(max(v[i] for v in zt["s_pp_um"].values()) >= zt["limits_um"]["trip"][i]
                                        for i in range(len(zt["zone"])))),
                       "revolutions_in_zone": {z: zt["zone"].count(z) for z in "ABCD"},
                       "standard": lim.standard}
    if clearance_m is None and rec.get("clearance"):
        clearance_m, stator_centre_m = rec["clearance"]
        clr_note = "from the simulator's configuration"
    else:
        clr_note = "given" if clearance_m else ""
    report["clearance_um"] = None if not clearance_m else round(clearance_m * 1e6, 4)
    if figures and out_dir is not None:
        from .runup_figures import runup_figures
        report["figures"] = runup_figures(rec, tr, zt, segs, Path(out_dir), clearance_m, stator_centre_m, clr_note, hhs,
                                     criticals, criticals_note, revs, points_per_rev, report)
    if out_dir is not None:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        (out / "runup.json").write_text(json.dumps(report, indent=1), encoding="utf-8")
    report["_track"] = tr
    return report


def format_runup(rep: dict) -> str:
    """Text summary: speed range, per channel and order the peak and what it is, the resonances, the
    non-synchronous components, the worst zone."""
    s = rep["speed_hz"]
    ot = rep["order_tracking"]
    bw = ", ".join(f"{k} {v[0]:.2g}-{v[1]:.2g} Hz" for k, v in ot.get("bandwidth_hz", {}).items())
    lines = [f"{rep['source']}: {rep['direction']} {s['start']:.3f} -> {s['end']:.3f} Hz in {rep['duration_s']:.3f} s "
             f"(orders tracked with the Vold-Kalman filter, half-bandwidth {bw}; {ot['points']} points, one a "
             "revolution)"]
    for c, pk in rep["peaks"].items():
        name = CHANNEL_NAMES[c][0]
        for lab, v in pk.items():
            if v.get("negligible"):
                lines.append(f"  {name:12s} {lab:5s} negligible (largest {v['amplitude']:.3g} {v['unit']}, below "
                             f"{NEGLIGIBLE:g} of the largest order)")
                continue
            lines.append(f"  {name:12s} {lab:5s} peak {v['amplitude']:10.4g} {v['unit']} at {v['speed_hz']:8.3f} Hz "
                         f"({v['speed_rpm']:7.0f} r/min), phase {v['phase_deg']:7.1f} deg: {v['kind']}")
            for r in rep.get("resonances", {}).get(c, {}).get(lab, []):
                if abs(r["speed_hz"] - v["speed_hz"]) < 0.01 * v["speed_hz"]:
                    continue
                lines.append(f"  {'':12s} {lab:5s} also {r['amplitude']:10.4g} {r['unit']} at {r['speed_hz']:8.3f} Hz "
                             f"({r['speed_rpm']:7.0f} r/min), phase {r['phase_deg']:7.1f} deg: {r['kind']}")
        for x in rep.get("non_synchronous", {}).get(c, []):
            lines.append(f"  {name:12s} not an order: {x['frequency_hz']:.2f} Hz, up to {x['amplitude']:.4g} {x['unit']} "
                         f"at {x['time_s'][0]:.2f}-{x['time_s'][1]:.2f} s (shaft {x['speed_hz'][0]:.2f}-"
                         f"{x['speed_hz'][1]:.2f} Hz): {x['note']}")
    z = rep["zones"]
    lines.append(f"  zones: worst {z['worst_zone']}, S_pp max "
                 + ", ".join(f"{k} {v:.3g} um" for k, v in z["s_pp_max_um"].items())
                 + f" at {z['at_speed_hz']} Hz; alarm {z['alarm']}, trip {z['trip']}")
    if rep.get("figures"):
        lines.append(f"  wrote {len(rep['figures'])} figures")
    return "\n".join(lines)
