"""Parameters of ``hht_monitor_node``: one :class:`~msgs_util.param_spec.ParamSpec` each (no ROS here).

The node's own parameters, then ``detector.*``: the decision settings of
:class:`~hht_monitor_node.detector.DetectorConfig` (validity, torsional-channel use, decide and the
hysteresis enter / leave / confirm; the score models are data, :mod:`hht_monitor_node.score_model`)
and ``detector.features.*`` every field of :class:`~hht_monitor_node.features.FeatureConfig`.
"""
from __future__ import annotations

from dataclasses import fields

from hht_monitor_node.detector import DetectorConfig
from hht_monitor_node.features import FeatureConfig
from hht_monitor_node.zones import zone_param_specs
from msgs_util.param_spec import INF, ParamSpec

__all__ = ["ParamSpec", "CHANNEL_MODES", "param_specs", "detector_config_from", "params_yaml", "SPECS", "DOUBLES", "DOUBLE_ARRAYS",
           "DETECTOR"]


#: FeatureConfig's accepted ranges, (lo, hi] (its __post_init__)
_FEATURE_RANGES = {"tn_band": (0.0, 0.5), "max_order": (4.0, 1000.0), "mod_max_order": (0.5, 50.0),
                   "burst_min_order": (1.0, 1000.0), "burst_max_order": (1.0, 1000.0), "burst_factor": (1.0, 1e6),
                   "burst_min_level": (0.0, 1e6), "burst_smooth_deg": (0.0, 360.0), "burst_merge_deg": (0.0, 360.0),
                   "if_bin_deg": (0.0, 180.0), "torsional_floor_rad": (0.0, 1.0)}
_FEATURE_TEXT = {
    "tn_band": "half-width of the HHT band around the torsional natural frequency, as a fraction of it",
    "max_order": "highest order analysed (also at most 0.4 fs / f_rot)",
    "mod_max_order": "highest modulating order searched (half orders 0.5X ... this)",
    "burst_min_order": "lateral burst band: lowest order", "burst_max_order": "lateral burst band: highest order",
    "burst_factor": "a burst: smoothed band energy above this x its median",
    "burst_min_level": "a burst: smoothed band energy above this x the 1X energy",
    "burst_smooth_deg": "smoothing of the burst-band energy [shaft degrees]",
    "burst_merge_deg": "bursts closer than this are merged [shaft degrees]",
    "if_bin_deg": "shaft-angle bin of the 1X instantaneous-frequency profile [deg]",
    "torsional_floor_rad": "a torsional channel with an RMS below this is flat (lateral rules decide) [rad]"}
#: DetectorConfig's decision settings: (description, range, open_lo); the score models are data
#: (hht_monitor_node/score_model.json), not parameters
_DECISION = {
    "min_1x_share": ("no decision (invalid window, with the reason) below this share of the lateral variance "
                     "at 1X: no rotor response (noise alone ~2/N)", (0.0, 1.0), False),
    "min_torsional_share": ("a torsional channel votes when its synchronous lines above the noise floor hold "
                            "at least this share of its variance; else 'lateral rules only'", (0.0, 1.0), False),
    "decide": ("one window: a fault is present when its score >= this (also the first window after a reset)",
               (0.0, 1.0), True),
    "enter": ("hysteresis: a fault becomes active when its score is above this in `confirm` consecutive "
              "windows (leave <= decide <= enter)", (0.0, 1.0), False),
    "leave": ("hysteresis: an active fault becomes inactive when its score is below this in `confirm` "
              "consecutive windows", (0.0, 1.0), False),
    "confirm": ("hysteresis: consecutive windows beyond enter / leave that change a fault's state",
                (1, 100), False),
}


def _detector_specs() -> list[ParamSpec]:
    """``detector.*``: the decision settings of :class:`DetectorConfig` (the score models are the packaged
    ones, :mod:`hht_monitor_node.score_model`), ``detector.features.*`` every field of
    :class:`FeatureConfig`; defaults from the dataclasses."""
    specs = []
    cfg = DetectorConfig()
    for f in fields(DetectorConfig):
        v = getattr(cfg, f.name)
        if f.name == "models":
            continue
        if isinstance(v, FeatureConfig):
            for g in fields(FeatureConfig):
                w = getattr(v, g.name)
                text = _FEATURE_TEXT.get(g.name, g.name) + " (FeatureConfig)"
                if isinstance(w, tuple):
                    specs.append(ParamSpec(f"detector.features.{g.name}", [float(x) for x in w],
                                           f"feature extraction: {text}", None, False))
                else:
                    specs.append(ParamSpec(f"detector.features.{g.name}", float(w), f"feature extraction: {text}",
                                           _FEATURE_RANGES.get(g.name, (0.0, INF)), False, open_lo=True,
                                           open_hi=g.name not in _FEATURE_RANGES))
            continue
        text, rng, open_lo = _DECISION[f.name]
        default = int(v) if isinstance(v, int) and not isinstance(v, bool) else float(v)
        specs.append(ParamSpec(f"detector.{f.name}", default, f"detector: {text}", rng, False, open_lo=open_lo))
    return specs


#: channel_mode -> the pipeline's channels (None: not used even when the stream has it)
CHANNEL_MODES = {"auto": {}, "lateral": {"torsional": None}, "one_probe_torsional": {"lateral_z": None},
                 "one_probe": {"lateral_z": None, "torsional": None}}


def param_specs() -> list[ParamSpec]:
    """Every parameter of the node (own ones first, then ``detector.*``)."""
    return [
        ParamSpec("rotor_id", "", "The rotor this node watches: hardware_id of its diagnostic statuses and "
                  "of its fault JSON; give the simulator of the same rotor the same value. '' = the node's "
                  "namespace without slashes (/r1 -> r1), or 'rotor' in the root namespace", None, False),
        ParamSpec("revolutions", 4, "Revolutions per analysis window (4 = the paper's 1440 samples)", (1, 1000)),
        ParamSpec("torsional_hz", 0.0, "Torsional natural frequency [Hz] from your own modal analysis; 0 = "
                  "estimate it from the data of each window (default: nothing about the rotor is assumed)",
                  (0.0, 1e6)),
        ParamSpec("channel_mode", "auto", "Which channels decide: auto = every channel the stream carries "
                  "(one or two lateral probes, torsion where measured); lateral = ignore the torsional channel "
                  "('torsional channel absent: lateral rules only'); one_probe_torsional = ignore lateral_z; "
                  "one_probe = lateral_y alone", None, True, choices=tuple(CHANNEL_MODES)),
        ParamSpec("stale_timeout_s", 2.0, "Diagnostics go STALE after this long without data [s]",
                  (0.01, 86400.0), False),
        ParamSpec("event_hold_s", 5.0, "The input-stream status stays WARN this long after an anomaly [s]",
                  (0.0, 86400.0), False),
        ParamSpec("diagnostics_period_s", 1.0, "Diagnostics are also published at this period [s] "
                  "(besides after every window)", (0.05, 3600.0)),
        ParamSpec("publish_image", True, "Publish the HHS of each window on hht_monitor/hhs (raw, one pixel per bin)", None, False),
        ParamSpec("hhs_figure_period_s", 5.0, "Publish a readable HHS figure (axes in s and Hz, shaft orders, "
                  "colour bar in dB) on hht_monitor/hhs_figure at most this often [s]; 0 = never",
                  (0.0, 86400.0), False),
        ParamSpec("image_colormap", "viridis", "matplotlib colormap of the HHS image", None, False),
        ParamSpec("image_dynamic_range_db", 60.0, "Energy range of the HHS image below its maximum [dB]",
                  (1.0, 400.0), False),
        ParamSpec("hhs_max_order", 20.0, "HHS frequency axis: 0 .. this x shaft speed", (0.5, 1000.0)),
        ParamSpec("hhs_n_freq", 100, "HHS frequency bins (image height)", (2, 4096)),
        ParamSpec("hhs_time_bin", 8, "Samples per HHS time bin (image width = window / this)", (1, 100000)),
        ParamSpec("record", "", "Record the results (diagnostics, fault JSON, HHS images) to this MCAP file; "
                  "'' = no recording"),
        ParamSpec("record_hhs", True, "Also record the HHS images (with record)"),
        ParamSpec("record_input", False, "Also record rotor/vibration and rotor/ground_truth as received "
                  "(with record)"),
    ] + _detector_specs() + [ParamSpec(n, d, desc, rng) for n, d, desc, rng in zone_param_specs()]


SPECS = {s.name: s for s in param_specs()}
DOUBLES = frozenset(n for n, s in SPECS.items() if isinstance(s.default, float))
DOUBLE_ARRAYS = frozenset(n for n, s in SPECS.items() if isinstance(s.default, list))
DETECTOR = tuple(n for n in SPECS if n.startswith("detector."))


def detector_config_from(values: dict) -> DetectorConfig:
    """A validated :class:`DetectorConfig` from ``detector.*`` parameter values (missing ones: defaults).
    Raises ``ValueError`` naming the field."""
    base = DetectorConfig()
    kw = {}
    for f in fields(DetectorConfig):
        v = getattr(base, f.name)
        p = f"detector.{f.name}"
        if isinstance(v, FeatureConfig):
            fk = {}
            for g in fields(FeatureConfig):
                w = values.get(f"{p}.{g.name}", getattr(v, g.name))
                fk[g.name] = tuple(float(x) for x in w) if isinstance(getattr(v, g.name), tuple) else float(w)
            kw[f.name] = FeatureConfig(**fk)
        elif f.name == "models":
            kw[f.name] = v
        elif isinstance(v, int) and not isinstance(v, bool):
            kw[f.name] = int(values.get(p, v))
        else:
            kw[f.name] = float(values.get(p, v))
    return DetectorConfig(**kw)


def params_yaml() -> str:
    """A ``--params-file`` YAML with every parameter at its default (nested by the dots)."""
    import yaml

    tree: dict = {}
    for s in param_specs():
        node = tree
        *head, last = s.name.split(".")
        for h in head:
            node = node.setdefault(h, {})
        node[last] = s.default
    return ("# hht_monitor_node parameters (defaults). python -m hht_monitor_node.node --params-yaml\n"
            + yaml.safe_dump({"/**": {"ros__parameters": tree}}, sort_keys=False))
