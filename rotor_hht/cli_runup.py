"""``rotor-hht runup FILE --out-dir DIR [--json]``: run-up / coast-down analysis of a recording.

    rotor-hht simulate --speed-profile ramp:5:50:20 --out out/ramp.npz
    rotor-hht runup out/ramp.npz --out-dir out/runup        # figures + runup.json, a summary on stdout
    rotor-hht runup rec.mcap --out-dir out/runup --json     # the report (peaks per order, zones) as JSON

The analysis is :func:`hht_monitor_node.runup.analyze_runup` (orders tracked on the keyphasor with
the Vold-Kalman filter, non-synchronous content reported apart, resonances named; Bode, polar,
waterfall, centreline, orbit with clearance, zones, HHS against time). With
``--model-criticals`` and a simulator recording (its ``config_yaml``) the model's critical
speeds (1X, 2X, 3X crossing the first forward mode) are marked on the Bode plots, labelled as
inside knowledge.
"""
from __future__ import annotations

import json

from rotor_hht.cli_checks import deprecated_alias, input_file, int_arg, output_dir, positive_float_arg
from rotor_hht.cli_checks import error_exit as _error

__all__ = ["register"]


def register(subparsers) -> None:
    p = subparsers.add_parser("runup", help="run-up / coast-down: Bode, polar, waterfall, orbit, zones (.npz, .mcap)",
                              description="Order tracking (1/2X, 1X, 2X, 3X against speed) of a recording with a "
                                          "keyphasor, the peaks per order, shaft-vibration zones and the run-up "
                                          "figures.")
    p.add_argument("file", metavar="FILE", help="recording: .npz (rotor-hht simulate) or .mcap (/rotor/vibration)")
    p.add_argument("--out-dir", dest="out", default="out/runup", metavar="DIR",
                   help="output folder, created if missing (default out/runup)")
    deprecated_alias(p, "--out", "--out-dir", "out")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.add_argument("--no-figures", action="store_true", help="skip the figures")
    p.add_argument("--no-hhs", action="store_true", help="skip the Hilbert-Huang spectrum of the whole run")
    p.add_argument("--bandwidth-hz", type=positive_float_arg(50.0, " Hz"), default=None, metavar="HZ",
                   help="half-bandwidth of the Vold-Kalman order filters, one for every order (default: from the "
                        "sweep rate, max(0.25 Hz, sqrt(k x |df/dt|)) for order k; docs/runup.md)")
    p.add_argument("--revs", type=int_arg(1, 64), default=2, metavar="N",
                   help="revolutions per block of the waterfall in orders, 1 to 64 (default 2: 1/2X is resolved)")
    p.add_argument("--points-per-rev", type=int_arg(8, 4096), default=64, metavar="N",
                   help="angle samples a revolution of the waterfall in orders, 8 to 4096 (default 64)")
    p.add_argument("--clearance-um", type=float, default=None, metavar="UM",
                   help="radial clearance to draw (default: from a simulator recording's configuration, if any)")
    p.add_argument("--model-criticals", action="store_true",
                   help="mark the model's critical speeds (from the recording's simulator configuration)")
    g = p.add_argument_group("shaft-vibration zones (S_pp = k / sqrt(n) um, n in r/min)")
    g.add_argument("--k-ab", type=float, default=4800.0, help="A/B boundary constant k (default 4800)")
    g.add_argument("--k-bc", type=float, default=9000.0, help="B/C boundary constant k (default 9000)")
    g.add_argument("--k-cd", type=float, default=13200.0, help="C/D boundary constant k (default 13200)")
    g.add_argument("--alarm-factor", type=float, default=1.0, help="ALARM at this x B/C (default 1)")
    g.add_argument("--trip-factor", type=float, default=1.0, help="TRIP at this x C/D (default 1)")
    p.set_defaults(func=_cmd_runup)


def _criticals(rec_path: str):
    """The model's 1X / 2X / 3X crossings of the first forward mode, from a .npz's config_yaml (or None)."""
    import numpy as np

    from rotor_sim_node.model.config import from_dict
    from rotor_sim_node.model.critical import critical_speed
    try:
        with np.load(rec_path, allow_pickle=False) as d:
            text = str(d["config_yaml"]) if "config_yaml" in d.files else None
    except (OSError, ValueError):
        return None
    if text is None:
        return None
    import yaml
    cfg = from_dict(yaml.safe_load(text))
    return [{"speed_hz": critical_speed(cfg, k), "order": float(k), "label": f"{k}X x forward 1"} for k in (1, 2, 3)]


def _cmd_runup(args) -> int:
    from hht_monitor_node.runup import analyze_runup, format_runup, load_runup
    from hht_monitor_node.zones import ZoneLimits
    if args.clearance_um is not None and not (args.clearance_um > 0 and args.clearance_um < 1e9):
        return _error(f"--clearance-um = {args.clearance_um!r} is invalid: allowed a finite clearance > 0 um")
    input_file(args.file, "FILE")
    output_dir(args.out, "--out-dir")
    try:
        lim = ZoneLimits(k_ab=args.k_ab, k_bc=args.k_bc, k_cd=args.k_cd, alarm_factor=args.alarm_factor,
                         trip_factor=args.trip_factor)
        rec = load_runup(args.file)
        crit = _criticals(args.file) if args.model_criticals else None
        rep = analyze_runup(rec, args.out, revs=args.revs, points_per_rev=args.points_per_rev, zone_limits=lim,
                            clearance_m=None if args.clearance_um is None else args.clearance_um * 1e-6,
                            figures=not args.no_figures, hhs=not args.no_hhs, criticals=crit,
                            criticals_note="model, inside knowledge" if crit else "", bandwidth_hz=args.bandwidth_hz)
    except ValueError as exc:              # ConfigError and McapError are ValueErrors too
        return _error(str(exc))
    rep.pop("_track", None)
    if crit:
        rep["model_criticals_hz"] = {c["label"]: round(c["speed_hz"], 4) for c in crit}
    if args.json:
        print(json.dumps(rep, indent=1))
    else:
        print(format_runup(rep))
        print(f"wrote {args.out}/runup.json")
    return 0
