"""The monitor's tunables, each declared once: a dataclass field with its meaning, unit and accepted range.

    tn_band: float = tunable(0.12, "half-width of the HHT band around ...", lo=0.0, hi=0.5, lo_open=True)

As the simulator's configuration fields are (``rotor_sim_node.model.config``), the field's
metadata is the one statement of what it means and what it takes. From it come the validation
(:func:`check_fields`, in the dataclass' ``__post_init__``; a bad value raises one
``ValueError`` naming the field, the value and what is allowed), the node's ROS parameter
descriptors (:func:`field_specs`, :mod:`hht_monitor_node.params`), its ``--help`` and the
parameter table of docs/detector.md (:func:`hht_monitor_node.params.parameter_table_markdown`).
``runtime``: the node applies a change while it runs (``ros2 param set``), else it is fixed at start.
"""
from __future__ import annotations

import dataclasses
import math

from msgs_util.errors import allowed_text, fail
from msgs_util.param_spec import INF, INT_MAX, ParamSpec

__all__ = ["tunable", "check_fields", "field_specs", "tunable_fields"]


def tunable(default, description: str, unit: str = "", *, lo=None, hi=None, lo_open: bool = False,
            hi_open: bool = False, runtime: bool = True):
    """A dataclass field with the one declaration of its meaning and accepted range (``lo``/``hi``,
    open with ``lo_open``/``hi_open``; None: unbounded)."""
    return dataclasses.field(default=default, metadata={"description": description, "unit": unit, "lo": lo,
                                                        "hi": hi, "lo_open": lo_open, "hi_open": hi_open,
                                                        "runtime": runtime})


def tunable_fields(cls) -> list:
    """The fields of dataclass ``cls`` declared with :func:`tunable`, in order."""
    return [f for f in dataclasses.fields(cls) if "description" in f.metadata]


def check_fields(obj, prefix: str) -> None:
    """Check every tunable of ``obj`` against its declaration; the first bad one raises ``ValueError``
    (``<prefix><field> = value is invalid: allowed ...``). Ints are taken for floats, bools never."""
    for f in tunable_fields(type(obj)):
        value, meta, kind = getattr(obj, f.name), f.metadata, type(f.default)
        name = prefix + f.name
        if isinstance(value, bool) or not isinstance(value, int if kind is int else (int, float)) or \
                not math.isfinite(value):
            fail(name, value, allowed_text(meta, kind))
        lo, hi = meta["lo"], meta["hi"]
        if (lo is not None and (value <= lo if meta["lo_open"] else value < lo)) or \
                (hi is not None and (value >= hi if meta["hi_open"] else value > hi)):
            fail(name, value, allowed_text(meta, kind))


def field_specs(cls, prefix: str, topic: str) -> list[ParamSpec]:
    """One :class:`~msgs_util.param_spec.ParamSpec` per tunable of ``cls`` (default from the class):
    name ``<prefix><field>``, description ``<topic>: <meaning> [unit]``."""
    out = []
    for f in tunable_fields(cls):
        meta, kind = f.metadata, type(f.default)
        unit = f" [{meta['unit']}]" if meta["unit"] else ""
        rng = None
        if meta["lo"] is not None or meta["hi"] is not None:
            lo = -INF if meta["lo"] is None else meta["lo"]
            hi = (INT_MAX if kind is int else INF) if meta["hi"] is None else meta["hi"]
            rng = (lo, hi)
        out.append(ParamSpec(prefix + f.name, f.default, f"{topic}: {meta['description']}{unit}", rng,
                             not meta["runtime"], open_lo=meta["lo_open"], open_hi=meta["hi_open"]))
    return out
