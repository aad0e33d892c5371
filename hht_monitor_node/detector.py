"""Fault decision per window: healthy, crack, rub or crack_rub, with scores, evidence and hysteresis.

    d = classify_window(features)                 # pure: one window -> Decision
    det = Detector(); d = det.update(features)    # with hysteresis across windows

Each rule maps one feature (see :mod:`.features`) to an evidence value in [0, 1]
with a log-logistic ramp around its threshold ``T``::

    s(v) = 1 / (1 + (T / v)^k),   k = ln 9 / ln W    (s(T) = 0.5, s(T W) = 0.9, s(T / W) = 0.1, s(0) = 0)

A fault's score is a weighted sum of its rules' evidence (weights sum to 1), so a
score of 0.5 means "the features sit at their thresholds"::

    rub   = 0.8 min(max(s_tn_share, s_tn_lateral), s_tn_mod_depth) + 0.2 s_burst_energy
    crack = 0.7 s_2x_whirl + 0.15 s_3x_whirl + 0.15 s_if1x_fluct

For rub the torsional natural frequency must be strongly present (it dominates the
torsional response, or it is large beside the lateral 1X orbit: ``max``) *and*
amplitude-modulated (``min``; a steady tone there, e.g. a crack harmonic sitting on
the resonance, is not a rub). The lateral bursts can
tip a borderline case but not make a rub on their own (0.2 < 0.5); likewise the
3X whirl and the 1X IF fluctuation support a crack found by the 2X whirl.

The lateral parts (the crack score, ``tn_lateral`` and the burst term) need a rotor
response to measure against: if less than ``min_1x_share`` (1 %) of the lateral
variance is at 1X (noise alone gives about 2 / N), they are set to 0.

A fault is present in one window when its score >= ``decide`` (0.5).
:class:`Detector` adds hysteresis: a fault becomes active when its score exceeds
``enter`` (0.6) and inactive when it falls below ``leave`` (0.4); in between it
keeps its state. The first window after a reset uses ``decide``.

Levels (for ``diagnostic_msgs/DiagnosticStatus``): ``OK`` healthy, ``WARN`` one
fault (crack or rub), ``ERROR`` both (crack_rub).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

from .features import FeatureConfig

__all__ = ["CLASSES", "LEVELS", "LEVEL_CODES", "Rule", "DetectorConfig", "Decision", "Detector",
           "classify_window", "evidence", "level_of", "decision_of"]

CLASSES = ("healthy", "crack", "rub", "crack_rub")
#: decision -> diagnostic level
LEVELS = {"healthy": "OK", "crack": "WARN", "rub": "WARN", "crack_rub": "ERROR"}
#: level -> diagnostic_msgs/DiagnosticStatus byte
LEVEL_CODES = {"OK": 0, "WARN": 1, "ERROR": 2}
FAULTS = ("crack", "rub")


def _fail(name: str, value, allowed: str):
    raise ValueError(f"{name} = {value!r} is invalid: allowed {allowed}")


def _finite(name: str, v, lo: float = -math.inf, hi: float = math.inf, lo_open: bool = False) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        _fail(name, v, "a finite number")
    if v < lo or v > hi or (lo_open and v == lo):
        _fail(name, v, f"a number in {'(' if lo_open else '['}{lo}, {hi}]")
    return float(v)


def evidence(value: float, threshold: float, width: float) -> float:
    """Log-logistic evidence in [0, 1]: 0.5 at ``threshold``, 0.9 at ``threshold * width``, 0 at 0."""
    if not (isinstance(value, (int, float)) and math.isfinite(value)) or value <= 0.0:
        return 0.0
    k = math.log(9.0) / math.log(width)
    x = k * (math.log(threshold) - math.log(value))
    if x > 700:
        return 0.0
    if x < -700:
        return 1.0
    return 1.0 / (1.0 + math.exp(x))


@dataclass(frozen=True)
class Rule:
    """One feature of one fault: ``feature`` >= ``threshold`` fires; ``width`` sets the ramp."""

    feature: str
    threshold: float
    width: float = 2.0

    def __post_init__(self):
        if not isinstance(self.feature, str) or not self.feature:
            _fail("Rule.feature", self.feature, "a feature name")
        _finite(f"Rule({self.feature}).threshold", self.threshold, 0.0, lo_open=True)
        _finite(f"Rule({self.feature}).width", self.width, 1.0, lo_open=True)

    def evaluate(self, features: dict) -> dict:
        v = features.get(self.feature, 0.0)
        v = float(v) if isinstance(v, (int, float)) and math.isfinite(v) else 0.0
        s = evidence(v, self.threshold, self.width)
        return {"feature": self.feature, "value": v, "threshold": self.threshold,
                "ratio": v / self.threshold, "evidence": s, "fired": v >= self.threshold}


@dataclass(frozen=True)
class DetectorConfig:
    """Thresholds of the decision (defaults: tuned on the sweep of seed 1, docs/detector.md).

    Rub: torsional natural-frequency energy share and its modulation depth
    (combined by min, weight ``rub_torsion_weight``), lateral burst energy (the rest).
    Crack: 2X whirl minor axis (``crack_whirl2_weight``), 3X whirl and 1X IF
    fluctuation (the rest, equally).
    """

    rub_tn_share: Rule = Rule("tors_tn_share", 0.08, 2.0)
    rub_tn_lateral: Rule = Rule("tors_tn_lateral", 0.002, 2.0)
    rub_tn_mod_depth: Rule = Rule("tors_tn_mod_depth", 0.15, 1.6)
    rub_burst_energy: Rule = Rule("burst_energy", 0.005, 3.0)
    rub_torsion_weight: float = 0.8
    crack_2x_whirl: Rule = Rule("lat_2x_whirl", 0.07, 2.0)
    crack_3x_whirl: Rule = Rule("lat_3x_whirl", 0.03, 2.0)
    crack_if1x_fluct: Rule = Rule("if1x_fluct", 0.1, 2.0)
    crack_whirl2_weight: float = 0.7
    #: below this share of the lateral variance at 1X there is no rotor response to measure orders
    #: against (noise alone gives ~2/N): the crack score and the burst term are then 0
    min_1x_share: float = 0.01
    #: one window: fault present when score >= decide
    decide: float = 0.5
    #: hysteresis: become active above enter, inactive below leave
    enter: float = 0.6
    leave: float = 0.4
    features: FeatureConfig = field(default_factory=FeatureConfig)

    def __post_init__(self):
        for name in ("rub_tn_share", "rub_tn_lateral", "rub_tn_mod_depth", "rub_burst_energy", "crack_2x_whirl",
                     "crack_3x_whirl", "crack_if1x_fluct"):
            if not isinstance(getattr(self, name), Rule):
                _fail(f"DetectorConfig.{name}", getattr(self, name), "a Rule")
        _finite("DetectorConfig.rub_torsion_weight", self.rub_torsion_weight, 0.0, 1.0)
        _finite("DetectorConfig.crack_whirl2_weight", self.crack_whirl2_weight, 0.0, 1.0)
        _finite("DetectorConfig.min_1x_share", self.min_1x_share, 0.0, 1.0)
        _finite("DetectorConfig.decide", self.decide, 0.0, 1.0, lo_open=True)
        _finite("DetectorConfig.enter", self.enter, 0.0, 1.0)
        _finite("DetectorConfig.leave", self.leave, 0.0, 1.0)
        if not self.leave <= self.decide <= self.enter:
            _fail("DetectorConfig.enter/decide/leave", (self.enter, self.decide, self.leave),
                  "leave <= decide <= enter")
        if not isinstance(self.features, FeatureConfig):
            _fail("DetectorConfig.features", self.features, "a FeatureConfig")

    def as_dict(self) -> dict:
        d = asdict(self)
        d["features"] = self.features.as_dict()
        return d


@dataclass(frozen=True)
class Decision:
    """The outcome of one window."""

    decision: str                  # one of CLASSES (after hysteresis, for Detector.update)
    level: str                     # OK / WARN / ERROR
    scores: dict                   # {"crack": 0..1, "rub": 0..1}
    evidence: dict                 # {"crack": [rule dicts], "rub": [rule dicts]}
    window_decision: str = ""      # the decision of this window alone (no hysteresis)

    @property
    def level_code(self) -> int:
        return LEVEL_CODES[self.level]

    @property
    def fired(self) -> list[str]:
        """'fault:feature' of every rule that fired."""
        return [f"{f}:{e['feature']}" for f in FAULTS for e in self.evidence[f] if e["fired"]]

    def as_dict(self) -> dict:
        return {"decision": self.decision, "level": self.level, "window_decision": self.window_decision,
                "scores": {k: round(v, 4) for k, v in self.scores.items()},
                "evidence": {f: [{k: (round(v, 6) if isinstance(v, float) else v) for k, v in e.items()}
                                 for e in self.evidence[f]] for f in FAULTS},
                "fired": self.fired}


def decision_of(crack: bool, rub: bool) -> str:
    return "crack_rub" if crack and rub else "crack" if crack else "rub" if rub else "healthy"


def level_of(decision: str) -> str:
    """OK (healthy), WARN (one fault), ERROR (both)."""
    if decision not in LEVELS:
        _fail("decision", decision, "one of " + ", ".join(CLASSES))
    return LEVELS[decision]


def _scores(features: dict, cfg: DetectorConfig) -> tuple[dict, dict]:
    if not isinstance(features, dict):
        _fail("features", type(features).__name__, "a dict of features (features.window_features)")
    rt = cfg.rub_tn_share.evaluate(features)
    rl = cfg.rub_tn_lateral.evaluate(features)
    rm = cfg.rub_tn_mod_depth.evaluate(features)
    rb = cfg.rub_burst_energy.evaluate(features)
    share = features.get("lat_1x_share", 1.0)
    gate = 1.0 if isinstance(share, (int, float)) and math.isfinite(share) and share >= cfg.min_1x_share else 0.0
    wt = cfg.rub_torsion_weight
    rub = wt * min(max(rt["evidence"], rl["evidence"] * gate), rm["evidence"]) + (1.0 - wt) * rb["evidence"] * gate
    for e, w, how in ((rt, wt, "max(tn_share, tn_lateral)"), (rl, wt, "max(tn_share, tn_lateral)"),
                      (rm, wt, "min(presence, modulation)"), (rb, 1.0 - wt, "sum")):
        e["weight"] = w
        e["combine"] = how
    c2 = cfg.crack_2x_whirl.evaluate(features)
    c3 = cfg.crack_3x_whirl.evaluate(features)
    ci = cfg.crack_if1x_fluct.evaluate(features)
    w2 = cfg.crack_whirl2_weight
    wo = 0.5 * (1.0 - w2)
    crack = (w2 * c2["evidence"] + wo * (c3["evidence"] + ci["evidence"])) * gate
    for e, w in ((c2, w2), (c3, wo), (ci, wo)):
        e["weight"] = w
        e["combine"] = "sum"
    if not gate:
        for e in (c2, c3, ci, rl, rb):
            e["fired"] = False
            e["combine"] = f"gated: lat_1x_share < {cfg.min_1x_share} (no 1X response)"
    return ({"crack": min(1.0, max(0.0, crack)), "rub": min(1.0, max(0.0, rub))},
            {"crack": [c2, c3, ci], "rub": [rt, rl, rm, rb]})


def classify_window(features: dict, config: DetectorConfig | None = None) -> Decision:
    """The decision of one window on its own (pure function of the features)."""
    cfg = config or DetectorConfig()
    if not isinstance(cfg, DetectorConfig):
        _fail("config", cfg, "a DetectorConfig")
    scores, ev = _scores(features, cfg)
    d = decision_of(scores["crack"] >= cfg.decide, scores["rub"] >= cfg.decide)
    return Decision(decision=d, level=LEVELS[d], scores=scores, evidence=ev, window_decision=d)


class Detector:
    """Per-fault hysteresis over consecutive windows.

    >>> det = Detector()
    >>> d = det.update(features)      # Decision; d.window_decision is the window alone
    >>> det.reset()                   # e.g. after a gap in the data
    """

    def __init__(self, config: DetectorConfig | None = None):
        cfg = config or DetectorConfig()
        if not isinstance(cfg, DetectorConfig):
            _fail("config", cfg, "a DetectorConfig")
        self.config = cfg
        self.active: dict = {f: None for f in FAULTS}
        self.n_windows = 0

    def reset(self) -> None:
        self.active = {f: None for f in FAULTS}

    def step(self, scores: dict) -> str:
        """Advance the hysteresis with the fault scores of one window; return the decision."""
        c = self.config
        for f in FAULTS:
            s = scores[f]
            a = self.active[f]
            if a is None:
                self.active[f] = s >= c.decide
            elif a and s < c.leave:
                self.active[f] = False
            elif not a and s > c.enter:
                self.active[f] = True
        self.n_windows += 1
        return decision_of(bool(self.active["crack"]), bool(self.active["rub"]))

    def update(self, features: dict) -> Decision:
        w = classify_window(features, self.config)
        d = self.step(w.scores)
        return Decision(decision=d, level=LEVELS[d], scores=w.scores, evidence=w.evidence,
                        window_decision=w.window_decision)
