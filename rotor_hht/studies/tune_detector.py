"""Fit the detector's score models on the tuning seed of the case space; write hht_monitor_node/score_model.json.

    records = run_space(1000, seed=TUNE_SEED, tuning=True)      # features of every window (no decision)
    models, info = fit_models(records)                         # {mode: {fault: ScoreModel}}, training scores
    write_score_model(models, info, "hht_monitor_node/score_model.json")

For each mode (:data:`hht_monitor_node.detector.MODES`) and fault, a logistic regression
of the label (the fault present in the window: contact for rub, a crack for crack) on
``z_i = (log10 max(x_i, floor) - c_i) / s_i`` of that mode's candidate features
(:data:`CANDIDATES`), with ``c_i``, ``s_i`` the mean and standard deviation over the
tuning windows (and the range of ``z_i`` there, to which the detector clips), pooled over the three noise levels, by maximum likelihood with an L2
penalty ``lam |w|^2`` (scipy L-BFGS-B). Only the tuning seed is used; the paper's cases
are not.

The torsion modes are fitted on the windows the detector decides in them (a torsional
channel with signal above its noise floor, ``DetectorConfig.min_torsional_share``); the
lateral modes on all windows. The lateral-only and one-probe features come from the
same windows:
:func:`hht_monitor_node.features.drop_torsional` of the two-probe features, and the
features of the y probe alone (``features_1p`` in the tuning record).
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

__all__ = ["CANDIDATES", "FLOOR", "LAMBDA", "mode_features", "fit_logistic", "fit_models", "write_score_model"]

FLOOR = 1e-6
LAMBDA = 1e-3
_LATERAL = ("lat_1x_share", "lat_2x_1x", "lat_3x_1x", "lat_high_share", "lat_high_snr", "lat_comb_snr",
            "lat_subharmonic_share", "lat_subharmonic_snr", "burst_energy")
#: not lat_1x_backward: a backward 1X whirl is no sign of a crack or a rub by itself (anisotropic supports, a probe
#: mounted the other way), and a 1X-only orbit is healthy whichever way it whirls
_ORBIT = ("lat_2x_whirl", "lat_2x_major", "lat_3x_whirl", "lat_3x_major", "lat_2x_roundness", "lat_3x_roundness")
_TORSION = ("tors_1x_share", "tors_2x_share", "tors_3x_share", "tors_high_share", "tors_ring_share",
            "tors_comb_snr", "tors_subharmonic_share", "tors_subharmonic_snr", "tors_tn_share", "tn_agreement")
#: candidate features of each mode
CANDIDATES = {"full": _LATERAL + _ORBIT + _TORSION, "lateral": _LATERAL + _ORBIT,
              "one_probe_torsional": _LATERAL + _TORSION, "one_probe": _LATERAL}


def mode_features(window: dict, mode: str) -> dict | None:
    """The features a window has in ``mode``: None if not available, or if the detector would not decide
    it in that mode (a torsional channel with nothing above its noise floor goes to the lateral rules)."""
    from hht_monitor_node.detector import DetectorConfig, mode_of
    from hht_monitor_node.features import drop_torsional
    f = window.get("features") if mode in ("full", "lateral") else window.get("features_1p")
    if f is None:
        return None
    if mode in ("lateral", "one_probe"):
        return drop_torsional(f)
    f = {k: (math.nan if v is None else v) for k, v in f.items()}
    return f if mode_of(f, DetectorConfig.min_torsional_share)[0] == mode else None


def _value(v) -> float:
    return math.nan if v is None else float(v)


def fit_logistic(Z: np.ndarray, y: np.ndarray, lam: float = LAMBDA) -> tuple[np.ndarray, float]:
    """``(weights, bias)`` maximising the mean log-likelihood of ``y`` minus ``lam |w|^2``."""
    from scipy.optimize import minimize

    def loss(p):
        s = Z @ p[1:] + p[0]
        ls = np.logaddexp(0.0, -s) * y + np.logaddexp(0.0, s) * (1.0 - y)
        sig = 0.5 * (1.0 + np.tanh(0.5 * s))
        g = sig - y
        grad = np.r_[g.mean(), Z.T @ g / y.size + 2 * lam * p[1:]]
        return ls.mean() + lam * float(p[1:] @ p[1:]), grad
    res = minimize(loss, np.zeros(Z.shape[1] + 1), jac=True, method="L-BFGS-B")
    return res.x[1:], float(res.x[0])


def _table(records: list, mode: str, names) -> tuple[np.ndarray, list, list]:
    X, truth, snr = [], [], []
    for r in records:
        for w in r["windows"]:
            f = mode_features(w, mode)
            if f is None:
                continue
            row = [_value(f.get(k)) for k in names]
            if not all(math.isfinite(v) for v in row) or not (f.get("lat_1x_share") or 0) >= 0.01:
                continue
            X.append(row)
            truth.append(r["truth"][w["window"]])
            snr.append(float(w["snr_db"]))
    return np.array(X, dtype=float), truth, snr


def fit_models(records: list, *, candidates: dict | None = None, lam: float = LAMBDA) -> tuple[dict, dict]:
    """Score models of every mode and fault from tuning records; also the training scores."""
    from hht_monitor_node.detector import ScoreModel
    from hht_monitor_node.novelty import fit_novelty

    from .metrics import balanced_accuracy, confusion_matrix
    cands = dict(CANDIDATES if candidates is None else candidates)
    models, info = {}, {"lambda": lam, "floor": FLOOR, "modes": {}, "novelty": {}}
    for mode, names in cands.items():
        X, truth, snr = _table(records, mode, names)
        if X.shape[0] < 20:
            raise ValueError(f"tuning records hold {X.shape[0]} usable windows for mode {mode!r}: allowed >= 20")
        L = np.log10(np.maximum(X, FLOOR))
        c, s = L.mean(axis=0), L.std(axis=0)
        s = np.where(s > 1e-12, s, 1.0)
        Z = (L - c) / s
        per, pred = {}, {}
        for fault in ("crack", "rub"):
            y = np.array([fault in t for t in truth], dtype=float)
            w, b = fit_logistic(Z, y, lam)
            per[fault] = ScoreModel(features=tuple(names), center=tuple(c), scale=tuple(s), weights=tuple(w),
                                    bias=b, floor=FLOOR, z_min=tuple(Z.min(axis=0)), z_max=tuple(Z.max(axis=0)))
            pred[fault] = (Z @ w + b) >= 0.0
        models[mode] = per
        info["novelty"][mode] = fit_novelty(Z, truth, names, c, s, FLOOR)
        lab = ["crack_rub" if a and b else "crack" if a else "rub" if b else "healthy"
               for a, b in zip(pred["crack"], pred["rub"])]
        acc = {}
        for lv in sorted(set(snr), reverse=True):
            m = [i for i, v in enumerate(snr) if v == lv]
            acc[f"{lv:g}"] = balanced_accuracy(confusion_matrix([truth[i] for i in m], [lab[i] for i in m]))
        nov = info["novelty"][mode]
        share = float(np.mean([nov.assess(dict(zip(names, row)))["novel"] for row in X]))
        info["modes"][mode] = {"windows": int(X.shape[0]), "training_balanced_accuracy": acc,
                               "novelty_limit": round(nov.limit, 4), "training_novel_share": round(share, 5)}
    return models, info


def write_score_model(models: dict, info: dict, path) -> Path:
    """Write the models as the score-model file of the monitor (``hht_monitor_node/score_model.json``,
    read by :mod:`hht_monitor_node.score_model`)."""
    p = Path(path)
    if p.suffix.lower() != ".json":
        raise ValueError(f"--write = {str(path)!r} is invalid: allowed a .json file (the monitor's models: "
                         "hht_monitor_node/score_model.json)")
    data = {m: {f: {"features": list(sm.features), "center": [round(v, 10) for v in sm.center],
                    "scale": [round(v, 10) for v in sm.scale], "weights": [round(v, 10) for v in sm.weights],
                    "bias": round(sm.bias, 10), "floor": sm.floor, "z_min": [round(v, 6) for v in sm.z_min],
                    "z_max": [round(v, 6) for v in sm.z_max]} for f, sm in per.items()}
            for m, per in models.items()}
    info = dict(info)
    novelty = {m: n.as_dict() for m, n in info.pop("novelty", {}).items()}
    doc = {"about": "Score models of the fault detector (hht_monitor_node.detector.ScoreModel per mode and fault) "
                    "and novelty models (hht_monitor_node.novelty.NoveltyModel per mode): generated by `rotor-hht "
                    "tune-detector --write` (rotor_hht/studies/tune_detector.py); do not edit. Fitted on the tuning "
                    "seed of the evaluation space only; `tuning` records how.",
           "tuning": info, "models": data, "novelty": novelty}
    p.write_text(json.dumps(doc, indent=1, allow_nan=False, sort_keys=False) + "\n", encoding="utf-8")
    return p
