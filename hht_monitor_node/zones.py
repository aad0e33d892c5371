"""Shaft-vibration zones: peak-to-peak relative shaft displacement against speed-dependent boundaries.

Evaluation of the kind of ISO 7919-3 (coupled industrial machines, shaft vibration) and the
shaft-vibration annexes of ISO 20816: the measured quantity is S_pp, the peak-to-peak
displacement of the shaft relative to its bearing in the direction of each probe (um), and
the zone boundaries fall with the square root of the speed n (r/min)::

    S_pp(A/B) = 4800 / sqrt(n),   S_pp(B/C) = 9000 / sqrt(n),   S_pp(C/D) = 13200 / sqrt(n)   [um]

(the k values quoted for ISO 7919-3:2009, Annex A; check them against the edition that applies
to a real machine: every k is a field of :class:`ZoneLimits`). Zone A: newly commissioned;
B: unrestricted long-term operation; C: limited operation; D: damage possible. The standard
gives the formula for 1000 .. 30 000 r/min; outside that range it is extrapolated and the
report says so (``in_speed_range``). Operational limits: ALARM at ``alarm_factor`` x the B/C
boundary, TRIP at ``trip_factor`` x the C/D boundary (the standard suggests an alarm not above
1.25 x B/C and a trip not above 1.25 x C/D; defaults 1.0 and 1.0).

Probes: direction angle from +y (vertical, up) towards +z (horizontal); the default pair is
vertical (0 deg) and horizontal (90 deg). In the simulator the displacement is that of the
disc centre from the bearing line (its bearings are rigid), so the "probe" here sits at the disc.

    z = assess(y_m, z_m, speed_hz)                  # dict: zone, S_pp per probe (um), limits (um)
    zone_status(z)                                  # a diagnostic_msgs/DiagnosticStatus as fields
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from msgs_util.errors import fail
from msgs_util.topics import MONITOR_NODE, ZONE_TASK, status_name

from .tunables import check_fields, tunable

__all__ = ["ZoneLimits", "assess", "zone_track", "zone_status", "ZONE_STATUS_NAME", "ZONES", "DEFAULT_PROBES",
           "limits_from_params"]

ZONE_STATUS_NAME = status_name(MONITOR_NODE, ZONE_TASK)
ZONES = ("A", "B", "C", "D")
#: (name, direction from +y towards +z, deg)
DEFAULT_PROBES = (("Y", 0.0), ("Z", 90.0))
_LEVEL = {"OK": 0, "WARN": 1, "ERROR": 2}


@dataclass(frozen=True)
class ZoneLimits:
    """Zone boundaries S_pp = k / sqrt(n) um (n in r/min) and the operational limits."""

    k_ab: float = tunable(4800.0, "zone boundary A/B: S_pp = k_ab / sqrt(n) um, n in r/min", "um sqrt(r/min)", lo=0.0,
                          lo_open=True, runtime=False)
    k_bc: float = tunable(9000.0, "zone boundary B/C: S_pp = k_bc / sqrt(n) um", "um sqrt(r/min)", lo=0.0,
                          lo_open=True, runtime=False)
    k_cd: float = tunable(13200.0, "zone boundary C/D: S_pp = k_cd / sqrt(n) um", "um sqrt(r/min)", lo=0.0,
                          lo_open=True, runtime=False)
    alarm_factor: float = tunable(1.0, "ALARM at this x the B/C boundary", lo=0.0, lo_open=True, runtime=False)
    trip_factor: float = tunable(1.0, "TRIP at this x the C/D boundary", lo=0.0, lo_open=True, runtime=False)
    n_min_rpm: float = tunable(1000.0, "lowest speed of the boundary formula (below: extrapolated, flagged)", "r/min",
                               lo=0.0, lo_open=True, runtime=False)
    n_max_rpm: float = tunable(30000.0, "highest speed of the boundary formula (above: extrapolated, flagged)",
                               "r/min", lo=0.0, lo_open=True, runtime=False)
    standard: str = "ISO 7919-3 Annex A: S_pp = k/sqrt(n) um, k = 4800 (A/B), 9000 (B/C), 13200 (C/D)"

    def __post_init__(self):
        check_fields(self, "zones.")
        if not self.k_ab < self.k_bc < self.k_cd:
            fail("zones.k_bc", self.k_bc, f"k_ab < k_bc < k_cd (k_ab = {self.k_ab:g}, k_cd = {self.k_cd:g})")
        if not self.n_min_rpm < self.n_max_rpm:
            fail("zones.n_max_rpm", self.n_max_rpm, f"a speed above n_min_rpm = {self.n_min_rpm:g}")

    def boundaries_um(self, speed_hz) -> dict:
        """Boundaries and limits (um) at ``speed_hz`` (scalar or array)."""
        n = 60.0 * np.asarray(speed_hz, dtype=float)
        with np.errstate(divide="ignore"):
            r = 1.0 / np.sqrt(n)
        ab, bc, cd = self.k_ab * r, self.k_bc * r, self.k_cd * r
        return {"A/B": ab, "B/C": bc, "C/D": cd, "alarm": self.alarm_factor * bc, "trip": self.trip_factor * cd}

    def zone(self, s_pp_um: float, speed_hz: float) -> str:
        b = self.boundaries_um(speed_hz)
        return "A" if s_pp_um < b["A/B"] else "B" if s_pp_um < b["B/C"] else "C" if s_pp_um < b["C/D"] else "D"


def _probes(probes):
    out = []
    for item in probes:
        try:
            name, ang = item
            ang = float(ang)
        except (TypeError, ValueError):
            fail("probes", item, "(name, angle_deg) pairs")
        if not (isinstance(name, str) and name and math.isfinite(ang)):
            fail("probes", item, "(name, finite angle in deg from +y towards +z)")
        out.append((name, ang))
    if not out:
        fail("probes", probes, "at least one (name, angle_deg)")
    return out


def _probe_signals(y_m, z_m, probes):
    y = np.asarray(y_m, dtype=float)
    z = np.asarray(z_m, dtype=float)
    if y.shape != z.shape or y.ndim != 1 or y.size < 2:
        fail("y_m, z_m", (y.shape, z.shape), "two 1-D arrays of the same length >= 2")
    if not (np.all(np.isfinite(y)) and np.all(np.isfinite(z))):
        fail("y_m, z_m", "non-finite values", "finite displacements in m")
    return {name: y * math.cos(math.radians(a)) + z * math.sin(math.radians(a)) for name, a in _probes(probes)}


def assess(y_m, z_m, speed_hz: float, limits: ZoneLimits | None = None, probes=DEFAULT_PROBES) -> dict:
    """Zone of one stretch of signal (a window of a few revolutions) at its speed (Hz).

    Returns ``{"speed_hz", "speed_rpm", "in_speed_range", "limits_um": {A/B, B/C, C/D, alarm, trip},
    "probes": {name: {"angle_deg", "s_pp_um", "zone"}}, "s_pp_max_um", "probe_max", "zone", "alarm",
    "trip", "level", "standard"}``; ``zone`` is that of the largest S_pp of the probes.
    """
    lim = limits or ZoneLimits()
    if isinstance(speed_hz, bool) or not isinstance(speed_hz, (int, float, np.floating)) \
            or not math.isfinite(speed_hz) or speed_hz <= 0:
        fail("speed_hz", speed_hz, "a finite speed > 0 Hz")
    sig = _probe_signals(y_m, z_m, probes)
    b = {k: float(v) for k, v in lim.boundaries_um(speed_hz).items()}
    per = {}
    for (name, ang), x in zip(_probes(probes), sig.values()):
        spp = float(np.ptp(x) * 1e6)
        per[name] = {"angle_deg": ang, "s_pp_um": spp, "zone": lim.zone(spp, speed_hz)}
    top = max(per, key=lambda k: per[k]["s_pp_um"])
    smax = per[top]["s_pp_um"]
    alarm, trip = smax >= b["alarm"], smax >= b["trip"]
    rpm = 60.0 * float(speed_hz)
    return {"speed_hz": float(speed_hz), "speed_rpm": rpm, "in_speed_range": lim.n_min_rpm <= rpm <= lim.n_max_rpm,
            "limits_um": b, "probes": per, "s_pp_max_um": smax, "probe_max": top, "zone": lim.zone(smax, speed_hz),
            "alarm": bool(alarm), "trip": bool(trip), "level": "ERROR" if trip else "WARN" if alarm else "OK",
            "standard": lim.standard}


def zone_track(time_s, angle_deg, y_m, z_m, limits: ZoneLimits | None = None, probes=DEFAULT_PROBES,
               revs: int = 1) -> dict:
    """S_pp per probe and zone for every block of ``revs`` whole revolutions (a run-up or coast-down):
    ``{"speed_hz": [...], "time_s": [...], "s_pp_um": {probe: [...]}, "zone": [...], "limits_um": {..: [...]}}``."""
    from .orders import unwrap_angle_deg
    lim = limits or ZoneLimits()
    th = unwrap_angle_deg(angle_deg)
    t = np.asarray(time_s, dtype=float)
    sig = _probe_signals(y_m, z_m, probes)
    rev = np.floor(th / 360.0 / revs).astype(np.int64)
    cuts = np.flatnonzero(np.diff(rev)) + 1
    starts, ends = cuts[:-1], cuts[1:]           # whole blocks only (the first and last may be partial)
    out = {"speed_hz": [], "time_s": [], "s_pp_um": {n: [] for n in sig}, "zone": []}
    for a, e in zip(starts, ends):
        if e - a < 4:
            continue
        dur = t[e] - t[a]
        sp = (th[e] - th[a]) / 360.0 / dur if dur > 0 else float("nan")
        out["speed_hz"].append(float(sp))
        out["time_s"].append(float(0.5 * (t[a] + t[e - 1])))
        worst = 0.0
        for n, x in sig.items():
            v = float(np.ptp(x[a:e]) * 1e6)
            out["s_pp_um"][n].append(v)
            worst = max(worst, v)
        out["zone"].append(lim.zone(worst, sp) if math.isfinite(sp) and sp > 0 else "?")
    sp = np.asarray(out["speed_hz"])
    out["limits_um"] = {k: np.asarray(v).tolist() for k, v in lim.boundaries_um(sp).items()}
    out["standard"] = lim.standard
    return out


def _fmt(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def zone_status(z: dict, hardware_id: str = "", status: str = ZONE_STATUS_NAME) -> dict:
    """``diagnostic_msgs/DiagnosticStatus`` fields of :func:`assess`'s result: level OK / WARN (alarm) /
    ERROR (trip); message with the zone, S_pp and limits; key-values zone, s_pp_um.<probe>, limits."""
    b = z["limits_um"]
    msg = (f"zone {z['zone']}: S_pp {z['s_pp_max_um']:.3g} um ({z['probe_max']}) at {z['speed_rpm']:.0f} r/min; "
           f"A/B {b['A/B']:.3g}, B/C {b['B/C']:.3g}, C/D {b['C/D']:.3g} um"
           + ("; TRIP" if z["trip"] else "; ALARM" if z["alarm"] else ""))
    pairs = [("zone", z["zone"]), ("s_pp_max_um", z["s_pp_max_um"]), ("probe_max", z["probe_max"])]
    for name, p in z["probes"].items():
        pairs += [(f"s_pp_um.{name}", p["s_pp_um"]), (f"zone.{name}", p["zone"])]
    pairs += [(f"limit_um.{k}", v) for k, v in b.items()]
    pairs += [("alarm", z["alarm"]), ("trip", z["trip"]), ("speed_rpm", z["speed_rpm"]),
              ("in_speed_range", z["in_speed_range"]), ("standard", z["standard"])]
    return {"level": _LEVEL[z["level"]], "name": status, "message": msg, "hardware_id": str(hardware_id),
            "values": [{"key": k, "value": _fmt(v)} for k, v in pairs]}


def limits_from_params(values: dict) -> ZoneLimits:
    """ZoneLimits from ``zones.*`` parameter values (missing ones: defaults); ValueError naming the field."""
    base = asdict(ZoneLimits())
    for k in list(base):
        if f"zones.{k}" in values:
            base[k] = float(values[f"zones.{k}"])
    return ZoneLimits(**base)
