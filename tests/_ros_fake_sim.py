"""rotor_sim_node with a fake stepper (sinusoids, no physics) for ROS tests of the adapter.

Run like the real node: ``python tests/_ros_fake_sim.py --ros-args -p ...``;
``ROTOR_HHT_FAKE_DELAY_S`` makes every ``next()`` sleep (to fall behind real time).
``FakeStream`` follows the streaming contract of ``rotor_sim_node.model.simulate.Stream``.
"""
from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


class FakeStream:
    """Stream(cfg, model) look-alike: 360 samples per revolution, a 1X orbit, a 2X twist."""

    def __init__(self, cfg, model=None):
        self.cfg = cfg
        self.model = model or "reduced"
        self.sample_index = 0
        self.time_s = 0.0
        self.angle_deg = 0.0
        self.speed_hz = cfg.speed_hz
        self.clearance_m = cfg.rub.clearance_m
        self.unbalance = (cfg.unbalance.eccentricity_m, cfg.unbalance.phase_deg)

    delay_s = float(os.environ.get("ROTOR_HHT_FAKE_DELAY_S", "0"))   # per next(): to fall behind

    def next(self, n: int) -> dict:
        if self.delay_s:
            time.sleep(self.delay_s)
        k = np.arange(n)
        fs = 360.0 * self.speed_hz
        t = self.time_s + k / fs
        ang = self.angle_deg + k * 1.0
        th = np.radians(ang + self.unbalance[1])
        amp = 1e4 * self.unbalance[0] * 1e-5
        y = amp * np.cos(th)
        out = {
            "sample_index": self.sample_index + k.astype(np.int64),
            "time_s": t,
            "shaft_angle_deg": ang,
            "lateral_y_m": y,
            "lateral_z_m": amp * np.sin(th),
            "torsional_rad": 1e-13 * np.sin(2 * th),      # below the monitor's torsional floor: flat
            "contact": np.abs(y) > self.clearance_m,
            "crack_open_fraction": 0.5 + 0.5 * np.cos(th),
        }
        self.sample_index += n
        self.time_s += n / fs
        self.angle_deg += n
        return out

    def set_speed(self, hz: float) -> None:
        self.speed_hz = float(hz)

    def set_clearance(self, m: float) -> None:
        self.clearance_m = float(m)

    def set_unbalance(self, eccentricity_m: float, phase_deg: float) -> None:
        self.unbalance = (float(eccentricity_m), float(phase_deg))


if __name__ == "__main__":
    from rotor_sim_node.node import main

    sys.exit(main(stream_factory=FakeStream))
