"""The detector on the labelled case space: every case through the monitor's default path.

    records = run_space(1000, seed=REPORT_SEED, workers=2)     # one record per case (JSON-ready)
    rep = summarize(records)                                   # confusion, balanced accuracy, recall, ROC, AUC
    print(format_report(rep))

Per case (:mod:`.space_cases`) and per noise level (40, 30, 20 dB) the noisy windows are
fed, in chunks of 90 samples, through :class:`hht_monitor_node.pipeline.MonitorPipeline`
with its defaults, the node's configuration (torsional natural frequency estimated
from the data, the packaged score models): the **default path**. The lateral-only
decision of the same window is the detector on the same window's features without
the torsional ones (:func:`hht_monitor_node.features.drop_torsional`: the lateral
features are computed from the lateral channels alone, so they are what a pipeline
without the torsional channel computes; ``tests/test_lateral_only.py`` checks it).
The one-probe decisions (``one_probe_torsional``, ``one_probe``) are the detector on the
features of the y probe alone (with and without torsion).
Each window is scored on its own decision (``window_decision``, no hysteresis; the
hysteresis is measured by :mod:`.onset`). A window the monitor gives no decision
(discarded with a reason) counts as wrong, in the column ``none``.

:func:`case_features` gives, for tuning, the features of the same windows as the
pipeline computes them (same function, same arguments), without a decision.

Seeds: the score models were tuned on :data:`TUNE_SEED`; results are reported on
:data:`REPORT_SEED`. The paper's four cases are not in the space and were not used
for tuning: :func:`design_cases` reports them apart.
"""
from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np

from hht_monitor_node.messages import json_safe as _clean

from .metrics import CLASSES, COLUMNS, auc, balanced_accuracy, confusion_matrix, recall, roc_curve
from .space_cases import SNR_LEVELS_DB, SpaceCase, make_space_cases, simulate_space_case, with_noise
from .space_confounders import geometry

__all__ = ["DEFAULT_CASES", "TUNE_CASES", "TUNE_SEED", "REPORT_SEED", "MODES", "window_inputs", "case_features", "evaluate_case",
           "run_space", "summarize", "format_report", "design_cases", "load_records", "save_records"]

DEFAULT_CASES = 1000
#: cases of the tuning seed the packaged score models were fitted on (hht_monitor_node/score_model.json "tuning")
TUNE_CASES = 600
TUNE_SEED = 1
REPORT_SEED = 2
#: the decisions scored: the default path (all channels), lateral-only, and one probe (y) with and without torsion
MODES = ("full", "lateral", "one_probe_torsional", "one_probe")
_CHANNELS = ("shaft_angle_deg", "lateral_y_m", "lateral_z_m", "torsional_rad")


def _case_meta(sim: dict) -> dict:
    return {"case": sim["case"].as_dict(), "critical_hz": sim["critical_hz"], "torsional_hz": sim["torsional_hz"],
            "speed_hz": sim["speed_hz"], "clearance_m": sim["clearance_m"], "excursion_m": sim["excursion_m"],
            "half_orbit_m": sim["half_orbit_m"], "rub_margin_used": sim.get("rub_margin_used"),
            "truth": list(sim["truth"]),
            "contact_fraction": list(sim["contact_fraction"]), "contact_before": list(sim["contact_before"])}


def window_inputs(noisy: dict, w: int, rotor_frame: bool = True) -> tuple:
    """``(y, z, t, fs, f_rot, angle)`` of window ``w`` as :class:`MonitorPipeline` hands them to
    ``compute_features`` (f_rot from the keyphasor angle over the window; the two probes turned into the
    rotor frame by the case's probe geometry, as the pipeline does; ``rotor_frame`` False: the probes' own
    readings, what one probe alone gives)."""
    n = 360 * noisy["revolutions"]
    sl = slice(w * n, (w + 1) * n)
    a = noisy["shaft_angle_deg"][sl]
    fs = noisy["fs"]
    f_rot = float((a[-1] - a[0]) / (a.size - 1) * fs / 360.0)
    y, z = noisy["lateral_y_m"][sl], noisy["lateral_z_m"][sl]
    if rotor_frame:
        y, z = geometry(noisy["case"].confounders).to_rotor_frame(y, z)
    return (y, z, noisy["torsional_rad"][sl], fs, f_rot, a)


def case_features(case: SpaceCase, *, snrs=SNR_LEVELS_DB, windows: int = 2) -> dict:
    """The case's record with, per noise level and window, the features (no decision): the tuning table.
    ``features``: both probes and torsion; ``features_1p``: the y probe and torsion."""
    from hht_monitor_node.features import compute_features
    sim = simulate_space_case(case, windows=windows)
    rec = _case_meta(sim)
    rec["windows"] = []
    for snr in snrs:
        noisy = with_noise(sim, snr)
        for w in range(windows):
            y, z, t, fs, f_rot, a = window_inputs(noisy, w)
            p1 = window_inputs(noisy, w, rotor_frame=False)[0]            # one probe: its own reading
            row = {"snr_db": snr, "window": w}
            for key, yy, zz in (("features", y, z), ("features_1p", p1, None)):
                try:
                    f, _ = compute_features(yy, zz, t, fs, f_rot, shaft_angle_deg=a)
                    f.pop("burst_angles_deg", None)
                except ValueError as exc:
                    f = None
                    row["error"] = str(exc)
                row[key] = f
            rec["windows"].append(row)
    return _clean(rec)


def _decision_record(d=None, reason: str | None = None) -> dict:
    if d is None:
        return {"decision": None, "reason": reason, "scores": None}
    return {"decision": d.window_decision, "held": d.decision, "scores": {k: round(v, 5) for k, v in d.scores.items()},
            "note": d.note, "reason": d.reason or None, "contact": len(d.contact),
            "novelty": None if d.novelty is None else d.novelty["distance"]}


def evaluate_case(case: SpaceCase, *, snrs=SNR_LEVELS_DB, windows: int = 2, detector_config=None,
                  keep_features: bool = False) -> dict:
    """Simulate one case and decide each window at each noise level, on the default path and lateral-only."""
    from hht_monitor_node.detector import InvalidWindow, classify_window
    from hht_monitor_node.features import compute_features, drop_torsional
    from hht_monitor_node.pipeline import MonitorPipeline, run_arrays
    t0 = time.perf_counter()
    sim = simulate_space_case(case, windows=windows)
    rec = _case_meta(sim)
    rec["windows"] = []
    for snr in snrs:
        noisy = with_noise(sim, snr)
        seen: dict = {}
        win_deg = 360.0 * noisy["revolutions"]

        def capture(*args, **kwargs):
            f, h = compute_features(*args, **kwargs)
            seen[int(np.floor(kwargs["shaft_angle_deg"][0] / win_deg + 1e-9))] = f
            return f, h

        pipe = MonitorPipeline(detector_config, revolutions=noisy["revolutions"], features_fn=capture,
                               probes=geometry(case.confounders))
        results, pipe = run_arrays({k: noisy[k] for k in _CHANNELS}, noisy["fs"], pipeline=pipe)
        by_index = {r.index: r for r in results}
        discarded = {e.window: e.detail.split("discarded: ", 1)[-1] for e in pipe.events
                     if e.kind == "window_discarded"}
        for w in range(windows):
            r = by_index.get(w)
            row = {"snr_db": snr, "window": w}
            if r is not None:
                row["full"] = _decision_record(r)
                row["full"]["torsional_hz"] = r.features.get("torsional_hz")
                row["full"]["tn_method"] = r.features.get("tn_method")
                feats = r.features
            else:
                row["full"] = _decision_record(None, discarded.get(w, "not analysed"))
                feats = seen.get(w)
            if feats is None:                                   # discarded before its features: recompute
                y, z, t, fs, f_rot, a = window_inputs(noisy, w)
                try:
                    feats, _ = compute_features(y, z, t, fs, f_rot, shaft_angle_deg=a)
                except ValueError as exc:
                    feats = None
                    row["lateral"] = _decision_record(None, f"error ({exc})")
            if feats is not None:
                try:
                    row["lateral"] = _decision_record(classify_window(drop_torsional(feats), pipe.config))
                except InvalidWindow as exc:
                    row["lateral"] = _decision_record(None, f"invalid ({exc.reason})")
                if keep_features:
                    row["features"] = {k: v for k, v in feats.items() if k != "burst_angles_deg"}
            y, _z, t, fs, f_rot, a = window_inputs(noisy, w, rotor_frame=False)
            try:
                f1, _ = compute_features(y, None, t, fs, f_rot, shaft_angle_deg=a)
            except ValueError as exc:
                f1 = None
                row["one_probe_torsional"] = row["one_probe"] = _decision_record(None, f"error ({exc})")
            for mode, ff in (("one_probe_torsional", f1), ("one_probe", None if f1 is None else drop_torsional(f1))):
                if ff is None:
                    continue
                try:
                    row[mode] = _decision_record(classify_window(ff, pipe.config))
                except InvalidWindow as exc:
                    row[mode] = _decision_record(None, f"invalid ({exc.reason})")
            rec["windows"].append(row)
    rec["seconds"] = round(time.perf_counter() - t0, 3)
    return _clean(rec)


def _batch_features(items: list) -> list:
    return [case_features(c, snrs=s, windows=w) for c, s, w in items]


def _batch_evaluate(items: list) -> list:
    return [evaluate_case(c, snrs=s, windows=w, detector_config=d, keep_features=k) for c, s, w, d, k in items]


def load_records(path) -> dict:
    """``{case index: record}`` of a JSON-lines file written by :func:`run_space` (empty if absent)."""
    p = Path(path)
    out = {}
    if p.is_file():
        for line in p.read_text(encoding="utf-8").splitlines():
            if line.strip():
                r = json.loads(line)
                out[int(r["case"]["index"])] = r
    return out


def save_records(path, records) -> None:
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    with p.open("w", encoding="utf-8") as fh:
        for r in records:
            fh.write(json.dumps(r, separators=(",", ":")) + "\n")


def run_space(n_cases: int = DEFAULT_CASES, seed: int = REPORT_SEED, *, snrs=SNR_LEVELS_DB, windows: int = 2,
              tuning: bool = False, detector_config=None, keep_features: bool = False, workers: int | None = None,
              scheduler: str | None = None, batch_size: int | None = None, progress: bool = False,
              cache=None) -> list[dict]:
    """Run the space on the task engine (:func:`rotor_hht.engine.run_batches`); one record per case in
    case order. ``tuning``: features only (:func:`case_features`). ``cache``: a JSON-lines file; cases
    already in it (same seed) are not run again and new ones are appended as they finish."""
    from rotor_hht.engine import run_batches
    cases = make_space_cases(n_cases, seed)
    done = {}
    if cache is not None:
        done = {i: r for i, r in load_records(cache).items()
                if r["case"]["seed"] == seed and i < n_cases and ("features" in r["windows"][0]) == bool(
                    tuning or keep_features)}
    snrs = tuple(float(s) for s in snrs)
    for s in snrs:                                   # before the cache is touched or a worker starts
        if not math.isfinite(s):
            raise ValueError(f"snr_db = {s!r} is invalid: allowed a finite SNR in dB")
    want = sorted((s, w) for s in snrs for w in range(windows))      # a record of other levels or windows is redone
    done = {i: r for i, r in done.items() if sorted((float(w["snr_db"]), w["window"]) for w in r["windows"]) == want}
    todo = [c for c in cases if c.index not in done]
    if tuning:
        fn, items = _batch_features, [(c, snrs, windows) for c in todo]
    else:
        fn, items = _batch_evaluate, [(c, snrs, windows, detector_config, keep_features) for c in todo]
    fh = None
    if cache is not None:
        Path(cache).parent.mkdir(parents=True, exist_ok=True)
        if not done:
            Path(cache).write_text("", encoding="utf-8")
        fh = open(cache, "a", encoding="utf-8")

    def on_batch(first, res):
        for r in res:
            done[int(r["case"]["index"])] = r
            if fh is not None:
                fh.write(json.dumps(r, separators=(",", ":")) + "\n")
        if fh is not None:
            fh.flush()
    try:
        if items:
            run_batches(fn, items, workers=workers, scheduler=scheduler, batch_size=batch_size, progress=progress,
                        desc="evaluate" if not tuning else "features", on_batch=on_batch)
    finally:
        if fh is not None:
            fh.close()
    return [done[c.index] for c in cases]


# --------------------------------------------------------------------------- scores

def _rows(records: list, mode: str, snr: float):
    for r in records:
        for w in r["windows"]:
            if float(w["snr_db"]) == float(snr) and mode in w:
                yield r, w, w[mode]


#: the groups of the per-confounder report ("none": a case without any)
CONFOUNDER_GROUPS = ("none", "flexible supports", "anisotropic supports", "misalignment", "bow", "probe mounting")


def _labels(case: dict) -> list[str]:
    from .space_confounders import Confounders
    c = dict(case.get("confounders") or {})
    if "probe_angles_deg" in c:
        c["probe_angles_deg"] = tuple(c["probe_angles_deg"])
    return Confounders(**c).labels if c else []


def _by_confounder(records: list, snr: float) -> dict:
    """Per confounder group and mode (default path, lateral only): windows, balanced accuracy, the share of the
    healthy windows called a fault (crack, rub or crack_rub) and the share called unknown."""
    out = {}
    for mode in ("full", "lateral"):
        per = {}
        for g in CONFOUNDER_GROUPS:
            truth, pred = [], []
            for r, w, d in _rows(records, mode, snr):
                lab = _labels(r["case"])
                if (g == "none" and not lab) or g in lab:
                    truth.append(r["truth"][w["window"]])
                    pred.append(d["decision"])
            if not truth:
                continue
            cm = confusion_matrix(truth, pred)
            h = [p for t, p in zip(truth, pred) if t == "healthy"]
            per[g] = {"n_windows": len(truth), "balanced_accuracy": balanced_accuracy(cm), "confusion": cm.tolist(),
                      "healthy_windows": len(h),
                      "healthy_called_fault": (sum(p in ("crack", "rub", "crack_rub") for p in h) / len(h)) if h else None,
                      "healthy_called_unknown": (sum(p == "unknown" for p in h) / len(h)) if h else None}
        out[mode] = per
    return out


def summarize(records: list) -> dict:
    """Per noise level and mode: confusion matrix, balanced accuracy, recall, decisions missing (with
    their reasons), ROC and AUC of each fault score; the torsional-frequency estimate against the
    modal value on windows with contact."""
    snrs = sorted({float(w["snr_db"]) for r in records for w in r["windows"]}, reverse=True)
    out = {"n_cases": len(records), "seeds": sorted({r["case"]["seed"] for r in records}),
           "n_windows_per_level": None, "classes": list(CLASSES), "columns": list(COLUMNS), "levels": {}}
    for snr in snrs:
        lv = {}
        for mode in MODES:
            truth, pred, reasons, unknown = [], [], {}, {}
            sc = {"crack": ([], []), "rub": ([], [])}
            for r, w, d in _rows(records, mode, snr):
                t = r["truth"][w["window"]]
                truth.append(t)
                pred.append(d["decision"])
                if d["decision"] is None:
                    key = (d.get("reason") or "?").split(" (")[0]
                    reasons[key] = reasons.get(key, 0) + 1
                else:
                    if d["decision"] == "unknown":
                        key = (d.get("reason") or "?").split(":")[0].split(" (")[0]
                        key = "rub score without contact evidence" if "without contact evidence" in key else key
                        unknown[key] = unknown.get(key, 0) + 1
                    for fault in ("crack", "rub"):
                        sc[fault][0].append(fault in t)
                        sc[fault][1].append(d["scores"][fault])
            if not truth:
                continue
            cm = confusion_matrix(truth, pred)
            roc = {}
            for fault, (lab, s) in sc.items():
                if lab and any(lab) and not all(lab):
                    fpr, tpr, _ = roc_curve(lab, s)
                    roc[fault] = {"auc": auc(fpr, tpr), "fpr": fpr.tolist(), "tpr": tpr.tolist()}
            lv[mode] = {"n_windows": len(truth), "confusion": cm.tolist(), "balanced_accuracy": balanced_accuracy(cm),
                        "accuracy": float(np.trace(cm[:, :4]) / max(1, cm.sum())), "recall": recall(cm),
                        "no_decision": int(cm[:, COLUMNS.index("none")].sum()), "no_decision_reasons": reasons,
                        "unknown": int(cm[:, COLUMNS.index("unknown")].sum()), "unknown_reasons": unknown,
                        "roc": roc}
            out["n_windows_per_level"] = len(truth)
        lv["confounders"] = _by_confounder(records, snr)
        errs = []
        for r, w, d in _rows(records, "full", snr):
            if "rub" in r["truth"][w["window"]] and d.get("torsional_hz"):
                errs.append(abs(d["torsional_hz"] / r["torsional_hz"] - 1.0))
        if errs:
            e = np.array(errs)
            lv["torsional_estimate"] = {"windows": int(e.size), "median_rel_error": float(np.median(e)),
                                        "p90_rel_error": float(np.percentile(e, 90)),
                                        "within_5pct": float(np.mean(e <= 0.05))}
        out["levels"][f"{snr:g}"] = lv
    return out


def format_report(rep: dict, *, title: str = "") -> str:
    """The confusion matrices and scores as text."""
    w = 11
    lines = [title or f"evaluation: {rep['n_cases']} cases (seed {', '.join(map(str, rep['seeds']))}), "
                      f"{rep['n_windows_per_level']} windows per noise level"]
    for snr, lv in rep["levels"].items():
        for mode in MODES:
            if mode not in lv:
                continue
            m = lv[mode]
            head = {"full": "default path (all channels)", "lateral": "lateral only (torsional channel absent)",
                    "one_probe_torsional": "one lateral probe (y) and torsion",
                    "one_probe": "one lateral probe (y) only"}[mode]
            lines.append(f"\n{snr} dB SNR, {head}: balanced accuracy {100 * m['balanced_accuracy']:.1f} %, "
                         f"AUC crack {m['roc'].get('crack', {}).get('auc', float('nan')):.4f}, "
                         f"rub {m['roc'].get('rub', {}).get('auc', float('nan')):.4f}")
            lines.append(" " * w + "".join(f"{c:>{w}}" for c in COLUMNS) + f"{'recall':>{w}}")
            for i, c in enumerate(CLASSES):
                r = m["recall"][c]
                lines.append(f"{c:<{w}}" + "".join(f"{int(v):>{w}}" for v in m["confusion"][i])
                             + f"{('-' if r is None else f'{100 * r:.1f}%'):>{w}}")
            if m["no_decision"]:
                lines.append("  no decision: " + ", ".join(f"{k} {v}" for k, v in m["no_decision_reasons"].items()))
            if m.get("unknown"):
                lines.append("  unknown: " + ", ".join(f"{k} {v}" for k, v in m["unknown_reasons"].items()))
        for mode, per in (lv.get("confounders") or {}).items():
            lines.append(f"  by confounder ({'default path' if mode == 'full' else 'lateral only'}, {snr} dB):")
            for g, m in per.items():
                hf = m["healthy_called_fault"]
                hu = m["healthy_called_unknown"]
                lines.append(f"    {g:<22} {m['n_windows']:>5} windows, balanced accuracy "
                             f"{100 * m['balanced_accuracy']:.1f} %" + (
                                 f"; healthy called a fault {100 * hf:.1f} %, unknown {100 * hu:.1f} % "
                                 f"(of {m['healthy_windows']})" if hf is not None else ""))
        te = lv.get("torsional_estimate")
        if te:
            lines.append(f"  torsional natural frequency estimated in {te['windows']} windows with contact: median "
                         f"error {100 * te['median_rel_error']:.2f} %, 90 % within {100 * te['p90_rel_error']:.1f} %")
    return "\n".join(lines)


def design_cases(*, snrs=(None,) + SNR_LEVELS_DB, warmup: float | None = None, detector_config=None) -> dict:
    """The paper's four cases (not in the space, not used for tuning): the decision of each of their first
    three windows (reduced model, after the preset's warm-up unless ``warmup`` revolutions are given),
    noise-free and at each noise level, on the default path (``clean``, ``40`` ...) and without the
    torsional channel (``lateral clean``, ``lateral 40`` ...)."""
    from hht_monitor_node.pipeline import MonitorPipeline, run_arrays
    from rotor_sim_node.model.config import preset
    from rotor_sim_node.model.simulate import run

    from .space_cases import noisy_channels
    out = {}
    for case in CLASSES:
        changes = {"integration.model": "reduced"}
        if warmup is not None:
            changes["integration.warmup_revolutions"] = float(warmup)
        cfg = preset("paper", case).replace(**changes)
        res = run(cfg, revolutions=12, model="reduced")
        base = {k: getattr(res, k) for k in _CHANNELS}
        per = {}
        for lateral in (False, True):
            for snr in snrs:
                arrays = dict(base)
                if snr is not None:
                    rng = np.random.default_rng([2009, CLASSES.index(case), int(round(10 * snr))])
                    arrays.update(noisy_channels(base, snr, rng))
                if lateral:
                    arrays.pop("torsional_rad")
                results, pipe = run_arrays(arrays, res.sample_rate_hz,
                                           pipeline=MonitorPipeline(detector_config))
                key = ("lateral " if lateral else "") + ("clean" if snr is None else f"{snr:g}")
                per[key] = [r.window_decision for r in results]
        out[case] = per
    return out
