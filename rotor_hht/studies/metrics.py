"""Scores of a labelled evaluation: confusion matrix, balanced accuracy, recall, ROC and AUC.

    cm = confusion_matrix(truth, predicted)          # rows: truth (CLASSES), columns: CLASSES + unknown + none
    balanced_accuracy(cm)                            # mean recall over the classes present
    fpr, tpr, thr = roc_curve(labels, scores); auc(fpr, tpr)

A window without a decision (``predicted`` None) counts in the column ``none``, one the monitor
calls ``unknown`` in the column ``unknown``: either is wrong for every class, so it lowers the
recall of its true class (an honest "unknown" costs accuracy; it is reported apart).
"""
from __future__ import annotations

import numpy as np

__all__ = ["CLASSES", "COLUMNS", "confusion_matrix", "balanced_accuracy", "recall", "roc_curve", "auc",
           "wilson_interval"]

CLASSES = ("healthy", "crack", "rub", "crack_rub")
COLUMNS = CLASSES + ("unknown", "none")


def confusion_matrix(truth, predicted) -> np.ndarray:
    """Counts ``[truth, predicted]``: rows :data:`CLASSES`, columns :data:`COLUMNS` (None -> "none")."""
    m = np.zeros((len(CLASSES), len(COLUMNS)), dtype=np.int64)
    for t, p in zip(truth, predicted):
        m[CLASSES.index(t), COLUMNS.index("none" if p is None else p)] += 1
    return m


def recall(confusion: np.ndarray) -> dict:
    """Recall per class (None for a class absent from the truth)."""
    c = np.asarray(confusion)
    rows = c.sum(axis=1)
    return {k: (float(c[i, i] / rows[i]) if rows[i] else None) for i, k in enumerate(CLASSES)}


def balanced_accuracy(confusion: np.ndarray) -> float:
    """Mean recall over the classes present in the truth (nan if none is)."""
    r = [v for v in recall(confusion).values() if v is not None]
    return float(np.mean(r)) if r else float("nan")


def roc_curve(labels, scores) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(false positive rate, true positive rate, thresholds)`` of ``score >= threshold`` over every
    distinct score (highest first), from (0, 0) to (1, 1)."""
    y = np.asarray(labels, dtype=bool)
    s = np.asarray(scores, dtype=np.float64)
    if y.size != s.size or y.size == 0:
        raise ValueError(f"labels, scores = {y.size}, {s.size} values: allowed two non-empty arrays of one length")
    if not np.all(np.isfinite(s)):
        raise ValueError("scores contain NaN or inf: allowed finite scores")
    o = np.argsort(-s, kind="mergesort")
    s, y = s[o], y[o]
    last = np.r_[np.flatnonzero(np.diff(s)), s.size - 1]        # the last index of each distinct score
    tp = np.cumsum(y)[last]
    fp = np.cumsum(~y)[last]
    P, N = int(y.sum()), int((~y).sum())
    tpr = np.r_[0.0, tp / P] if P else np.r_[0.0, np.zeros(last.size)]
    fpr = np.r_[0.0, fp / N] if N else np.r_[0.0, np.zeros(last.size)]
    return fpr, tpr, np.r_[np.inf, s[last]]


def auc(fpr, tpr) -> float:
    """Area under the ROC curve (trapezoids)."""
    x, y = np.asarray(fpr, dtype=float), np.asarray(tpr, dtype=float)
    return float(np.sum(np.diff(x) * (y[1:] + y[:-1]) / 2.0))


def wilson_interval(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """95 % Wilson score interval of a proportion k / n."""
    if n <= 0:
        return (float("nan"), float("nan"))
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (float(c - h), float(c + h))
