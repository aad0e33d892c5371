"""A real monitor window for message tests: 8 revolutions of a 1X + 2X orbit with noise through
the monitor pipeline (the torsional natural frequency given)."""
from __future__ import annotations

import numpy as np

from hht_monitor_node.pipeline import MonitorPipeline
from msgs_util.chunk import vibration_chunk

FS = 5270.4


def orbit_window():
    """``(the second WindowResult, its pipeline)``."""
    pipe = MonitorPipeline(torsional_hz=95.35)
    out = []
    for i in range(32):
        k = np.arange(i * 90, (i + 1) * 90, dtype=float)
        th = np.deg2rad(k)
        rng = np.random.default_rng(i)
        c = vibration_chunk(FS, i * 90, i * 90 / FS, shaft_angle=k,
                            lateral_y=1e-5 * np.cos(th) + 2e-6 * np.cos(2 * th) + 1e-8 * rng.standard_normal(90),
                            lateral_z=1e-5 * np.sin(th) + 1e-8 * rng.standard_normal(90),
                            torsional=1e-6 * np.cos(th) + 1e-9 * rng.standard_normal(90))
        out.extend(pipe.feed(c))
    assert len(out) == 2
    return out[-1], pipe
