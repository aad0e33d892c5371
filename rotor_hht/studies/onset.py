"""Faults that start mid-stream, and long healthy streams: detection delay and false alarms.

    rep = run_onset(cases=24, hours=1.0, workers=2)       # JSON-ready report
    print(format_onset(rep))

Every stream is the reduced model streaming (:class:`rotor_sim_node.model.simulate.Stream`)
in chunks into :class:`hht_monitor_node.pipeline.MonitorPipeline` with its defaults (the
node's path, hysteresis included: the *held* decision is what raises a flag). Rotors
are drawn from the evaluation space (:mod:`.space_cases`).

Scenarios (``cases`` streams each, at 30 and 20 dB):

``rub_onset``
    An uncracked rotor runs clear of the stator (clearance = excursion + half the orbit)
    for ``pre`` windows; at a random sample of the next window the clearance is lowered
    at run time (``Stream.set_clearance``) to ``excursion - m x half orbit``, m U(0.1, 1.5).
``crack_onset``
    A crack of depth U(0.2, 0.45) appears at a random sample (``Stream.set_crack``); no stator
    (a crack makes the shaft sag more, which would reach a stator set for the uncracked one).
``crack_deepens``
    A shallow crack of depth U(0.1, 0.15) runs for ``pre`` windows, then deepens to U(0.3, 0.45);
    no stator.

Delay: windows from the window in which the change happens (delay 0: flagged in that
window) to the first window whose held decision shows the fault; median and maximum over
the streams, and the streams never flagged within ``post`` windows. Also counted: windows
whose held decision shows the *other* fault although it is not there (a crack in a rub
stream, a rub in a crack stream: contact from the ground truth). For the deepening
crack the flag may already be up before: the delay is then to the first window after the
change whose held decision shows a crack, 0 if it never dropped.

False alarms: ``hours`` of simulated time of healthy rotors (no crack, stator clear), in
streams of 5 minutes, per noise level: an alarm is a change of the held decision from
healthy to a fault; reported per hour of simulated time, with the share of windows not
healthy.

Noise: a fixed sensor noise floor per channel, ``10^(-SNR/20)`` x the channel's RMS over
the first ``pre`` (healthy) windows; for the torsional channel, whose healthy signal is
zero, the lateral RMS as a rotation of the disc rim (lateral RMS / 0.09 m). So a fault
that appears raises the signal above a floor that stays where it was, as on a plant.
"""
from __future__ import annotations

import math
import time

import numpy as np

from .space_cases import DISC_RADIUS_M, SpaceCase, make_space_cases, rotor_config

__all__ = ["SCENARIOS", "onset_stream", "healthy_stream", "run_onset", "format_onset", "ONSET_SEED"]

SCENARIOS = ("rub_onset", "crack_onset", "crack_deepens")
ONSET_SEED = 14
_CHUNK = 90
_WIN = 1440


def _rotor_case(index: int, seed: int) -> SpaceCase:
    """A rotor (geometry, speed, unbalance) of the space, without faults."""
    c = make_space_cases(index + 1, seed)[index]
    return SpaceCase(index=c.index, seed=c.seed, design="healthy", length_m=c.length_m, diameter_m=c.diameter_m,
                     disc_mass_kg=c.disc_mass_kg, speed_ratio=c.speed_ratio, crack_depth=0.0,
                     unbalance_factor=c.unbalance_factor, rub_margin=0.5)


class _Feeder:
    """Stream -> noisy chunks -> pipeline; per window the held decision and the ground truth."""

    def __init__(self, stream, pipe, sigma: dict, rng):
        self.s, self.p, self.sigma, self.rng = stream, pipe, sigma, rng
        self.windows: list = []
        self.contact: list = []

    def run(self, n: int, chunk: int = _CHUNK) -> None:
        from msgs_util.chunk import vibration_chunk
        while n > 0:
            k = min(chunk, n)
            c = self.s.next(k)
            self.contact.extend(bool(v) for v in c["contact"])
            noisy = {ch: c[ch] + self.rng.standard_normal(k) * self.sigma[ch]
                     for ch in ("lateral_y_m", "lateral_z_m", "torsional_rad")}
            ch = vibration_chunk(self.s.sample_rate_hz, int(c["sample_index"][0]), float(c["time_s"][0]),
                                 shaft_angle=c["shaft_angle_deg"], lateral_y=noisy["lateral_y_m"],
                                 lateral_z=noisy["lateral_z_m"], torsional=noisy["torsional_rad"])
            for r in self.p.feed(ch):
                self.windows.append({"index": r.index, "decision": r.decision, "window_decision": r.window_decision,
                                     "scores": {k2: round(v, 4) for k2, v in r.scores.items()}})
            n -= k


def _sigma(stream, revolutions: int, snr_db: float) -> tuple[dict, dict]:
    """Sensor noise floors from ``revolutions`` of the current (healthy) motion; returns (sigma, samples)."""
    c = stream.next(360 * revolutions)
    lat = math.sqrt(0.5 * (float(np.var(c["lateral_y_m"])) + float(np.var(c["lateral_z_m"]))))
    f = 10.0 ** (-snr_db / 20.0)
    return {"lateral_y_m": f * float(np.std(c["lateral_y_m"])), "lateral_z_m": f * float(np.std(c["lateral_z_m"])),
            "torsional_rad": f * lat / DISC_RADIUS_M}, c


def onset_stream(scenario: str, index: int, snr_db: float, *, seed: int = ONSET_SEED, pre: int = 6,
                 post: int = 16) -> dict:
    """One stream with a fault that starts at a random sample of window ``pre`` (see the module notes)."""
    from hht_monitor_node.pipeline import MonitorPipeline
    from rotor_sim_node.model.simulate import Stream, run
    if scenario not in SCENARIOS:
        raise ValueError(f"scenario = {scenario!r} is invalid: allowed one of {', '.join(SCENARIOS)}")
    rng = np.random.default_rng([seed, SCENARIOS.index(scenario), index, int(round(10 * snr_db))])
    case = _rotor_case(index, seed + SCENARIOS.index(scenario))
    cfg, f_c, f_t = rotor_config(case)
    d0 = float(rng.uniform(0.1, 0.15)) if scenario == "crack_deepens" else 0.0
    d1 = float(rng.uniform(0.2, 0.45)) if scenario == "crack_onset" else float(rng.uniform(0.3, 0.45))
    if d0 > 0:
        cfg = cfg.replace(**{"crack.enabled": True, "crack.depth_ratio": d0})
    free = run(cfg, revolutions=8, model="reduced")
    er = np.hypot(free.lateral_y_m, free.lateral_z_m)
    exc, half = float(er.max()), 0.5 * float(er.max() - er.min())
    if scenario == "rub_onset":
        cfg = cfg.replace(**{"rub.enabled": True, "rub.clearance_m": exc + 0.5 * half + 1e-9})
    s = Stream(cfg, model="reduced")
    # warm-up done in Stream; one window to set the noise floor (not fed: the monitor starts after it)
    sigma, _ = _sigma(s, 4, snr_db)
    pipe = MonitorPipeline()
    feed = _Feeder(s, pipe, sigma, rng)
    start = s.sample_index
    first_k = int(math.ceil(start / _WIN))
    feed.run(first_k * _WIN - start)                      # up to a window boundary (an incomplete one skipped)
    feed.run(pre * _WIN)
    onset_window = first_k + pre
    at = int(rng.integers(0, _WIN))
    feed.run(at)
    m = float(rng.uniform(0.1, 1.5))
    if scenario == "rub_onset":
        s.set_clearance(exc - m * half)
    else:
        s.set_crack(d1)
    feed.run(_WIN - at + post * _WIN)
    fault = "rub" if scenario == "rub_onset" else "crack"
    w = feed.windows
    before = [x for x in w if x["index"] < onset_window]
    after = [x for x in w if x["index"] >= onset_window]
    flagged = [x["index"] for x in after if fault in x["decision"]]
    other = "crack" if fault == "rub" else "rub"
    cw = np.array(feed.contact, dtype=bool)
    touched = {first_k + i: bool(cw[i * _WIN:(i + 1) * _WIN].any()) for i in range(cw.size // _WIN)}

    def wrong_other(x):                                   # the other fault held although it is not there
        if other == "rub":
            return "rub" in x["decision"] and not touched.get(x["index"], False)
        return "crack" in x["decision"]
    contact = np.array(feed.contact)
    first_contact = None
    if scenario == "rub_onset":
        hit = np.flatnonzero(contact[(onset_window - first_k) * _WIN:])
        first_contact = int(onset_window + hit[0] // _WIN) if hit.size else None
    return {"scenario": scenario, "index": index, "snr_db": snr_db, "case": case.as_dict(), "critical_hz": f_c,
            "torsional_hz": f_t, "depth_before": d0, "depth_after": d1 if fault == "crack" else 0.0,
            "rub_margin": -m if fault == "rub" else None, "onset_window": onset_window, "onset_sample_in_window": at,
            "first_contact_window": first_contact,
            "delay_windows": (flagged[0] - onset_window) if flagged else None,
            "delay_s": ((flagged[0] - onset_window + 1) * 4 / cfg.speed_hz - at / cfg.sample_rate_hz)
            if flagged else None,
            "flagged_before": sum(1 for x in before if fault in x["decision"]) if d0 == 0 else None,
            "other_fault_before": sum(1 for x in before if wrong_other(x)),
            "other_fault_after": sum(1 for x in after if wrong_other(x)),
            "contact_windows": sum(touched.values()),
            "decisions": " ".join(x["decision"] for x in w),
            "windows": w, "discarded": int(pipe.n_discarded)}


def healthy_stream(index: int, snr_db: float, *, seed: int = ONSET_SEED, minutes: float = 5.0) -> dict:
    """``minutes`` of simulated time of a healthy rotor of the space through the pipeline: alarms."""
    from hht_monitor_node.pipeline import MonitorPipeline
    from rotor_sim_node.model.simulate import Stream, run
    t0 = time.perf_counter()
    rng = np.random.default_rng([seed, 99, index, int(round(10 * snr_db))])
    case = _rotor_case(index, seed + 99)
    cfg, f_c, f_t = rotor_config(case)
    free = run(cfg, revolutions=8, model="reduced")
    er = np.hypot(free.lateral_y_m, free.lateral_z_m)
    exc, half = float(er.max()), 0.5 * float(er.max() - er.min())
    cfg = cfg.replace(**{"rub.enabled": True, "rub.clearance_m": exc + 0.5 * half + 1e-9})
    s = Stream(cfg, model="reduced")
    sigma, _ = _sigma(s, 4, snr_db)
    pipe = MonitorPipeline()
    feed = _Feeder(s, pipe, sigma, rng)
    n = int(round(minutes * 60.0 * s.sample_rate_hz))
    feed.run(n, chunk=_WIN)
    dec = [x["decision"] for x in feed.windows]
    alarms = sum(1 for a, b in zip(["healthy"] + dec[:-1], dec) if a == "healthy" and b != "healthy")
    return {"index": index, "snr_db": snr_db, "case": case.as_dict(), "speed_hz": cfg.speed_hz,
            "duration_s": n / s.sample_rate_hz, "windows": len(dec), "alarms": alarms,
            "windows_not_healthy": sum(1 for d in dec if d != "healthy"),
            "window_decisions_not_healthy": sum(1 for x in feed.windows if x["window_decision"] != "healthy"),
            "contact_samples": int(np.sum(feed.contact)), "discarded": int(pipe.n_discarded),
            "by_class": {c: dec.count(c) for c in set(dec)}, "seconds": round(time.perf_counter() - t0, 1)}


def _task(items: list) -> list:
    out = []
    for kind, args in items:
        if kind == "healthy":
            out.append(healthy_stream(*args[:2], minutes=args[2]))
        else:
            r = onset_stream(kind, *args)
            out.append(r)
    return out


def run_onset(*, cases: int = 24, hours: float = 1.0, snrs=(30.0, 20.0), stream_minutes: float = 5.0,
              workers=None, scheduler=None, batch_size=None, progress: bool = False) -> dict:
    """All scenarios and the false-alarm streams on the task engine; the report (JSON-ready)."""
    from rotor_hht.engine import run_batches
    if isinstance(cases, bool) or not isinstance(cases, int) or cases < 1:
        raise ValueError(f"cases = {cases!r} is invalid: allowed an integer >= 1")
    if isinstance(hours, bool) or not isinstance(hours, (int, float)) or not (math.isfinite(hours) and hours > 0):
        raise ValueError(f"hours = {hours!r} is invalid: allowed a number of simulated hours > 0")
    n_h = max(1, int(math.ceil(hours * 60.0 / stream_minutes)))
    items = [(sc, (i, snr)) for snr in snrs for sc in SCENARIOS for i in range(cases)]
    items += [("healthy", (i, snr, stream_minutes)) for snr in snrs for i in range(n_h)]
    res = run_batches(_task, items, workers=workers, scheduler=scheduler, batch_size=batch_size or 1,
                      progress=progress, desc="onset")
    rep = {"cases": cases, "snrs": list(snrs), "scenarios": {}, "false_alarms": {}}
    for snr in snrs:
        for sc in SCENARIOS:
            rs = [r for r in res if r.get("scenario") == sc and r["snr_db"] == snr]
            d = [r["delay_windows"] for r in rs if r["delay_windows"] is not None]
            ds = [r["delay_s"] for r in rs if r["delay_s"] is not None]
            rep["scenarios"].setdefault(sc, {})[f"{snr:g}"] = {
                "streams": len(rs), "detected": len(d), "missed": len(rs) - len(d),
                "median_delay_windows": float(np.median(d)) if d else None, "max_delay_windows": max(d) if d else None,
                "median_delay_s": float(np.median(ds)) if ds else None, "max_delay_s": max(ds) if ds else None,
                "delays": [r["delay_windows"] for r in rs],
                "windows_after": sum(len([x for x in r["windows"] if x["index"] >= r["onset_window"]]) for r in rs),
                "other_fault_after": sum(r["other_fault_after"] for r in rs),
                "other_fault_before": sum(r["other_fault_before"] for r in rs),
                "flagged_before": sum(r["flagged_before"] or 0 for r in rs)}
        hs = [r for r in res if "alarms" in r and r["snr_db"] == snr]
        dur = sum(r["duration_s"] for r in hs)
        win = sum(r["windows"] for r in hs)
        rep["false_alarms"][f"{snr:g}"] = {
            "streams": len(hs), "hours": dur / 3600.0, "windows": win, "alarms": sum(r["alarms"] for r in hs),
            "alarms_per_hour": sum(r["alarms"] for r in hs) / (dur / 3600.0) if dur else None,
            "windows_not_healthy": sum(r["windows_not_healthy"] for r in hs),
            "window_decisions_not_healthy": sum(r["window_decisions_not_healthy"] for r in hs),
            "contact_samples": sum(r["contact_samples"] for r in hs)}
    rep["streams"] = [{k: v for k, v in r.items() if k != "windows"} for r in res]
    return rep


def format_onset(rep: dict) -> str:
    lines = ["fault onset (held decision, hysteresis enter 0.6 / leave 0.4; delay in windows of 4 revolutions "
             "from the window of the change):"]
    for sc, per in rep["scenarios"].items():
        for snr, m in per.items():
            med_s = None if m["median_delay_s"] is None else round(m["median_delay_s"], 3)
            lines.append(f"  {sc:<14} {snr} dB: {m['detected']}/{m['streams']} detected, delay median "
                         f"{m['median_delay_windows']} max {m['max_delay_windows']} windows (median {med_s} s); "
                         f"the other fault held in {m['other_fault_after']} of {m['windows_after']} windows after "
                         f"the change, {m['other_fault_before']} before; this fault before the change: "
                         f"{m['flagged_before']}")
    lines.append("false alarms on healthy streams:")
    for snr, m in rep["false_alarms"].items():
        lines.append(f"  {snr} dB: {m['alarms']} alarm(s) in {m['hours']:.2f} h of simulated time "
                     f"({m['alarms_per_hour']:.2f} per hour), {m['windows_not_healthy']} of {m['windows']} windows "
                     f"held not healthy ({m['window_decisions_not_healthy']} single-window decisions)")
    return "\n".join(lines)
