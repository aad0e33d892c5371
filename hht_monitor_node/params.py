"""Parameters of ``hht_monitor_node``: one :class:`~msgs_util.param_spec.ParamSpec` each (no ROS here).

The node's own parameters (declared here), then those declared with the settings they set
(:mod:`hht_monitor_node.tunables`: meaning, unit, range and run-time flag once, in the dataclass):
``detector.*`` the decision settings of :class:`~hht_monitor_node.detector.DetectorConfig`
(validity, torsional-channel use, decide and the hysteresis enter / leave / confirm; the score
models are data, :mod:`hht_monitor_node.score_model`), ``detector.features.*`` every field of
:class:`~hht_monitor_node.features.FeatureConfig` and ``zones.*`` those of
:class:`~hht_monitor_node.zones.ZoneLimits`. The node's descriptors, its ``--help``, the
``--params-yaml`` file and the table of docs/detector.md (:func:`parameter_table_markdown`) are
made from these specs.
"""
from __future__ import annotations

from dataclasses import fields

from hht_monitor_node.baseline import load_baseline
from hht_monitor_node.detector import DetectorConfig
from hht_monitor_node.features import FeatureConfig
from hht_monitor_node.tunables import field_specs
from hht_monitor_node.zones import ZoneLimits
from msgs_util.param_spec import ParamSpec
from msgs_util.probes import DEFAULT_ANGLES_DEG, DEFAULT_ROTATION, ROTATIONS, ProbeGeometry

__all__ = ["ParamSpec", "CHANNEL_MODES", "param_specs", "detector_config_from", "params_yaml", "SPECS", "DOUBLES",
           "DOUBLE_ARRAYS", "DETECTOR", "PROBES", "probes_from", "parameter_table_markdown"]


def _declared_specs() -> list[ParamSpec]:
    """``detector.*`` (:class:`DetectorConfig`), ``detector.features.*`` (:class:`FeatureConfig`) and
    ``zones.*`` (:class:`ZoneLimits`), from the fields' declarations; defaults from the dataclasses."""
    return (field_specs(DetectorConfig, "detector.", "detector")
            + field_specs(FeatureConfig, "detector.features.", "feature extraction")
            + field_specs(ZoneLimits, "zones.", "shaft-vibration zones"))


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
        ParamSpec("probe_angles_deg", list(DEFAULT_ANGLES_DEG), "Mounting angle of each lateral probe (lateral_y's, "
                  "lateral_z's) [deg] from vertical up, positive clockwise as seen from the drive end; one or two "
                  "finite angles in [-360, 360], two at least 10 deg from parallel ((A2 - A1) mod 180 in [10, 170]). "
                  "The two probes are turned into the rotor frame (y up, z 90 deg in the direction of rotation) "
                  "before the features; default [0, 90] = the simulator's frame (unchanged)", None, False),
        ParamSpec("rotation", DEFAULT_ROTATION, "Sense of rotation of the shaft as seen from the drive end: cw "
                  "(the simulator's) or ccw", None, False, choices=ROTATIONS),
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
        ParamSpec("baseline_file", "", "A stored per-machine baseline (JSON written by rotor-hht analyze "
                  "--save-baseline) every window is compared with from the first; '' = learn it from the first "
                  "detector.baseline_windows decided windows"),
        ParamSpec("record", "", "Record the results (diagnostics, fault JSON, HHS images) to this MCAP file; "
                  "'' = no recording"),
        ParamSpec("record_hhs", True, "Also record the HHS images (with record)"),
        ParamSpec("record_input", False, "Also record rotor/vibration and rotor/ground_truth as received "
                  "(with record)"),
    ] + _declared_specs()


SPECS = {s.name: s for s in param_specs()}
DOUBLES = frozenset(n for n, s in SPECS.items() if isinstance(s.default, float))
DOUBLE_ARRAYS = frozenset(n for n, s in SPECS.items() if isinstance(s.default, list))
DETECTOR = tuple(n for n in SPECS if n.startswith("detector."))
#: the probe-geometry parameters (msgs_util.probes)
PROBES = frozenset(("probe_angles_deg", "rotation"))


def probes_from(values: dict) -> ProbeGeometry:
    """The :class:`~msgs_util.probes.ProbeGeometry` of the ``probe_angles_deg`` and ``rotation`` values
    (missing ones: defaults); ValueError naming the parameter."""
    return ProbeGeometry(tuple(values.get("probe_angles_deg", DEFAULT_ANGLES_DEG)),
                         values.get("rotation", DEFAULT_ROTATION))


def detector_config_from(values: dict) -> DetectorConfig:
    """A validated :class:`DetectorConfig` from ``detector.*`` parameter values (missing ones: defaults) and
    ``baseline_file`` (a stored baseline, read and checked here). Raises ``ValueError`` naming the field."""
    base = DetectorConfig()
    feats = {f.name: type(f.default)(values.get(f"detector.features.{f.name}", getattr(base.features, f.name)))
             for f in fields(FeatureConfig)}
    kw = {f.name: type(f.default)(values.get(f"detector.{f.name}", getattr(base, f.name)))
          for f in fields(DetectorConfig) if f.name not in ("features", "models", "novelty", "baseline")}
    path = str(values.get("baseline_file") or "")
    stored = load_baseline(path) if path else None
    return DetectorConfig(**kw, features=FeatureConfig(**feats), models=base.models, novelty=base.novelty,
                          baseline=stored)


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


def parameter_table_markdown() -> str:
    """The table of every parameter of the node (docs/detector.md), generated from the specs."""
    rows = ["| parameter | default | allowed | run time | meaning |", "| --- | --- | --- | --- | --- |"]
    for s in param_specs():
        allowed = s.allowed if (s.choices or s.range is not None) else "-"
        text = s.description.replace("|", "\\|")
        rows.append(f"| `{s.name}` | `{s.default!r}` | {allowed} | {'no' if s.read_only else 'yes'} | {text} |")
    return "\n".join(rows)
