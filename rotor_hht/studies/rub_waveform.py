"""Waveform measures of a steady rotor response sampled once per shaft degree (rub-regime study).

For a response with 360 samples per revolution (``simulate.Result``):

* Poincare samples: the state once per revolution, at shaft angle 0 (sample 0,
  360, 720, ...), of the vertical disc displacement y (also z and the twist).
* Period: the period test of :mod:`rotor_sim_node.model.periodicity` (``detect_period``)
  applied to the whole waveform, one revolution a row and each of the 360 shaft
  angles a channel, all with the scale rms(y - mean y): the smallest p <= ``max_period``
  revolutions with max_t |y(t + p T) - y(t)| <= tol * rms(y - mean y) (and clearly
  better than every shorter lag); 0 when none repeats (quasi-periodic, chaotic, or a
  transient still decaying).
* Order spectrum: the amplitude of order k (k X, k in multiples of 1/n_rev) from
  the FFT of y - mean over the n_rev recorded revolutions (rectangular window: a
  p-periodic signal with p dividing n_rev has its lines exactly on bins).
  ``half_x_ratio`` = |Y(1/2 X)| / |Y(1 X)|; ``half_order_ratio`` = the largest
  half order (1/2, 3/2, 5/2 ... X) over the 1X line.
* Contact: the fraction of samples in contact and, per revolution, the contact
  spans (first, last degree of each run of contact samples).

Pure numpy; used by ``rub_regime`` and independent of any simulator state.
"""
from __future__ import annotations

import math

import numpy as np

from rotor_sim_node.model.periodicity import detect_period, period_residuals

__all__ = ["DEG_PER_REV", "revolutions", "poincare", "mismatch", "period", "order_amplitudes",
           "half_x_ratio", "half_order_ratio", "contact_spans", "summary", "contact_arcs", "contact_envelope"]

DEG_PER_REV = 360


def revolutions(x: np.ndarray) -> np.ndarray:
    """(n_rev, 360) view of a signal of whole revolutions."""
    x = np.asarray(x, dtype=float)
    if x.ndim != 1 or len(x) % DEG_PER_REV or len(x) == 0:
        raise ValueError(f"signal of {x.shape} samples: need a 1-D signal of whole revolutions (k x 360)")
    return x.reshape(-1, DEG_PER_REV)


def poincare(x: np.ndarray) -> np.ndarray:
    """The sample at shaft angle 0 of every revolution."""
    return revolutions(x)[:, 0].copy()


def _rms_dynamic(x: np.ndarray) -> float:
    x = np.asarray(x, dtype=float)
    return float(np.sqrt(np.mean((x - x.mean()) ** 2)))


def mismatch(x: np.ndarray, p: int) -> float:
    """max_t |x(t + p rev) - x(t)| / rms(x - mean x) over the record (inf if the record is under 2p revolutions)."""
    return float(period_residuals(revolutions(x), p, _rms_dynamic(x))[p - 1])


def period(x: np.ndarray, tol: float = 1e-3, max_period: int = 8) -> int:
    """Smallest p <= max_period (revolutions) that the waveform repeats after (periodicity.detect_period); 0 if none."""
    return detect_period(revolutions(x), max_period, tol, _rms_dynamic(x))[0]


def order_amplitudes(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(orders, amplitudes): single-sided amplitude spectrum of x - mean against the order (X)."""
    r = revolutions(x)
    n_rev = len(r)
    x = np.asarray(x, dtype=float)
    spec = np.abs(np.fft.rfft(x - x.mean())) * 2.0 / len(x)
    return np.arange(len(spec)) / n_rev, spec


def _line(orders, amp, k: float) -> float:
    i = round(k * (len(orders) - 1) / orders[-1]) if orders[-1] > 0 else 0
    if abs(orders[i] - k) > 1e-9:
        raise ValueError(f"order {k} is not on a bin: record whole multiples of 2 revolutions")
    return float(amp[i])


def half_x_ratio(x: np.ndarray) -> float:
    """|X(1/2 X)| / |X(1 X)| of the vertical response (needs an even number of revolutions)."""
    o, a = order_amplitudes(x)
    one = _line(o, a, 1.0)
    return _line(o, a, 0.5) / one if one > 0 else math.inf


def half_order_ratio(x: np.ndarray, up_to: float = 10.0) -> float:
    """max over k = 1/2, 3/2, ..., < up_to of |X(k)| / |X(1 X)|."""
    o, a = order_amplitudes(x)
    one = _line(o, a, 1.0)
    best = max(_line(o, a, k + 0.5) for k in range(int(up_to)))
    return best / one if one > 0 else math.inf


def contact_spans(contact: np.ndarray) -> list[list[tuple[int, int]]]:
    """Per revolution, the (first, last) degree of every run of contact samples."""
    out = []
    for rev in revolutions(np.asarray(contact, dtype=float)) > 0.5:
        idx = np.flatnonzero(rev)
        spans = []
        if len(idx):
            breaks = np.flatnonzero(np.diff(idx) > 1)
            starts = np.concatenate([[idx[0]], idx[breaks + 1]])
            ends = np.concatenate([idx[breaks], [idx[-1]]])
            spans = [(int(a), int(b)) for a, b in zip(starts, ends)]
        out.append(spans)
    return out


def summary(res, tol: float = 1e-3, max_period: int = 8) -> dict:
    """Everything the rub-regime maps record for one steady run (``simulate.Result``)."""
    y = res.lateral_y_m
    p = period(y, tol, max_period)
    spans = contact_spans(res.contact)
    o, a = order_amplitudes(y)
    return {
        "period": p,
        "mismatch": [mismatch(y, k) for k in range(1, max_period + 1)],
        "poincare_y_m": poincare(y).tolist(),
        "poincare_z_m": poincare(res.lateral_z_m).tolist(),
        "poincare_torsion_rad": poincare(res.torsional_rad).tolist(),
        "y_mean_m": float(np.mean(y)),
        "y_rms_dynamic_m": _rms_dynamic(y),
        "half_x_ratio": half_x_ratio(y),
        "half_order_ratio": half_order_ratio(y),
        "one_x_m": _line(o, a, 1.0),
        "torsion_half_order_ratio": half_order_ratio(res.torsional_rad),
        "contact_fraction": float(np.mean(res.contact)),
        "revolutions_in_contact": int(sum(1 for s in spans if s)),
        "spans_deg": spans[-max(2, p):] if p else spans[-2:],
        "peak_normal_force_n": float(np.max(res.normal_force_n)),
    }


def contact_arcs(contact) -> dict:
    """Per revolution, the contact spans on the circle (a span running through 0 deg counts once):
    their number (min, max over the revolutions), the longest span's length in degrees (min, max;
    360 = permanent contact) and the (first, last) degree of the last revolution's longest span."""
    counts, longest, last = [], [], None
    for spans in contact_spans(contact):
        s = list(spans)
        if len(s) > 1 and s[0][0] == 0 and s[-1][1] == 359:
            s = [(s[-1][0], s[0][1])] + s[1:-1]
        lengths = [(b - a) % 360 + 1 for a, b in s]
        counts.append(len(s))
        longest.append(max(lengths, default=0))
        last = list(s[int(np.argmax(lengths))]) if s else None
    return {"spans_per_rev": [min(counts), max(counts)], "longest_arc_deg": [min(longest), max(longest)],
            "arc_last_deg": last}


def contact_envelope(spans) -> list[int] | None:
    """[first, last] degree of one revolution's contact (its spans as (first, last) pairs): from the end
    of the longest contact-free gap on the circle to its start; None without contact."""
    s = sorted(tuple(x) for x in spans)
    if not s:
        return None
    gap, i = max(((s[(i + 1) % len(s)][0] - s[i][1] - 1) % 360, i) for i in range(len(s)))
    return [0, 359] if gap == 0 else [s[(i + 1) % len(s)][0], s[i][1]]
