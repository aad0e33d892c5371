"""A recording held as arrays cut into vibration chunks, as the simulator publishes them.

    chunks = arrays_to_chunks({"shaft_angle_deg": a, "lateral_y_m": y, ...}, fs)

:func:`hht_monitor_node.pipeline.run_arrays` feeds them to a monitor pipeline.
"""
from __future__ import annotations

import numpy as np

from msgs_util.chunk import Chunk

__all__ = ["arrays_to_chunks"]


def arrays_to_chunks(arrays: dict, fs: float, *, chunk_size: int = 90, first_index: int = 0, t0: float | None = None,
                     channels: dict | None = None) -> list[Chunk]:
    """Cut a recording (simulator channel names: ``shaft_angle_deg``, ``lateral_y_m`` required,
    ``lateral_z_m``, ``torsional_rad`` when present) into vibration chunks of ``chunk_size`` samples.
    ``channels`` maps wire names to array keys (a key that is None or absent leaves the channel out)."""
    from msgs_util.chunk import VIBRATION_CHANNELS, VIBRATION_UNITS
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, (int, np.integer)) or chunk_size < 1:
        raise ValueError(f"chunk_size = {chunk_size!r} is invalid: allowed an integer >= 1")
    keys = {"shaft_angle": "shaft_angle_deg", "lateral_y": "lateral_y_m", "lateral_z": "lateral_z_m",
            "torsional": "torsional_rad"}
    keys.update(channels or {})
    missing = [keys[w] for w in ("shaft_angle", "lateral_y") if keys.get(w) is None or keys[w] not in arrays]
    if missing:
        raise ValueError(f"arrays lacks {', '.join(map(str, missing))}: allowed a recording with at least "
                         "shaft_angle_deg and lateral_y_m")
    wire = [w for w in VIBRATION_CHANNELS if keys.get(w) is not None and keys[w] in arrays]
    units = tuple(VIBRATION_UNITS[VIBRATION_CHANNELS.index(w)] for w in wire)
    cols = np.column_stack([np.asarray(arrays[keys[w]], dtype=np.float64) for w in wire]) if len(
        {np.size(arrays[keys[w]]) for w in wire}) == 1 else None
    if cols is None:
        n = min(np.size(arrays[keys[w]]) for w in wire)
        cols = np.column_stack([np.asarray(arrays[keys[w]], dtype=np.float64)[:n] for w in wire])
    n = cols.shape[0]
    if t0 is None:
        t = arrays.get("time_s")
        t0 = float(np.asarray(t)[0]) if t is not None and np.size(t) else 0.0
    out = []
    for s in range(0, n, int(chunk_size)):
        e = min(n, s + int(chunk_size))
        out.append(Chunk(tuple(wire), units, fs, first_index + s, t0 + s / fs, cols[s:e], {"stream": "vibration"}))
    return out
