"""A recording file as arrays: ``(arrays, fs, f_rot)``, channels named like the simulator's.

    arrays, fs, f_rot = load_recording("run.npz")      # the loader registered for the suffix
    arrays["lateral_y_m"], arrays["shaft_angle_deg"]   # 1-D arrays (time_s, torsional_rad ... if recorded)

Loaders are looked up by file suffix in :data:`LOADERS`: ``.npz`` (:func:`load_npz`, as
``rotor-hht simulate`` writes) and ``.mcap`` (:func:`load_mcap`, the recorded
``/rotor/vibration`` chunks on their sample grid); more with :func:`register_loader`.
:data:`ANALYSIS_NAMES` names the array of each pipeline role, :data:`CHANNELS` the analysed
channels' names in figures and units.
"""
from __future__ import annotations

import zipfile
from pathlib import Path
from typing import Callable

import numpy as np

from .hht._checks import check_rate
from .orders import unwrap_angle_deg
from .pipeline import DEFAULT_CHANNELS

__all__ = ["CHANNELS", "ANALYSIS_NAMES", "LOADERS", "register_loader", "load_recording", "load_npz", "load_mcap"]

#: pipeline role -> the array's name in a recording (the simulator's channel names)
ANALYSIS_NAMES = {"angle": "shaft_angle_deg", "lateral_y": "lateral_y_m", "lateral_z": "lateral_z_m",
                  "torsional": "torsional_rad"}
#: channel -> (name in figures, unit)
CHANNELS = {"lateral_y_m": ("vertical", "m"), "lateral_z_m": ("horizontal", "m"),
            "torsional_rad": ("torsional", "rad")}

Loader = Callable[[Path], tuple[dict, float, float]]
LOADERS: dict[str, Loader] = {}


def register_loader(suffix: str, loader: Loader) -> None:
    """Use ``loader(path) -> (arrays, fs, f_rot)`` for files ending in ``suffix`` (e.g. ".mcap")."""
    if not isinstance(suffix, str) or not suffix.startswith("."):
        raise ValueError(f"suffix = {suffix!r} is invalid: allowed a file suffix such as '.mcap'")
    LOADERS[suffix.lower()] = loader


def load_recording(path) -> tuple[dict, float, float]:
    """Load ``path`` with the loader registered for its suffix."""
    p = Path(path)
    loader = LOADERS.get(p.suffix.lower())
    if loader is None:
        raise ValueError(f"file = {str(p)!r} has an unsupported suffix {p.suffix!r}: allowed "
                         + ", ".join(sorted(LOADERS)))
    if not p.is_file():
        raise ValueError(f"file = {str(p)!r} is invalid: allowed an existing file")
    return loader(p)


def _rates_from_arrays(arrays: dict) -> tuple[float, float]:
    t = arrays.get("time_s")
    ang = arrays.get("shaft_angle_deg")
    if t is None or ang is None or np.size(t) < 2:
        raise ValueError("recording has no sample_rate_hz / speed_hz and no time_s and shaft_angle_deg "
                         "to derive them from: allowed a recording with either")
    t = np.asarray(t, dtype=float)
    ang = np.asarray(ang, dtype=float)
    fs = 1.0 / float(np.median(np.diff(t)))
    f_rot = (ang[-1] - ang[0]) / (t[-1] - t[0]) / 360.0
    return check_rate(fs, "sample_rate_hz (from time_s)"), check_rate(f_rot, "speed_hz (from shaft_angle_deg)")


def load_npz(path) -> tuple[dict, float, float]:
    """A ``.npz`` of channel arrays; ``sample_rate_hz`` and ``speed_hz`` scalars if present,
    else derived from ``time_s`` and ``shaft_angle_deg``."""
    with open(path, "rb") as fh:
        magic = fh.read(4)
    if magic != b"PK\x03\x04":
        raise ValueError(f"file = {str(path)!r} is not a .npz archive (starts with {magic!r}): allowed a file "
                         "written by numpy.savez (e.g. by 'rotor-hht simulate')")
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: np.asarray(data[k]) for k in data.files}
    except (ValueError, OSError, EOFError, KeyError) as exc:
        raise ValueError(f"file = {str(path)!r} cannot be read as .npz ({exc}): allowed numeric arrays "
                         "written by numpy.savez") from None
    except zipfile.BadZipFile as exc:
        raise ValueError(f"file = {str(path)!r} is a damaged .npz archive ({exc})") from None
    scalars = {}
    for k in ("sample_rate_hz", "speed_hz"):
        if k in arrays and np.ndim(arrays[k]) == 0:
            v = arrays.pop(k)
            try:
                scalars[k] = float(v)
            except (TypeError, ValueError):
                raise ValueError(f"{k} = {v.item()!r} in {str(path)!r} is invalid: allowed a number in Hz") from None
    if "sample_rate_hz" in scalars and "speed_hz" in scalars:
        return (arrays, check_rate(scalars["sample_rate_hz"], "sample_rate_hz"),
                check_rate(scalars["speed_hz"], "speed_hz"))
    fs, f_rot = _rates_from_arrays(arrays)
    return (arrays, check_rate(scalars.get("sample_rate_hz", fs), "sample_rate_hz"),
            check_rate(scalars.get("speed_hz", f_rot), "speed_hz"))


LOADERS[".npz"] = load_npz


def load_mcap(path) -> tuple[dict, float, float]:
    """``(arrays, fs, f_rot)`` of a recording's ``/rotor/vibration`` in the analysis' channel names
    (``shaft_angle_deg``, ``lateral_y_m``, ``lateral_z_m``, ``torsional_rad``, ``time_s``,
    ``sample_index``), on the sample grid first..last index; missing samples are NaN.
    ``rotor-hht analyze FILE.mcap`` does not come here: it runs the monitor pipeline on the chunks
    (:func:`hht_monitor_node.analyze_mcap.analyze_mcap`)."""
    from msgs_util.mcap_read import load_stream
    st = load_stream(path)
    d = st["data"]
    idx = d["sample_index"]
    if idx.size < 2:
        raise ValueError(f"{path}: {idx.size} vibration sample(s): allowed a recording with at least 2")
    n = int(idx[-1] - idx[0] + 1)
    pos = idx - idx[0]
    arrays = {"sample_index": np.arange(idx[0], idx[-1] + 1, dtype=np.int64)}
    fs = float(st["fs"])
    arrays["time_s"] = float(d["time"][0]) + np.arange(n) / fs
    for role, name in ANALYSIS_NAMES.items():
        wire = DEFAULT_CHANNELS[role]
        if wire not in d:
            if role in ("lateral_z", "torsional"):
                continue                     # optional: a plant may not measure it
            raise ValueError(f"{path}: /rotor/vibration has no channel {wire!r}")
        a = np.full(n, np.nan)
        a[pos] = d[wire]
        arrays[name] = a
    ang = np.asarray(d[DEFAULT_CHANNELS["angle"]], dtype=float)
    ok = np.isfinite(ang)
    if ok.sum() < 2:
        return arrays, fs, 0.0
    turned = unwrap_angle_deg(ang[ok])
    return arrays, fs, float((turned[-1] - turned[0]) / ((idx[ok][-1] - idx[ok][0]) / fs) / 360.0)


LOADERS[".mcap"] = load_mcap
