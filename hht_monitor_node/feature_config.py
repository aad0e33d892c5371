"""The tunables of the feature extraction (:class:`FeatureConfig`), declared once (:mod:`.tunables`).

Their meaning and defaults are in docs/detector.md (the generated parameter table); the features
themselves are in :mod:`.features` (orders) and :mod:`.hht_features` (from the HHT).
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

from msgs_util.errors import fail

from .tunables import check_fields, tunable

__all__ = ["FeatureConfig", "HIGH_ORDER"]


#: lowest order of the lateral "high orders" (contact impulses; a crack's 2X and 3X lie below)
HIGH_ORDER = 4.0


@dataclass(frozen=True)
class FeatureConfig:
    """Tunables of the feature extraction (declared once: :mod:`.tunables`; defaults documented in
    docs/detector.md)."""

    tn_band: float = tunable(0.12, "half-width of the HHT band around the torsional natural frequency, as a "
                             "fraction of it", lo=0.0, hi=0.5, lo_open=True)
    max_order: float = tunable(40.0, "highest order analysed (also at most 0.4 fs / f_rot)", lo=4.0, hi=1000.0,
                               lo_open=True)
    mod_max_order: float = tunable(6.0, "highest modulating order searched (half orders 0.5X ... this)", lo=0.5,
                                   hi=50.0, lo_open=True)
    burst_min_order: float = tunable(3.5, "lateral burst band: lowest order", lo=1.0, hi=1000.0, lo_open=True)
    burst_max_order: float = tunable(15.0, "lateral burst band: highest order (above burst_min_order)", lo=1.0,
                                     hi=1000.0, lo_open=True)
    burst_factor: float = tunable(4.0, "a burst: smoothed band energy above this x its median", lo=1.0, hi=1e6,
                                  lo_open=True)
    burst_min_level: float = tunable(2e-3, "a burst: smoothed band energy above this x the 1X energy", lo=0.0,
                                     hi=1e6, lo_open=True)
    burst_smooth_deg: float = tunable(10.0, "smoothing of the burst-band energy", "shaft degrees", lo=0.0,
                                      hi=360.0, lo_open=True)
    burst_merge_deg: float = tunable(30.0, "bursts closer than this are merged", "shaft degrees", lo=0.0, hi=360.0,
                                     lo_open=True)
    if_bin_deg: float = tunable(10.0, "shaft-angle bin of the 1X instantaneous-frequency profile", "deg", lo=0.0,
                                hi=180.0, lo_open=True)
    #: no sensor resolves less (the simulator's uncracked rotor without rub twists by ~1e-19 rad, rounding)
    torsional_floor_rad: float = tunable(1e-12, "a torsional channel with an RMS below this is flat (lateral rules "
                                         "decide)", "rad", lo=0.0, hi=1.0, lo_open=True)
    floor_db: float = tunable(-80.0, "resolution of the order spectrum: every bin is taken to hold white noise of this "
                              "power relative to the channel's variance (a noise-free window, e.g. a simulation, is "
                              "analysed as if it had this noise)", "dB", lo=-200.0, hi=-20.0)
    order_snr_min: float = tunable(10.0, "an order (2X, 3X) counts in the ratio and orbit features only when its "
                                   "power stands above this x the noise floor", lo=1.0, hi=1e6)
    comb_min_order: float = tunable(8.0, "lowest order of the lateral contact comb (lat_comb_snr): above the few "
                                    "harmonics a smooth nonlinearity such as a breathing crack gives", lo=4.0,
                                    hi=100.0)
    ring_min_order: float = tunable(1.5, "lowest order of the ring-peak features (lat_ring_peak, tors_ring_peak: a "
                                    "free vibration between the synchronous lines)", lo=0.5, hi=100.0)
    comb_drop: int = tunable(2, "the comb features leave out this many strongest lines (one harmonic near a "
                             "resonance is not a comb)", "lines", lo=0, hi=20)

    def __post_init__(self):
        check_fields(self, "FeatureConfig.")
        if self.burst_max_order <= self.burst_min_order:
            fail("FeatureConfig.burst_max_order", self.burst_max_order,
                 f"a number > burst_min_order = {self.burst_min_order}")

    def as_dict(self) -> dict:
        return asdict(self)

    @property
    def floor_share(self) -> float:
        """:attr:`floor_db` as a power share per bin."""
        return 10.0 ** (self.floor_db / 10.0)
