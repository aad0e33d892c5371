"""``rotor-hht analyze --config FILE.yaml``: the monitor's parameters from a file.

The file holds ``hht_monitor_node`` parameters (:mod:`hht_monitor_node.params`), in the
form ``ros2 run ... --ros-args --params-file`` reads (``{"/**": {"ros__parameters": {...}}}``,
or the node's name instead of ``/**``; ``python -m hht_monitor_node.node --params-yaml``
prints every parameter at its default) or as the bare mapping of parameters. Nested
mappings are joined by dots (``detector: {rub_rule: {threshold: 2}}`` is
``detector.rub_rule.threshold``). Offline analysis uses ``revolutions``, ``torsional_hz``
(0: estimated per window), ``probe_angles_deg`` and ``rotation`` (the probe geometry, over the
recording's own), ``baseline_file`` (a stored per-machine baseline) and every ``detector.*`` parameter; the node's publishing and
recording parameters and ``channel_mode`` are accepted and have no effect offline (the
analysis uses the channels the file has: leave a column out to analyse without it). An unknown name, a value of
the wrong type or outside its range is one error naming it.
"""
from __future__ import annotations

import math

from rotor_hht.cli_checks import CliError, input_file

__all__ = ["load_monitor_params", "OFFLINE_PARAMS"]

#: the parameters that change an offline analysis
OFFLINE_PARAMS = ("revolutions", "torsional_hz", "probe_angles_deg", "rotation", "baseline_file")
_NODE_KEYS = ("/**", "hht_monitor_node", "/hht_monitor_node", "hht_monitor", "/hht_monitor")


def _flatten(tree: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in tree.items():
        name = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flatten(v, name + "."))
        else:
            out[name] = v
    return out


def _check(spec, value, where: str):
    d = spec.default
    name = f"{where}: {spec.name} = {value!r} is invalid"
    if isinstance(d, bool):
        if not isinstance(value, bool):
            raise CliError(f"{name}: allowed true or false")
        return value
    if isinstance(d, int):
        if isinstance(value, bool) or not isinstance(value, int):
            raise CliError(f"{name}: allowed an integer in {spec.allowed}")
    elif isinstance(d, float):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise CliError(f"{name}: allowed a finite number in {spec.allowed}")
        value = float(value)
    elif isinstance(d, list):
        if not isinstance(value, list) or not all(isinstance(x, (int, float)) and not isinstance(x, bool)
                                                  and math.isfinite(x) for x in value):
            raise CliError(f"{name}: allowed a list of finite numbers")
        return [float(x) for x in value]
    elif isinstance(d, str):
        if not isinstance(value, str):
            raise CliError(f"{name}: allowed a string")
        if spec.choices and value not in spec.choices:
            raise CliError(f"{name}: allowed {spec.allowed}")
        return value
    if spec.range is not None:
        lo, hi = spec.range
        if value < lo or value > hi or (spec.open_lo and value == lo) or (spec.open_hi and value == hi):
            raise CliError(f"{name}: allowed {spec.allowed}")
    return value


def load_monitor_params(path, option: str = "--config") -> dict:
    """Validated ``{name: value}`` of the parameters the file sets (the rest keep their defaults)."""
    import yaml

    from hht_monitor_node.params import SPECS, detector_config_from
    p = input_file(path, option)
    where = f"{option} = {str(path)!r}"
    raw = p.read_bytes()
    from msgs_util.strict_yaml import DuplicateKeyError, safe_load_unique
    try:
        data = safe_load_unique(raw.decode("utf-8"), where) if b"\x00" not in raw else None
    except DuplicateKeyError as exc:                 # a key given twice
        raise CliError(str(exc)) from None
    except (UnicodeDecodeError, yaml.YAMLError) as exc:
        raise CliError(f"{where} is not a YAML text file ({type(exc).__name__}): allowed hht_monitor_node "
                       "parameters in YAML") from None
    if b"\x00" in raw:
        raise CliError(f"{where} is a binary file: allowed hht_monitor_node parameters in YAML")
    if not isinstance(data, dict) or not data:
        raise CliError(f"{where} holds {type(data).__name__ if data is not None else 'nothing'}: allowed a "
                       "mapping of hht_monitor_node parameters (python -m hht_monitor_node.node --params-yaml)")
    for key in _NODE_KEYS:
        if isinstance(data.get(key), dict) and "ros__parameters" in data[key]:
            if len(data) != 1:
                raise CliError(f"{where} has sections {sorted(data)}: allowed one ({key})")
            data = data[key]["ros__parameters"] or {}
            break
    else:
        if any(isinstance(v, dict) and "ros__parameters" in v for v in data.values()):
            raise CliError(f"{where} has parameters for node(s) {sorted(data)}: allowed "
                           f"{', '.join(_NODE_KEYS)}")
    values = {}
    for name, value in _flatten(data).items():
        spec = SPECS.get(name)
        if spec is None:
            raise CliError(f"{where}: unknown parameter {name!r}: allowed hht_monitor_node parameters "
                           "(python -m hht_monitor_node.node --params-yaml lists them)")
        values[name] = _check(spec, value, where)
    try:
        values["_detector_config"] = detector_config_from(values)
    except ValueError as exc:
        raise CliError(f"{where}: {exc}") from None
    return values
