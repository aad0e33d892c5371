"""A recording file as arrays: ``(arrays, fs, f_rot)``, channels named like the simulator's.

    arrays, fs, f_rot = load_recording("run.npz")      # the loader registered for the suffix
    arrays["lateral_y_m"], arrays["shaft_angle_deg"]   # 1-D arrays (time_s, torsional_rad ... if recorded)

Loaders are looked up by file suffix in :data:`LOADERS`: ``.npz`` (:func:`load_npz`, as
``rotor-hht simulate`` writes) and ``.mcap`` (:func:`load_mcap`, the recorded
``/rotor/vibration`` chunks on their sample grid); more with :func:`register_loader`.
:data:`ANALYSIS_NAMES` names the array of each pipeline role, :data:`CHANNELS` the analysed
channels' names in figures and units.

Probe geometry (:mod:`msgs_util.probes`): :func:`recording_probes` reads what a recording says
(the MCAP metadata record ``rotor_hht.probes``, the ``.npz`` arrays ``probe_angles_deg`` /
``probe_rotation``), :func:`resolve_probes` the geometry an analysis uses (the recording's, or
the simulator's default when it says nothing, with overrides) and where it came from. The
loaders return the probes' signals as recorded; the pipeline turns them into the rotor frame.
"""
from __future__ import annotations

import zipfile
from pathlib import Path
from typing import Callable

import numpy as np

from msgs_util.probes import DEFAULT_ANGLES_DEG, DEFAULT_ROTATION, NPZ_ANGLES, NPZ_ROTATION, ProbeGeometry, describe

from .hht._checks import check_rate
from .orders import unwrap_angle_deg
from .pipeline import DEFAULT_CHANNELS

__all__ = ["CHANNELS", "ANALYSIS_NAMES", "LOADERS", "register_loader", "load_recording", "load_npz", "load_mcap",
           "recording_probes", "resolve_probes"]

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
    arrays.pop(NPZ_ANGLES, None)                 # the probe geometry: recording_probes
    arrays.pop(NPZ_ROTATION, None)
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


# --------------------------------------------------------------------------- probe geometry

def _mcap_probes_metadata(path) -> dict | None:
    """The ``rotor_hht.probes`` metadata record of an MCAP: looked for before the first chunk or message
    (where the importer and the monitor node write it; also in a cut file), else in the summary."""
    from mcap.records import Chunk, Message, Metadata
    from mcap.stream_reader import StreamReader

    from msgs_util.mcap_write import MCAP_MAGIC
    from msgs_util.probes import METADATA_NAME
    p = Path(path)
    if p.is_dir():                               # a rosbag2 directory of one file
        found = sorted(p.glob("*.mcap"))
        if len(found) != 1:
            return None
        p = found[0]
    try:
        fh = open(p, "rb")
    except OSError:
        return None                              # the loader says what is wrong with the file
    try:
        if fh.read(8) != MCAP_MAGIC:
            return None
        fh.seek(0)
        try:
            for rec in StreamReader(fh, skip_magic=False, emit_chunks=True).records:
                if isinstance(rec, Metadata) and rec.name == METADATA_NAME:
                    return dict(rec.metadata)
                if isinstance(rec, (Chunk, Message)):
                    break
        except Exception:  # noqa: BLE001 - a cut or corrupt head: nothing recorded there
            return None
        try:
            from mcap.reader import make_reader
            fh.seek(0)
            for m in make_reader(fh).iter_metadata():
                if m.name == METADATA_NAME:
                    return dict(m.metadata)
        except Exception:  # noqa: BLE001 - no summary (a cut file): not recorded
            return None
    finally:
        fh.close()
    return None


def recording_probes(path) -> ProbeGeometry | None:
    """The probe geometry a recording carries (``.mcap``: metadata record ``rotor_hht.probes``; ``.npz``:
    arrays ``probe_angles_deg``, ``probe_rotation``), None if it says nothing. ValueError if it is invalid."""
    p = Path(path)
    if p.suffix.lower() == ".npz":
        with np.load(p, allow_pickle=False) as data:
            if NPZ_ANGLES not in data.files and NPZ_ROTATION not in data.files:
                return None
            angles = tuple(np.atleast_1d(data[NPZ_ANGLES]).tolist()) if NPZ_ANGLES in data.files else None
            rot = str(data[NPZ_ROTATION]) if NPZ_ROTATION in data.files else DEFAULT_ROTATION
        try:
            return ProbeGeometry(angles if angles is not None else DEFAULT_ANGLES_DEG, rot)
        except ValueError as exc:
            raise ValueError(f"{p}: {exc}") from None
    meta = _mcap_probes_metadata(p)
    if meta is None:
        return None
    try:
        return ProbeGeometry.from_metadata(meta)
    except ValueError as exc:
        raise ValueError(f"{p}: {exc}") from None


def resolve_probes(path=None, angles=None, rotation=None, source: str = "option") -> tuple[ProbeGeometry, dict]:
    """The geometry an analysis of ``path`` uses and its report (:func:`msgs_util.probes.describe`):
    ``angles`` / ``rotation`` override the recording's (each on its own); without them the recording's,
    or, when it says nothing, the simulator's default (0, 90 deg, cw), which the report says."""
    recorded = recording_probes(path) if path is not None else None
    base = recorded or ProbeGeometry()
    if angles is None and rotation is None:
        return base, describe(base, "recording" if recorded is not None else "default", recorded)
    a = tuple(angles) if angles is not None else (
        base.angles_deg if recorded is not None else DEFAULT_ANGLES_DEG)
    g = ProbeGeometry(a, rotation if rotation is not None else base.rotation)
    return g, describe(g, source, recorded)
