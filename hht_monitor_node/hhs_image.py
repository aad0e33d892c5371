"""The window's Hilbert-Huang spectrum as an image: ``/hht_monitor/hhs`` (``sensor_msgs/Image``, rgb8).

    rgb = hhs_rgb(result.hhs, colormap="viridis", dynamic_range_db=60.0)     # (n_freq, n_time, 3) uint8
    fields = hhs_image_fields(result, stamp_ns)                              # the Image message's fields
"""
from __future__ import annotations

import math

import numpy as np

from .messages import header_fields

__all__ = ["hhs_rgb", "hhs_image_fields"]

_LUTS: dict[str, np.ndarray] = {}


def _lut(colormap: str) -> np.ndarray:
    lut = _LUTS.get(colormap)
    if lut is None:
        from matplotlib import colormaps  # the colormap only (no figure, no backend)

        try:
            cmap = colormaps[colormap]
        except KeyError:
            raise ValueError(f"colormap = {colormap!r} is invalid: allowed a matplotlib colormap name "
                             "such as 'viridis', 'inferno', 'jet'") from None
        lut = _LUTS[colormap] = np.round(cmap(np.linspace(0.0, 1.0, 256))[:, :3] * 255.0).astype(np.uint8)
    return lut


def hhs_rgb(hhs: np.ndarray, *, colormap: str = "viridis", dynamic_range_db: float = 60.0) -> np.ndarray:
    """Colour-mapped HHS: ``(n_freq, n_time, 3)`` uint8, top row = highest frequency.

    ``hhs`` is ``[time bin, freq bin]`` (as in WindowResult). Colour = ``colormap`` of
    ``10 log10(E / E_max)`` from ``-dynamic_range_db`` (bottom of the map) to 0 dB;
    zero energy is black."""
    if not (isinstance(dynamic_range_db, (int, float)) and math.isfinite(dynamic_range_db) and dynamic_range_db > 0):
        raise ValueError(f"dynamic_range_db = {dynamic_range_db!r} is invalid: allowed a finite number > 0")
    e = np.asarray(hhs, dtype=np.float64)
    if e.ndim != 2:
        raise ValueError(f"hhs shape {e.shape} is invalid: allowed a 2-D [time bin, freq bin] array")
    img = np.ascontiguousarray(e.T[::-1])                 # rows = frequency, high at the top
    img = np.where(np.isfinite(img) & (img > 0), img, 0.0)
    peak = float(img.max()) if img.size else 0.0
    lut = _lut(colormap)
    out = np.zeros(img.shape + (3,), dtype=np.uint8)
    if peak > 0:
        pos = img > 0
        db = np.full(img.shape, -np.inf)
        db[pos] = 10.0 * np.log10(img[pos] / peak)
        x = np.clip((db + dynamic_range_db) / dynamic_range_db, 0.0, 1.0)
        out[pos] = lut[np.round(x[pos] * 255.0).astype(np.intp)]
    return out


def hhs_image_fields(result, stamp_ns: int, *, frame_id: str = "hht_monitor_hhs", colormap: str = "viridis",
                     dynamic_range_db: float = 60.0) -> dict:
    """``sensor_msgs/Image`` fields (rgb8) of the window's HHS (see :func:`hhs_rgb`)."""
    rgb = hhs_rgb(result.hhs, colormap=colormap, dynamic_range_db=dynamic_range_db)
    h, w = rgb.shape[:2]
    return {"header": header_fields(stamp_ns, frame_id), "height": int(h), "width": int(w), "encoding": "rgb8",
            "is_bigendian": 0, "step": int(3 * w), "data": rgb.tobytes()}
