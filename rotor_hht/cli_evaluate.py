"""``rotor-hht`` subcommands of the detector evaluation: evaluate, tune-detector, evaluate-onset, imf-stability.

    rotor-hht evaluate [--n-cases 1000] [--seed 2] [--workers W] [--scheduler ADDR] [--out-dir DIR] [--figures DIR]
    rotor-hht tune-detector [--n-cases 600] [--seed 1] [--write hht_monitor_node/score_model.json]
    rotor-hht evaluate-onset [--out-dir DIR] [--hours H]
    rotor-hht imf-stability [--windows 100]

Every run goes through the shared task engine (:func:`rotor_hht.engine.run_batches`) with the
flags of ``rotor-hht sweep`` (:mod:`rotor_hht.cli_engine`): ``--workers 0`` serial in this
process, default a local Dask cluster on 127.0.0.1 with one worker per core, ``--scheduler
tcp://host:8786`` an existing cluster, ``--batch-size K`` cases per task. ``--cases`` and
``--out`` are the deprecated spellings of ``--n-cases`` and ``--out-dir``.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

from rotor_hht.cli_checks import CliError, deprecated_alias, int_arg, output_dir
from rotor_hht.cli_checks import error_exit as _error
from rotor_hht.cli_engine import add_engine_arguments, engine_kwargs

__all__ = ["register"]

_BATCH_HELP = "cases per engine task (default: the engine's, about eight tasks per worker)"


def _snrs(text: str) -> tuple:
    try:
        vals = tuple(float(v) for v in text.split(","))
    except ValueError:
        vals = ()
    if not vals or not all(math.isfinite(v) for v in vals):
        raise CliError(f"--snr = {text!r} is invalid: allowed comma-separated finite SNRs in dB, e.g. 40,30,20")
    return vals


def register(subparsers) -> None:
    from .studies.evaluate import DEFAULT_CASES, REPORT_SEED, TUNE_CASES, TUNE_SEED
    p = subparsers.add_parser("evaluate", help="the detector on the labelled case space (default path, lateral-only)",
                              description="Simulate the labelled case space (rotors, speeds, cracks, clearances, "
                                          "unbalance; reduced model), feed every window at 40, 30 and 20 dB SNR "
                                          "through the monitor pipeline with its defaults and print the confusion "
                                          "matrices, balanced accuracy, recall and AUC; also lateral-only and the "
                                          "paper's four cases (design cases, reported apart).")
    p.add_argument("--n-cases", type=int, default=DEFAULT_CASES, metavar="N", dest="cases",
                   help=f"cases (default {DEFAULT_CASES})")
    deprecated_alias(p, "--cases", "--n-cases", "cases", type=int)
    p.add_argument("--seed", type=int, default=REPORT_SEED, metavar="S",
                   help=f"space seed (default {REPORT_SEED}, the report seed; the models were tuned on {TUNE_SEED})")
    p.add_argument("--snr", default="40,30,20", metavar="DB,..", help="noise levels (default 40,30,20)")
    p.add_argument("--windows", type=int_arg(1, 100), default=2, metavar="K",
                   help="windows of four revolutions per case and noise level, 1 to 100 (default 2)")
    p.add_argument("--out-dir", default="out/evaluate", metavar="DIR", dest="out",
                   help="folder of the records (cases_seed<S>.jsonl, resumable) and the report "
                        "(report_seed<S>.json), created if missing (default out/evaluate)")
    deprecated_alias(p, "--out", "--out-dir", "out")
    p.add_argument("--figures", default=None, metavar="DIR",
                   help="also draw the ROC and accuracy-over-space figures into this folder (created if missing)")
    p.add_argument("--no-design", action="store_true", help="skip the paper's four cases")
    p.add_argument("--fresh", action="store_true", help="ignore records already in the output folder")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    add_engine_arguments(p, batch_help=_BATCH_HELP)
    p.set_defaults(func=_cmd_evaluate)

    p = subparsers.add_parser("tune-detector", help="fit the detector's score models on the tuning seed",
                              description="Features of every window of the tuning seed's cases (no decision), "
                                          "then one logistic score per fault and channel mode; writes the models "
                                          "(JSON) with --write.")
    p.add_argument("--n-cases", type=int, default=TUNE_CASES, metavar="N", dest="cases",
                   help=f"cases (default {TUNE_CASES}, what the packaged models were fitted on)")
    deprecated_alias(p, "--cases", "--n-cases", "cases", type=int)
    p.add_argument("--seed", type=int, default=TUNE_SEED, metavar="S", help=f"tuning seed (default {TUNE_SEED})")
    p.add_argument("--out-dir", default="out/evaluate", metavar="DIR", dest="out",
                   help="feature records (features_seed<S>.jsonl; default out/evaluate)")
    deprecated_alias(p, "--out", "--out-dir", "out")
    p.add_argument("--write", default=None, metavar="FILE.json",
                   help="write the models here (hht_monitor_node/score_model.json replaces the packaged ones)")
    p.add_argument("--json", action="store_true", help="print the fit summary as JSON")
    add_engine_arguments(p, batch_help=_BATCH_HELP)
    p.set_defaults(func=_cmd_tune)

    p = subparsers.add_parser("evaluate-onset", help="detection delay of faults starting mid-stream; false alarms",
                              description="Streams through the monitor pipeline: a rub that starts when the clearance "
                                          "is lowered at run time and a crack that appears or deepens (detection "
                                          "delay in windows, median and maximum), and long healthy noisy streams "
                                          "(false alarms per hour of simulated time).")
    p.add_argument("--out-dir", default="out/onset", metavar="DIR", dest="out",
                   help="report.json goes here (default out/onset)")
    deprecated_alias(p, "--out", "--out-dir", "out")
    p.add_argument("--n-cases", type=int, default=None, metavar="N", dest="cases",
                   help="onset streams per scenario (default 24)")
    deprecated_alias(p, "--cases", "--n-cases", "cases", type=int)
    p.add_argument("--hours", type=float, default=None, metavar="H",
                   help="simulated hours of healthy streams for the false-alarm rate (default 1.0)")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    add_engine_arguments(p, batch_help=_BATCH_HELP)
    p.set_defaults(func=_cmd_onset)

    p = subparsers.add_parser("imf-stability", help="IMF count and meaning over consecutive windows; EMD vs masked sift",
                              description="For steady signals of each case, the number of IMFs and which IMF holds "
                                          "1X over consecutive windows, with PyEMD's EMD (the monitor's) and the "
                                          "emd package's masked sift.")
    p.add_argument("--windows", type=int, default=100, metavar="N", help="consecutive windows per case (default 100)")
    p.add_argument("--snr", type=float, default=30.0, metavar="DB", help="noise level (default 30)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    add_engine_arguments(p, batch_help=_BATCH_HELP)
    p.set_defaults(func=_cmd_stability)


def _cmd_evaluate(args) -> int:
    from .engine import EngineError
    from .studies.evaluate import design_cases, format_report, run_space, summarize
    snrs = _snrs(args.snr)                       # every check before any work or file
    out = output_dir(args.out, "--out-dir")
    if args.figures:
        output_dir(args.figures, "--figures")
    cache = out / f"cases_seed{args.seed}.jsonl"
    existed = cache.exists()
    try:
        if args.fresh and existed:
            cache.unlink()
        records = run_space(args.cases, args.seed, snrs=snrs, windows=args.windows, **engine_kwargs(args),
                            progress=not args.json, cache=cache)
    except (ValueError, EngineError) as exc:
        _drop_empty(cache, existed and not args.fresh)
        return _error(str(exc))
    except BaseException:
        _drop_empty(cache, existed and not args.fresh)
        raise
    rep = summarize(records)
    if not args.no_design:
        rep["design_cases"] = design_cases(snrs=(None,) + tuple(snrs))
    out.mkdir(parents=True, exist_ok=True)
    (out / f"report_seed{args.seed}.json").write_text(json.dumps(rep), encoding="utf-8")
    if args.figures:
        from .studies.evaluate_figures import accuracy_map_figure, roc_figure
        roc_figure(rep, Path(args.figures) / "detector_roc.png")
        accuracy_map_figure(records, Path(args.figures) / "detector_accuracy_space.png")
    if args.json:
        print(json.dumps({k: v for k, v in rep.items()}, indent=1))
        return 0
    print(format_report(rep))
    if "design_cases" in rep:
        print("\npaper cases (design cases: not in the space, not used for tuning; decisions of 3 windows):")
        for case, per in rep["design_cases"].items():
            print(f"  {case:<10}" + "  ".join(f"{k}: {','.join(v)}" for k, v in per.items()))
    print(f"\nwrote {cache} and {out / f'report_seed{args.seed}.json'}")
    return 0


def _drop_empty(path: Path, keep: bool) -> None:
    """Remove a records file this run created and left empty (nothing partial behind a failed run)."""
    try:
        if not keep and path.is_file() and path.stat().st_size == 0:
            path.unlink()
    except OSError:
        pass


def _cmd_tune(args) -> int:
    from .engine import EngineError
    from .studies.evaluate import run_space
    from .studies.tune_detector import fit_models, write_score_model
    out = output_dir(args.out, "--out-dir")
    if args.write:
        from .cli_checks import output_file
        output_file(args.write, "--write", (".json",))
    cache = out / f"features_seed{args.seed}.jsonl"
    existed = cache.exists()
    try:
        records = run_space(args.cases, args.seed, tuning=True, **engine_kwargs(args), progress=not args.json, cache=cache)
        models, info = fit_models(records)
    except (ValueError, EngineError) as exc:
        _drop_empty(cache, existed)
        return _error(str(exc))
    info.update({"seed": args.seed, "cases": args.cases})
    if args.write:
        write_score_model(models, info, args.write)
    if args.json:
        print(json.dumps({k: v for k, v in info.items() if k != "novelty"}, indent=1))
    else:
        for mode, m in info["modes"].items():
            acc = ", ".join(f"{k} dB {100 * v:.1f} %" for k, v in m["training_balanced_accuracy"].items())
            print(f"{mode:<20} {m['windows']} windows; training balanced accuracy {acc}")
        if args.write:
            print(f"wrote {args.write}")
    return 0


def _cmd_onset(args) -> int:
    from .engine import EngineError
    from .studies.onset import format_onset, run_onset
    output_dir(args.out, "--out-dir")
    try:
        kw = {k: v for k, v in (("cases", args.cases), ("hours", args.hours)) if v is not None}
        rep = run_onset(**engine_kwargs(args), progress=not args.json, **kw)
    except (ValueError, EngineError) as exc:
        return _error(str(exc))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "report.json").write_text(json.dumps(rep), encoding="utf-8")
    print(json.dumps(rep, indent=1) if args.json else format_onset(rep))
    return 0


def _cmd_stability(args) -> int:
    from .engine import EngineError
    from .studies.imf_stability import format_stability, run_stability
    try:
        rep = run_stability(windows=args.windows, snr_db=args.snr, **engine_kwargs(args), progress=not args.json)
    except (ValueError, EngineError) as exc:
        return _error(str(exc))
    print(json.dumps(rep, indent=1) if args.json else format_stability(rep))
    return 0
