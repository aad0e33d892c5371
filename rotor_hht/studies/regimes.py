"""The command line of the regime maps: the rub maps (:mod:`rotor_hht.studies.rub_regime`) and the
crack_rub maps (:mod:`rotor_hht.studies.crack_rub_regime`), run, summarised and drawn together.

    python -m rotor_hht.studies.regimes --out DIR [--maps a,b] [--workers 2] [--figures DIR]
        [--cases [--preset NAME]] [--basin] [--no-run] [--every-figure]

docs/rub_regime.md shows and explains the results.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from rotor_hht.studies import crack_rub_regime as cr  # noqa: F401 - registers the crack_rub maps
from rotor_hht.studies.rub_regime import (
    LIGHT,
    all_maps,
    basin_scan,
    format_point,
    load_map,
    map_points,
    paper_cases_report,
    record_key,
    run_map,
    statistics_report,
    summarise,
)

__all__ = ["main"]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m rotor_hht.studies.regimes", description=__doc__.split("\n")[0])
    ap.add_argument("--out", required=True, help="directory of the map records (<map>.jsonl)")
    ap.add_argument("--maps", default=",".join(all_maps()), help="comma-separated map names (default: all)")
    ap.add_argument("--workers", type=int, default=2, help="Dask worker processes; 0 = serial (default 2)")
    ap.add_argument("--figures", default=None, help="also draw the figures into this directory")
    ap.add_argument("--no-run", action="store_true", help="only draw figures from stored records")
    ap.add_argument("--cases", action="store_true",
                    help="also print the four paper cases at the preset (full order, 16 revolutions) and "
                         "crack_rub's full vs reduced statistics")
    ap.add_argument("--preset", default="paper", help="the preset --cases reports (default paper; "
                                                       "paper_light_damping: the island)")
    ap.add_argument("--basin", action="store_true",
                    help="also print which attractor the preset reaches from scaled starts (reduced model)")
    ap.add_argument("--every-figure", action="store_true",
                    help="draw both figures of every map (default: those docs/rub_regime.md shows)")
    args = ap.parse_args(argv)
    names = [n for n in args.maps.split(",") if n]
    for n in names:
        if n not in all_maps():
            print(f"error: --maps: {n!r} is not a map; allowed: {', '.join(all_maps())}", file=sys.stderr)
            return 2
    if not args.no_run:
        for n in names:
            run_map(n, args.out, workers=args.workers)
    for n in names:
        spec = map_points(n)
        want = {record_key(p) for p in spec["points"]}
        recs = [r for r in load_map(Path(args.out) / f"{n}.jsonl") if record_key(r["point"]) in want]
        if not recs:
            continue
        cases = {r["point"].get("case", "rub") for r in recs}
        if "crack_rub" in cases:            # crack_rub_regime's maps: its summaries
            print((cr.joint_report if "rub" in cases else cr.summarise_crack_rub)(n, recs))
        else:
            print(summarise(n, recs))
        if spec.get("figure", True) is False:
            for r in recs:
                print("  " + format_point(r))
    if args.cases:
        from rotor_sim_node.model.config import PRESETS
        if args.preset not in PRESETS:
            print(f"error: --preset: {args.preset!r} is not a preset; allowed: {', '.join(PRESETS)}", file=sys.stderr)
            return 2
        print(paper_cases_report(name=args.preset))
        print(statistics_report(name=args.preset))
    if args.basin:
        print(basin_scan(workers=args.workers))
        print(basin_scan(LIGHT, workers=args.workers))
    if args.figures:
        from rotor_hht.studies.rub_regime_figures import draw_all, preset_response
        for path in draw_all(args.out, args.figures, names, every=args.every_figure) + cr.draw(args.out, args.figures,
                                                                                               names):
            print(path)
        print(preset_response(Path(args.figures) / "rub_preset_period2.png"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
