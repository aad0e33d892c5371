"""What the monitor pipeline gives out: one :class:`WindowResult` per analysed window, :class:`PipelineEvent` for
whatever went wrong in the input (gaps, duplicates, discarded windows ...).

The records of :mod:`.pipeline`, kept apart from the window cutting so that the consumers (node, offline
replay, recordings, messages) need only the records. ``as_dict`` is their JSON form.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from msgs_util.probes import ProbeGeometry

__all__ = ["PipelineEvent", "WindowResult"]


@dataclass(frozen=True)
class PipelineEvent:
    """One anomaly: kind, the first sample index it concerns, a count of samples, a detail text,
    and the window index it discarded (``window_discarded``) or concerns (else None)."""

    kind: str
    first_index: int | None
    count: int
    detail: str = ""
    window: int | None = None

    def as_dict(self) -> dict:
        return {"kind": self.kind, "first_index": self.first_index, "count": self.count,
                "detail": self.detail, "window": self.window}


@dataclass
class WindowResult:
    """HHT + detector outcome of one complete, clean window."""

    index: int                    # window index: floor(angle / (360 x revolutions))
    first_index: int              # sample index of the first and last sample
    last_index: int
    t0: float                     # time of the first sample, s
    fs: float                     # sample rate, Hz
    f_rot: float                  # shaft speed from the keyphasor, Hz
    decision: str                 # healthy / crack / rub / crack_rub (after hysteresis)
    level: str                    # OK / WARN / ERROR
    window_decision: str          # this window alone
    scores: dict
    evidence: dict
    features: dict
    hhs: np.ndarray               # Hilbert-Huang energy of lateral_y [time bin, freq bin], m^2 summed per bin
    hhs_freq_edges_hz: np.ndarray
    hhs_time_s: np.ndarray        # bin centres, s from the window start
    processing_s: float
    events: list = field(default_factory=list)   # PipelineEvents since the previous result
    orders: dict = field(default_factory=dict)   # tracked orders: {channel: {"1X": {amplitude, phase_deg}, ...}}
    zones: dict = field(default_factory=dict)    # shaft-vibration zone of the window (zones.assess)
    mode: str = "full"            # channels that decided (detector.MODES)
    note: str = ""                # e.g. "torsional channel absent: lateral rules only"
    probes: dict = field(default_factory=lambda: ProbeGeometry().as_dict())   # the probe geometry used
    reason: str = ""              # why unknown, or why a rub score was not taken (detector.Decision.reason)
    contact: tuple = ()           # the contact evidence found (detector.contact_evidence)
    novelty: dict | None = None   # novelty distance, limit, nearest class (novelty.NoveltyModel.assess)
    baseline: dict | None = None  # change from the machine's baseline (baseline.Baseline.update)

    @property
    def n(self) -> int:
        return self.last_index - self.first_index + 1

    def as_dict(self, with_hhs: bool = False) -> dict:
        d = {"index": self.index, "first_index": self.first_index, "last_index": self.last_index,
             "t0": self.t0, "fs": self.fs, "f_rot": self.f_rot, "decision": self.decision, "level": self.level,
             "window_decision": self.window_decision, "mode": self.mode, "note": self.note,
             "scores": {k: round(v, 4) for k, v in self.scores.items()},
             "fired": [f"{f}:{e['feature']}" for f in self.evidence for e in self.evidence[f] if e["fired"]],
             "evidence": self.evidence, "features": self.features, "processing_s": self.processing_s,
             "hhs_shape": list(self.hhs.shape), "events": [e.as_dict() for e in self.events],
             "orders": self.orders, "zones": self.zones, "probes": self.probes, "reason": self.reason,
             "contact": list(self.contact), "novelty": self.novelty, "baseline": self.baseline}
        if with_hhs:
            d["hhs"] = self.hhs.tolist()
            d["hhs_freq_edges_hz"] = self.hhs_freq_edges_hz.tolist()
            d["hhs_time_s"] = self.hhs_time_s.tolist()
        return d
