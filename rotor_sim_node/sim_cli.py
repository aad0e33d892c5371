"""``rotor-hht`` subcommands of the simulator: modal, simulate, config, bench."""
from __future__ import annotations

import json
import sys

import numpy as np

from .model.config import CASES, PRESETS, ConfigError, dump_yaml, load_yaml, preset

__all__ = ["register", "config_from_args", "add_config_args"]


def add_config_args(p, case: bool = True) -> None:
    """--preset / --config (mutually exclusive) and --case, shared by every command."""
    g = p.add_mutually_exclusive_group()
    g.add_argument("--preset", choices=sorted(PRESETS), default=None, help="named parameter set (default: paper)")
    g.add_argument("--config", metavar="FILE.yaml", default=None,
                   help="configuration file (as printed by 'rotor-hht config')")
    if case:
        p.add_argument("--case", choices=CASES, default="healthy", help="fault case of the preset")


def config_from_args(args):
    """The RotorConfig the arguments name (a --config file replaces preset and case)."""
    if getattr(args, "config", None):
        return load_yaml(args.config)
    return preset(args.preset or "paper", getattr(args, "case", "healthy"))


def _modal(args) -> int:
    from .model.modal import natural_frequencies
    cfg = config_from_args(args)
    speed = cfg.speed_hz if args.speed is None else args.speed
    fr = natural_frequencies(cfg, speed, max_hz=args.max_hz)
    if args.json:
        print(json.dumps({"speed_hz": speed, "frequencies_hz": fr}, indent=2))
    else:
        print(f"natural frequencies at {speed:g} Hz spin (undamped, up to {args.max_hz:g} Hz)")
        for kind, fs in fr.items():
            print(f"  {kind:10s} " + ", ".join(f"{f:.3f}" for f in fs))
    if args.campbell:
        from .model.modal import campbell
        speeds = np.linspace(0.0, args.campbell_max, 21)
        labels, freqs = campbell(cfg, speeds, n_per_kind=2, max_hz=args.campbell_max_hz)
        from hht_monitor_node.figures import campbell_figure
        campbell_figure(speeds, freqs, labels, args.campbell, operating_speed_hz=cfg.speed_hz, orders=(1, 2, 3))
        print(f"Campbell diagram written to {args.campbell}")
    return 0


def _simulate(args) -> int:
    from .model.simulate import run
    cfg = config_from_args(args)
    if args.model:
        cfg = cfg.replace(**{"integration.model": args.model})
    out = args.out
    if not out.endswith(".npz"):         # checked before the (long) run
        raise ConfigError(f"--out = {out!r} is invalid: allowed a file name ending in .npz")
    res = run(cfg, args.revolutions, progress=True)
    from pathlib import Path
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    np.savez(out, sample_rate_hz=res.sample_rate_hz, speed_hz=cfg.speed_hz, config_yaml=dump_yaml(cfg),
             **res.arrays())
    print(f"wrote {out}: {len(res.time_s)} samples at {res.sample_rate_hz:g} Hz "
          f"({args.revolutions:g} revolutions after {cfg.integration.warmup_revolutions:g} of warm-up)")
    if args.figure:
        from hht_monitor_node.figures import four_panel_figure
        four_panel_figure(res.lateral_y_m[-1440:], res.sample_rate_hz, cfg.speed_hz, args.figure,
                          title=f"{args.case if not args.config else args.config}: vertical response",
                          unit="m")
        print(f"wrote {args.figure}")
    return 0


def _config(args) -> int:
    sys.stdout.write(dump_yaml(config_from_args(args)))
    return 0


def _bench(args) -> int:
    from .bench import bench
    cfg = config_from_args(args) if args.config else None
    report = bench(cases=args.cases, cfg=cfg, repeats=args.repeats, memory=not args.no_memory)
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        from .bench import format_report
        print(format_report(report))
    return 0


def register(sub) -> None:
    p = sub.add_parser("modal", help="natural frequencies (and a Campbell diagram)")
    add_config_args(p)
    p.add_argument("--speed", type=float, default=None, help="spin speed in Hz (default: the configured speed)")
    p.add_argument("--max-hz", type=float, default=1000.0)
    p.add_argument("--campbell", metavar="FILE.png", default=None, help="also write a Campbell diagram")
    p.add_argument("--campbell-max", type=float, default=60.0, help="highest speed of the Campbell diagram (Hz)")
    p.add_argument("--campbell-max-hz", type=float, default=400.0, help="highest frequency of the Campbell diagram")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_modal)

    p = sub.add_parser("simulate", help="simulate the rotor and write a .npz recording")
    add_config_args(p)
    p.add_argument("--revolutions", type=float, default=4.0, help="revolutions to record after the warm-up")
    p.add_argument("--out", required=True, metavar="FILE.npz")
    p.add_argument("--model", choices=("full", "reduced"), default=None)
    p.add_argument("--figure", metavar="FILE.png", default=None, help="also write the four-panel figure")
    p.set_defaults(func=_simulate)

    p = sub.add_parser("config", help="print the complete configuration as YAML")
    add_config_args(p)
    p.set_defaults(func=_config)

    p = sub.add_parser("bench", help="real-time factor of the full and reduced models per case")
    add_config_args(p, case=False)
    p.add_argument("--cases", nargs="+", choices=CASES, default=list(CASES))
    p.add_argument("--repeats", type=int, default=40, help="timed segments of 72 samples per model and case")
    p.add_argument("--no-memory", action="store_true", help="skip the 100-revolution peak-memory run")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_bench)
