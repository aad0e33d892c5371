"""Input validation shared by the HHT modules.

Every check raises one :class:`ValueError` whose message names the argument, the
offending value and what is allowed, e.g.
``signal contains NaN or inf (at sample 12): allowed a finite real 1-D array``.
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["check_signal", "check_rate", "check_positive_int"]


def _show(value) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def check_signal(x, name: str = "signal", min_len: int = 1) -> np.ndarray:
    """Return ``x`` as a finite float64 1-D array of at least ``min_len`` samples."""
    try:
        a = np.asarray(x)
    except Exception:  # noqa: BLE001 - anything numpy cannot take is simply invalid
        raise ValueError(f"{name} = {_show(x)} is invalid: allowed a finite real 1-D array") from None
    if a.dtype == object or np.iscomplexobj(a) or not np.issubdtype(a.dtype, np.number) and a.dtype != bool:
        raise ValueError(f"{name} has dtype {a.dtype}: allowed a finite real 1-D array")
    if a.ndim != 1:
        raise ValueError(f"{name} has shape {a.shape}: allowed a finite real 1-D array")
    if a.size < min_len:
        raise ValueError(f"{name} has {a.size} samples: allowed a finite real 1-D array "
                         f"of at least {min_len} samples")
    a = a.astype(np.float64, copy=False)
    bad = ~np.isfinite(a)
    if bad.any():
        i = int(np.argmax(bad))
        raise ValueError(f"{name} contains {a[i]!r} (NaN or inf, first at sample {i}): "
                         "allowed a finite real 1-D array")
    return a


def check_rate(value, name: str = "fs") -> float:
    """Return ``value`` as a float that is finite and > 0 (a rate in Hz)."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name} = {_show(value)} is invalid: allowed a finite number > 0 (Hz)")
    v = float(value)
    if not math.isfinite(v) or v <= 0.0:
        raise ValueError(f"{name} = {_show(value)} is invalid: allowed a finite number > 0 (Hz)")
    return v


def check_positive_int(value, name: str, lo: int = 1) -> int:
    """Return ``value`` as an int >= ``lo``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < lo:
        raise ValueError(f"{name} = {_show(value)} is invalid: allowed an integer >= {lo}")
    return int(value)
