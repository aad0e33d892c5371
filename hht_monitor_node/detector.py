"""Fault decision per window: healthy, crack, rub or crack_rub, with scores, evidence and hysteresis.

    d = classify_window(features)                 # pure: one window -> Decision (or InvalidWindow raised)
    det = Detector(); d = det.update(features)    # with hysteresis across windows

The channels a window has choose the **mode** (:data:`MODES`): ``full`` (two lateral
probes and torsion), ``lateral`` (two probes, no torsional channel: "torsional channel
absent: lateral rules only"), ``one_probe_torsional`` and ``one_probe``. A torsional
channel that is flat or shows nothing above its noise floor (less than
``min_torsional_share`` = 10 % of its variance in synchronous lines) is not used either,
and the note says so. Each mode has
one score model per fault (:class:`ScoreModel`), a logistic score over features of
that mode's channels::

    score = 1 / (1 + exp(-(b + sum_i w_i z_i))),   z_i = clip((log10 max(x_i, floor) - c_i) / s_i, lo_i, hi_i)

``c_i`` and ``s_i`` are the mean and standard deviation of ``log10 x_i`` over the tuning
windows, ``[lo_i, hi_i]`` the range ``z_i`` spanned there (a value beyond what the model
was fitted on, e.g. the noise-floor ratios of a noise-free simulation, counts as the
extreme it saw, never extrapolated), ``w_i`` and ``b`` maximise the likelihood of the tuning labels (L2-penalised;
``rotor-hht tune-detector``, :mod:`rotor_hht.studies.tune_detector`); they are stored in
:mod:`.score_model`. The evidence of a feature is its term ``w_i z_i`` (logit units: +1
multiplies the odds of the fault by e); it "fired" when the term is >= 1.

A fault is present in one window when its score >= ``decide`` (0.5). :class:`Detector`
adds hysteresis: a fault becomes active when its score exceeds ``enter`` (0.6) in
``confirm`` (2) consecutive windows and inactive when it falls below ``leave`` (0.4) in
``confirm`` consecutive windows; otherwise it keeps its state. The first window after a
reset uses ``decide`` alone. The confirmation trades one window of delay for far fewer
false alarms on long healthy streams (the onset study, docs/detector.md).

A window without a usable rotor response (less than ``min_1x_share`` of the lateral
variance at 1X: noise alone gives about 2 / N) or with a feature the model needs that is
not finite has **no decision**: :class:`InvalidWindow` is raised with the reason (the
pipeline discards the window and reports it).

Levels (for ``diagnostic_msgs/DiagnosticStatus``): ``OK`` healthy, ``WARN`` one
fault (crack or rub), ``ERROR`` both (crack_rub).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

from msgs_util.errors import fail

from .baseline import Baseline
from .features import FeatureConfig, invalid_features
from .novelty import RANGE_FACTOR, novelty_from_dict
from .tunables import check_fields, tunable

__all__ = ["CLASSES", "DECISIONS", "UNKNOWN", "LEVELS", "LEVEL_CODES", "FAULTS", "MODES", "MODE_NOTES", "SILENT_TORSION_NOTE", "ScoreModel",
           "DetectorConfig",
           "Decision", "Detector", "InvalidWindow", "classify_window", "mode_of", "level_of", "decision_of",
           "default_models", "models_from_dict", "default_novelty", "contact_evidence"]

CLASSES = ("healthy", "crack", "rub", "crack_rub")
#: the decision of a window no class fits (novel features, or a rub score without contact evidence)
UNKNOWN = "unknown"
#: every decision a window can get
DECISIONS = CLASSES + (UNKNOWN,)
#: decision -> diagnostic level (unknown: WARN, the machine is not as any class the monitor knows)
LEVELS = {"healthy": "OK", "crack": "WARN", "rub": "WARN", "crack_rub": "ERROR", UNKNOWN: "WARN"}
#: level -> diagnostic_msgs/DiagnosticStatus byte
LEVEL_CODES = {"OK": 0, "WARN": 1, "ERROR": 2}
FAULTS = ("crack", "rub")
#: mode -> the channels it needs
MODES = {"full": ("lateral_y", "lateral_z", "torsional"), "lateral": ("lateral_y", "lateral_z"),
         "one_probe_torsional": ("lateral_y", "torsional"), "one_probe": ("lateral_y",)}
#: what the output says about a mode that lacks a channel
#: the note when a torsional channel is there but shows nothing above its noise floor
SILENT_TORSION_NOTE = "torsional channel shows nothing above its noise floor: lateral rules only"
MODE_NOTES = {"full": "", "lateral": "torsional channel absent: lateral rules only",
              "one_probe_torsional": "one lateral probe: no orbit (whirl) rules",
              "one_probe": "one lateral probe and torsional channel absent: single-probe lateral rules only"}


def _finite(name: str, v, lo: float = -math.inf, hi: float = math.inf, lo_open: bool = False) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        fail(name, v, "a finite number")
    if v < lo or v > hi or (lo_open and v == lo):
        fail(name, v, f"a number in {'(' if lo_open else '['}{lo}, {hi}]")
    return float(v)


class InvalidWindow(ValueError):
    """A window that gets no decision; ``reason`` says why."""

    def __init__(self, reason: str):
        self.reason = reason
        super().__init__(reason)


def _sigmoid(x: float) -> float:
    if x >= 0:
        return 1.0 / (1.0 + math.exp(-x))
    e = math.exp(x)
    return e / (1.0 + e)


@dataclass(frozen=True)
class ScoreModel:
    """Logistic score of one fault over log10 features (see the module notes)."""

    features: tuple
    center: tuple
    scale: tuple
    weights: tuple
    bias: float
    floor: float = 1e-6
    #: range of z over the tuning windows (None: unbounded)
    z_min: tuple | None = None
    z_max: tuple | None = None

    def __post_init__(self):
        n = len(self.features)
        if n == 0 or not all(isinstance(f, str) and f for f in self.features):
            fail("ScoreModel.features", self.features, "a non-empty tuple of feature names")
        for name in ("center", "scale", "weights", "z_min", "z_max"):
            if getattr(self, name) is None:
                object.__setattr__(self, name, tuple([(-math.inf if name == "z_min" else math.inf)] * n)
                                   if name.startswith("z_") else None)
                continue
            v = tuple(getattr(self, name))
            if len(v) != n:
                fail(f"ScoreModel.{name}", v, f"{n} numbers, one per feature")
            for x in v:
                if not (name.startswith("z_") and x in (-math.inf, math.inf)):
                    _finite(f"ScoreModel.{name}", x)
            object.__setattr__(self, name, tuple(float(x) for x in v))
        object.__setattr__(self, "features", tuple(self.features))
        if any(s <= 0 for s in self.scale):
            fail("ScoreModel.scale", self.scale, "numbers > 0")
        _finite("ScoreModel.bias", self.bias)
        _finite("ScoreModel.floor", self.floor, 0.0, 1.0, lo_open=True)
        object.__setattr__(self, "_rows", tuple(          # per feature, with its threshold and weight per decade
            (name, c, s, w, lo, hi, 10.0 ** c, w / s) for name, c, s, w, lo, hi in
            zip(self.features, self.center, self.scale, self.weights, self.z_min, self.z_max)))

    def terms(self, features: dict) -> list[dict]:
        """The evidence of each feature (its logit term and the numbers behind it)."""
        out = []
        floor = self.floor
        for name, c, s, w, lo, hi, threshold, weight in self._rows:
            v = float(features[name])
            z = min(max((math.log10(max(v, floor)) - c) / s, lo), hi)
            t = w * z
            out.append({"feature": name, "value": v, "threshold": threshold, "weight": weight,
                        "contribution": t, "evidence": _sigmoid(t), "fired": t >= 1.0})
        return out

    def score(self, features: dict) -> tuple[float, list[dict]]:
        terms = self.terms(features)
        return _sigmoid(self.bias + sum(t["contribution"] for t in terms)), terms

    def as_dict(self) -> dict:
        return asdict(self)


def models_from_dict(data: dict) -> dict:
    """``{mode: {fault: ScoreModel}}`` from its JSON form (``{mode: {fault: {features: [...], ...}}}``)."""
    if not isinstance(data, dict) or not data:
        fail("models", data, "a mapping mode -> {crack: model, rub: model}")
    out = {}
    for mode, per in data.items():
        if mode not in MODES:
            fail("models", mode, "modes " + ", ".join(MODES))
        if not isinstance(per, dict) or set(per) != set(FAULTS):
            fail(f"models[{mode!r}]", per, "a mapping with exactly the faults crack and rub")
        out[mode] = {f: m if isinstance(m, ScoreModel) else ScoreModel(**{k: (tuple(v) if isinstance(v, list) else v)
                                                                        for k, v in m.items()})
                     for f, m in per.items()}
    return out


def default_models() -> dict:
    """The packaged score models (:mod:`hht_monitor_node.score_model`)."""
    from .score_model import MODELS
    return models_from_dict(MODELS)


def default_novelty() -> dict:
    """The packaged novelty models, ``{mode: NoveltyModel}`` (:mod:`hht_monitor_node.novelty`)."""
    from .score_model import NOVELTY
    return novelty_from_dict(NOVELTY)


@dataclass(frozen=True)
class DetectorConfig:
    """Decision settings (declared once: :mod:`.tunables`; defaults documented in docs/detector.md); the
    score models are data (:mod:`.score_model`), not tunables."""

    min_1x_share: float = tunable(0.01, "no decision (invalid window, with the reason) below this share of the "
                                  "lateral variance at 1X: no rotor response (noise alone ~2/N)", lo=0.0, hi=1.0)
    #: noise alone gives ~0 +- 0.01 (SILENT_TORSION_NOTE below it)
    min_torsional_share: float = tunable(0.1, "a torsional channel votes when its synchronous lines above the noise "
                                         "floor hold at least this share of its variance; else 'lateral rules "
                                         "only'", lo=0.0, hi=1.0)
    decide: float = tunable(0.5, "one window: a fault is present when its score >= this (also the first window "
                            "after a reset)", lo=0.0, hi=1.0, lo_open=True)
    enter: float = tunable(0.6, "hysteresis: a fault becomes active when its score is above this in `confirm` "
                           "consecutive windows (leave <= decide <= enter)", lo=0.0, hi=1.0)
    leave: float = tunable(0.4, "hysteresis: an active fault becomes inactive when its score is below this in "
                           "`confirm` consecutive windows", lo=0.0, hi=1.0)
    confirm: int = tunable(2, "hysteresis: consecutive windows beyond enter / leave that change a fault's state",
                           "windows", lo=1, hi=100)
    contact_comb_snr: float = tunable(1.5, "contact evidence: the lateral comb (lat_comb_snr, orders >= "
                                      "comb_min_order without the strongest lines) at least this x the noise floor "
                                      "(white noise alone: 0.94 +- 0.12, at most 1.41 in 400 windows)", lo=1.0,
                                      hi=1e6)
    contact_subharmonic_snr: float = tunable(2.0, "contact evidence: the lateral half orders (1/2X, 3/2X ...: "
                                             "period-2 motion) at least this x the noise floor (noise alone: "
                                             "1.01 +- 0.14, at most 1.51 in 400 windows)", lo=1.0, hi=1e6)
    contact_tors_comb_snr: float = tunable(2.0, "contact evidence with a torsional channel: its comb above the "
                                           "natural frequency (tors_comb_snr) at least this x the noise floor (noise "
                                           "alone: 0.90 +- 0.16, at most 1.50 in 400 windows)", lo=1.0, hi=1e6)
    contact_ring_peak: float = tunable(15.0, "contact evidence: a free vibration between the synchronous lines "
                                       "(lat_ring_peak: a lateral natural frequency each contact rings up) at "
                                       "least this x their median (white noise: 4.2 +- 1.0, at most 9.1 in 400 "
                                       "windows)", lo=1.0, hi=1e9)
    novelty_factor: float = tunable(1.0, "a window is unknown when its novelty distance exceeds this x the limit "
                                    "fitted on the tuning windows (their 99.9 % quantile), or an order ratio exceeds "
                                    f"{RANGE_FACTOR:g} x the largest they held; 0 = never", lo=0.0, hi=100.0)
    baseline_windows: int = tunable(8, "per-machine baseline: the first this many decided windows; later windows "
                                    "report their change from it (0 = no baseline)", "windows", lo=0, hi=100000,
                                    runtime=False)
    features: FeatureConfig = field(default_factory=FeatureConfig)
    #: {mode: {fault: ScoreModel}}; default: the packaged models
    models: dict = field(default_factory=default_models)
    #: {mode: NoveltyModel}; default: the packaged ones ({} = no novelty check)
    novelty: dict = field(default_factory=default_novelty)
    #: a stored per-machine baseline (:meth:`.baseline.Baseline.as_dict` form); None: learned from the first
    #: ``baseline_windows`` decided windows
    baseline: dict | None = None

    def __post_init__(self):
        check_fields(self, "DetectorConfig.")
        if not self.leave <= self.decide <= self.enter:
            fail("DetectorConfig.enter/decide/leave", (self.enter, self.decide, self.leave),
                 "leave <= decide <= enter")
        if not isinstance(self.features, FeatureConfig):
            fail("DetectorConfig.features", self.features, "a FeatureConfig")
        object.__setattr__(self, "models", models_from_dict(self.models))
        object.__setattr__(self, "novelty", novelty_from_dict(self.novelty))
        if self.baseline is not None:
            b = Baseline.from_dict(self.baseline)
            nm = self.novelty.get(b.mode)
            if nm is None:
                fail("baseline.mode", b.mode, "a channel mode this monitor has a model of: " + ", ".join(self.novelty))
            if tuple(nm.features) != b.names:
                fail("baseline.features", list(b.names), f"the {len(nm.features)} features of this monitor's "
                     f"{b.mode!r} model ({', '.join(nm.features)}): a baseline stored by the same version")

    def as_dict(self) -> dict:
        d = {k: getattr(self, k) for k in ("min_1x_share", "min_torsional_share", "decide", "enter", "leave",
                                           "confirm", "contact_comb_snr", "contact_subharmonic_snr",
                                           "contact_tors_comb_snr", "contact_ring_peak", "novelty_factor",
                                           "baseline_windows")}
        d["features"] = self.features.as_dict()
        d["models"] = {m: {f: s.as_dict() for f, s in per.items()} for m, per in self.models.items()}
        d["novelty"] = {m: n.as_dict() for m, n in self.novelty.items()}
        d["baseline"] = self.baseline
        return d


@dataclass(frozen=True)
class Decision:
    """The outcome of one window."""

    decision: str                  # one of CLASSES (after hysteresis, for Detector.update)
    level: str                     # OK / WARN / ERROR
    scores: dict                   # {"crack": 0..1, "rub": 0..1}
    evidence: dict                 # {"crack": [term dicts], "rub": [term dicts]}
    window_decision: str = ""      # the decision of this window alone (no hysteresis)
    mode: str = "full"             # which channels decided (MODES)
    note: str = ""                 # MODE_NOTES[mode], e.g. "torsional channel absent: lateral rules only"
    contact: tuple = ()            # the evidence of contact found (a rub is claimed only with some)
    novelty: dict | None = None    # novelty.NoveltyModel.assess (None: no novelty model for the mode)
    reason: str = ""               # why the window is unknown, or why a rub score was not taken as a rub
    baseline: dict | None = None   # change from the machine's baseline (baseline.Baseline.update)

    @property
    def level_code(self) -> int:
        return LEVEL_CODES[self.level]

    @property
    def fired(self) -> list[str]:
        """'fault:feature' of every feature whose evidence term is >= 1 (logit)."""
        return [f"{f}:{e['feature']}" for f in FAULTS for e in self.evidence[f] if e["fired"]]

    def as_dict(self) -> dict:
        return {"decision": self.decision, "level": self.level, "window_decision": self.window_decision,
                "mode": self.mode, "note": self.note, "reason": self.reason, "contact": list(self.contact),
                "novelty": self.novelty, "baseline": self.baseline,
                "scores": {k: round(v, 4) for k, v in self.scores.items()},
                "evidence": {f: [{k: (round(v, 6) if isinstance(v, float) else v) for k, v in e.items()}
                                 for e in self.evidence[f]] for f in FAULTS},
                "fired": self.fired}


def decision_of(crack: bool, rub: bool) -> str:
    return "crack_rub" if crack and rub else "crack" if crack else "rub" if rub else "healthy"


def level_of(decision: str) -> str:
    """OK (healthy), WARN (one fault, or unknown), ERROR (both)."""
    if decision not in LEVELS:
        fail("decision", decision, "one of " + ", ".join(DECISIONS))
    return LEVELS[decision]


def _at_least(features: dict, key: str, limit: float):
    v = features.get(key)
    return v if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v >= limit else None


def contact_evidence(features: dict, mode: str, config: "DetectorConfig | None" = None) -> list[str]:
    """The evidence of rotor-stator contact in a window, one line each (empty: none). A rub is claimed only
    with some: contact impulses excite every order (a comb far above the few harmonics a smooth
    nonlinearity gives), an intermittent contact makes the lateral motion period-2 (half orders), each
    contact rings a natural frequency, which stands between the orders when the motion does not repeat
    every revolution or two (the lateral ring peak), and a torsional channel's comb reaches far above its
    natural frequency after each friction impulse. A torsional tone between the orders is not taken: a
    drive train's torsional resonance gives one without any contact. The
    torsional half orders are not taken: free torsional vibration at a natural frequency that lies on a half
    order (95.4 Hz is 6.5X at 14.64 Hz) would pass for period-2 motion."""
    cfg = config or DetectorConfig()
    out = []
    v = _at_least(features, "lat_comb_snr", cfg.contact_comb_snr)
    if v is not None:
        out.append(f"lateral comb at orders >= {cfg.features.comb_min_order:g}X: {v:.3g} x the noise floor")
    v = _at_least(features, "lat_subharmonic_snr", cfg.contact_subharmonic_snr)
    if v is not None:
        out.append(f"lateral half orders (period-2 motion): {v:.3g} x the noise floor")
    v = _at_least(features, "lat_ring_peak", cfg.contact_ring_peak)
    if v is not None:
        out.append(f"lateral free vibration between the orders (a ring each contact excites): {v:.3g} x their median")
    if "torsional" in MODES[mode]:
        v = _at_least(features, "tors_comb_snr", cfg.contact_tors_comb_snr)
        if v is not None:
            out.append(f"torsional comb above the natural frequency: {v:.3g} x the noise floor")
    return out


def mode_of(features: dict, min_torsional_share: float = 0.1) -> tuple[str, str]:
    """``(mode, note)`` from the channels the features were computed from: a torsional channel that is
    absent, flat, or shows nothing above its noise floor (``tors_signal_share < min_torsional_share``)
    leaves the decision to the lateral rules, and the note says which."""
    chans = set(str(features.get("channels", "lateral_y,lateral_z,torsional")).split(","))
    tors = "torsional" in chans
    silent = False
    if tors:
        s = features.get("tors_signal_share", math.nan)
        silent = not (isinstance(s, (int, float)) and math.isfinite(s) and s >= min_torsional_share)
        tors = not silent
    two = "lateral_z" in chans
    mode = ("full" if tors else "lateral") if two else ("one_probe_torsional" if tors else "one_probe")
    note = MODE_NOTES[mode]
    if silent:
        note = note.replace("torsional channel absent", "torsional channel shows nothing above its noise floor")
    elif not tors and features.get("torsional_status") == "flat":
        note = note.replace("torsional channel absent", "torsional channel flat in this window")
    return mode, note


def _scores(features: dict, cfg: DetectorConfig) -> tuple[dict, dict, str, str]:
    if not isinstance(features, dict):
        fail("features", type(features).__name__, "a dict of features (features.window_features)")
    mode, note = mode_of(features, cfg.min_torsional_share)
    if mode not in cfg.models:
        raise InvalidWindow(f"no score model for mode {mode!r} ({note or 'all channels'}): the models cover "
                            + ", ".join(cfg.models))
    share = features.get("lat_1x_share", math.nan)
    if not (isinstance(share, (int, float)) and math.isfinite(share)):
        raise InvalidWindow(f"lat_1x_share = {share!r} is not finite")
    if share < cfg.min_1x_share:
        raise InvalidWindow(f"no rotor response at 1X: lat_1x_share = {share:.4g} < min_1x_share = "
                            f"{cfg.min_1x_share:g} (noise alone, or a motion of orders other than 1X, which no "
                            "class was fitted on)")
    models = cfg.models[mode]
    need = sorted({f for m in models.values() for f in m.features})
    bad = invalid_features(features, need)
    if bad:
        raise InvalidWindow("features not usable: " + "; ".join(f"{k} {v}" for k, v in bad.items()))
    scores, ev = {}, {}
    for fault in FAULTS:
        scores[fault], ev[fault] = models[fault].score(features)
    return scores, ev, mode, note


def _judge(features: dict, cfg: DetectorConfig) -> tuple[Decision, dict]:
    """The window's decision and the scores that drive the hysteresis (a rub score without contact evidence
    counts as no rub)."""
    scores, ev, mode, note = _scores(features, cfg)
    contact = contact_evidence(features, mode, cfg)
    crack = scores["crack"] >= cfg.decide
    rub_score = scores["rub"] >= cfg.decide
    rub = rub_score and bool(contact)
    nm = cfg.novelty.get(mode)
    nov = nm.assess(features, cfg.novelty_factor) if nm is not None else None
    reason = ""
    if nov is not None and nov["novel"] and nov.get("beyond"):
        b = nov["beyond"]
        reason = (f"unlike every class the monitor was fitted on: {b['feature']} = {b['value']:.3g} is over "
                  f"{RANGE_FACTOR:g} x the largest it was fitted on ({b['highest']:.3g})")
    elif nov is not None and nov["novel"]:
        reason = (f"unlike every class the monitor was fitted on: novelty {nov['distance']:g} > {nov['limit']:g} "
                  f"(nearest {nov['nearest']}; {nov['farthest']} at z = {nov['farthest_z']:g} against "
                  f"{nov['nearest_mean_z']:g} there)")
    elif rub_score and not rub:
        reason = (f"rub score {scores['rub']:.2f} without contact evidence (no comb of high orders, no half "
                  "orders" + (", no torsional comb" if "torsional" in MODES[mode] else "") + "): no rub claimed")
    d = UNKNOWN if (nov is not None and nov["novel"]) or (rub_score and not rub and not crack) else \
        decision_of(crack, rub)
    gated = {"crack": scores["crack"], "rub": scores["rub"] if contact else 0.0}
    return Decision(decision=d, level=LEVELS[d], scores=scores, evidence=ev, window_decision=d, mode=mode, note=note,
                    contact=tuple(contact), novelty=nov, reason=reason), gated


def classify_window(features: dict, config: DetectorConfig | None = None) -> Decision:
    """The decision of one window on its own (pure function of the features): healthy, crack, rub, crack_rub
    or unknown (:data:`UNKNOWN`, with the reason); raises :class:`InvalidWindow` (with the reason) for a
    window that gets no decision."""
    cfg = config or DetectorConfig()
    if not isinstance(cfg, DetectorConfig):
        fail("config", cfg, "a DetectorConfig")
    return _judge(features, cfg)[0]


class Detector:
    """Per-fault hysteresis over consecutive windows.

    >>> det = Detector()
    >>> d = det.update(features)      # Decision; d.window_decision is the window alone
    >>> det.reset()                   # e.g. after a gap in the data
    """

    def __init__(self, config: DetectorConfig | None = None, baseline: "Baseline | dict | None" = None):
        cfg = config or DetectorConfig()
        if not isinstance(cfg, DetectorConfig):
            fail("config", cfg, "a DetectorConfig")
        self.config = cfg
        self.active: dict = {f: None for f in FAULTS}
        self.streak: dict = {f: 0 for f in FAULTS}      # consecutive windows pointing the other way
        self.n_windows = 0
        if isinstance(baseline, dict):
            baseline = Baseline.from_dict(baseline)
        elif baseline is not None and not isinstance(baseline, Baseline):
            fail("baseline", type(baseline).__name__, "a Baseline, its stored form (a mapping) or None")
        if baseline is None and cfg.baseline is not None:
            baseline = Baseline.from_dict(cfg.baseline)
        self.baseline = baseline if baseline is not None else Baseline(cfg.baseline_windows)

    def reset(self) -> None:
        self.active = {f: None for f in FAULTS}
        self.streak = {f: 0 for f in FAULTS}

    def step(self, scores: dict) -> str:
        """Advance the hysteresis with the fault scores of one window; return the decision."""
        c = self.config
        for f in FAULTS:
            s = scores[f]
            a = self.active[f]
            if a is None:                                  # the first window after a reset: decide
                self.active[f] = s >= c.decide
                continue
            flip = (s < c.leave) if a else (s > c.enter)
            self.streak[f] = self.streak[f] + 1 if flip else 0
            if self.streak[f] >= c.confirm:
                self.active[f] = not a
                self.streak[f] = 0
        self.n_windows += 1
        return decision_of(bool(self.active["crack"]), bool(self.active["rub"]))

    def update(self, features: dict) -> Decision:
        """Classify one window and advance the hysteresis; :class:`InvalidWindow` leaves the state as it was, and
        so does an unknown window (its decision is unknown, the faults' states wait for a known one)."""
        w, gated = _judge(features, self.config)
        bmode = self.baseline.mode or w.mode            # the baseline's standardisation, once it has a mode
        nm = self.config.novelty.get(bmode)
        if nm is None:
            base = {"state": "off", "note": f"no novelty model for mode {bmode!r}"}
        elif not all(k in features for k in nm.features):
            base = {"state": "ready" if self.baseline.ready else "learning", "change": None,
                    "note": f"window of mode {w.mode!r} lacks the {bmode!r} baseline's features"}
        else:
            base = self.baseline.update(nm.z(features), nm.features, bmode, window_mode=w.mode)
        d = UNKNOWN if w.window_decision == UNKNOWN else self.step(gated)
        return Decision(decision=d, level=LEVELS[d], scores=w.scores, evidence=w.evidence,
                        window_decision=w.window_decision, mode=w.mode, note=w.note, contact=w.contact,
                        novelty=w.novelty, reason=w.reason, baseline=base)
