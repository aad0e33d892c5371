"""The configuration's field declaration and checks (shared by ``config`` and ``confounders``).

:func:`_f` declares a field with its meaning and range (dataclass metadata); :func:`_validate_fields`
checks a dataclass against it; :class:`ConfigError` is the one error a bad value raises, naming the
field, the value and what is allowed (``msgs_util.errors``).
"""
from __future__ import annotations

import functools
import math
from dataclasses import field, fields
from typing import Any

from msgs_util.errors import allowed_text, fail

__all__ = ["ConfigError", "_fail", "_num", "_positive", "_nonneg", "_between", "_int", "_choice", "_f",
           "_validate_fields"]


class ConfigError(ValueError):
    """An invalid configuration value: names the field, the value and the allowed range."""


_fail = functools.partial(fail, error=ConfigError)     # the one check error (msgs_util.errors), as ConfigError


def _num(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        _fail(name, value, "a real number")
    v = float(value)
    if not math.isfinite(v):
        _fail(name, value, "a finite number")
    return v


def _positive(name: str, value: Any) -> None:
    if _num(name, value) <= 0.0:
        _fail(name, value, "a finite number > 0")


def _nonneg(name: str, value: Any) -> None:
    if _num(name, value) < 0.0:
        _fail(name, value, "a finite number >= 0")


def _between(name: str, value: Any, lo: float, hi: float, lo_open=False, hi_open=False) -> None:
    v = _num(name, value)
    bad = (v <= lo if lo_open else v < lo) or (v >= hi if hi_open else v > hi)
    if bad:
        _fail(name, value, f"{'(' if lo_open else '['}{lo}, {hi}{')' if hi_open else ']'}")


def _int(name: str, value: Any, lo: int, hi: int | None = None) -> None:
    if isinstance(value, bool) or not isinstance(value, int):
        _fail(name, value, "an integer")
    if value < lo or (hi is not None and value > hi):
        _fail(name, value, f"an integer in [{lo}, {hi if hi is not None else 'inf'}]")


def _choice(name: str, value: Any, options: tuple) -> None:
    if value not in options:
        _fail(name, value, "one of " + ", ".join(repr(o) for o in options))


def _f(default, description: str, unit: str = "", *, lo=None, hi=None, lo_open: bool = False,
       hi_open: bool = False, choices: tuple | None = None, runtime: bool = False):
    """A config field with its one declaration of meaning and range (dataclass field metadata).

    From this metadata come the validation (:func:`_validate_fields`), the ROS parameter
    descriptors (:mod:`rotor_sim_node.params`), the CLI help and the README parameter table.
    ``lo``/``hi`` bound numbers (open with ``lo_open``/``hi_open``); ``choices`` lists the
    allowed strings; ``runtime``: the streaming simulator applies a change while it runs.
    """
    return field(default=default, metadata={"description": description, "unit": unit, "lo": lo, "hi": hi,
                                            "lo_open": lo_open, "hi_open": hi_open, "choices": choices,
                                            "runtime": runtime})


def _validate_fields(obj, prefix: str) -> None:
    """Check every field of ``obj`` against its metadata; the first bad one raises ConfigError."""
    for f in fields(obj):
        if not f.metadata:
            continue
        name, value, meta, kind = prefix + f.name, getattr(obj, f.name), f.metadata, type(f.default)
        if kind is bool:
            if not isinstance(value, bool):
                _fail(name, value, "true or false")
        elif kind is str:
            if meta["choices"] and value not in meta["choices"]:
                _fail(name, value, allowed_text(meta, str))
            elif not isinstance(value, str):
                _fail(name, value, "a string")
        else:
            if kind is int and (isinstance(value, bool) or not isinstance(value, int)):
                _fail(name, value, allowed_text(meta, int))
            v = _num(name, value) if kind is float else value
            lo, hi = meta["lo"], meta["hi"]
            if (lo is not None and (v <= lo if meta["lo_open"] else v < lo)) or \
                    (hi is not None and (v >= hi if meta["hi_open"] else v > hi)):
                _fail(name, value, allowed_text(meta, kind))
