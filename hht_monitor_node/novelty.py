"""Novelty of a window: how far its features lie from every class of the windows the score models were fitted on.

    nm = NoveltyModel.from_dict(data)          # one per channel mode (score_model.json, "novelty")
    r = nm.assess(features)                    # {"distance", "limit", "novel", "nearest", "farthest", ...}
    nm = fit_novelty(L, truth, names, floor)   # from the tuning windows' log10 features (rotor-hht tune-detector)

A score model forces every window into healthy / crack / rub / crack_rub; a window unlike all of
them (a fault the tuning space did not hold, a machine far from it) would be forced too. The
novelty measure says when not to trust the class:

* each feature ``x_i`` of the mode's score models becomes ``z_i = clip((log10 max(x_i, floor) - c_i) / s_i,
  lo_i, hi_i)``, the standardisation of the score models (clipped to the range the tuning windows
  spanned, so a value beyond what they held counts as the extreme they held: a noise-free
  simulation's ratios to its noise floor are not novel for being large);
* for each class ``k`` of the tuning windows the mean ``m_k`` and covariance ``S_k`` of ``z``
  (ridge ``RIDGE`` added: some features are constant within a class, e.g. no bursts in a healthy
  rotor), and the squared Mahalanobis distance ``d_k^2 = (z - m_k)^T (S_k + RIDGE I)^-1 (z - m_k)``;
* the window's **novelty distance** is ``d = min_k d_k`` (the nearest class), its **limit** the
  ``QUANTILE`` (99.9 %) quantile of ``d`` over the tuning windows themselves, so that one tuning
  window in a thousand is novel; a window is novel when ``d > factor x limit``
  (``DetectorConfig.novelty_factor``). The combination matters, not only each value: a 2X that
  is a straight line (no whirl) with no contact comb is far from the crack class (whose 2X whirls)
  and from the rub classes (which have a comb).

``farthest`` names the feature that adds most to the distance from the nearest class (its
standardised value and that class' mean), the reason given with an ``unknown`` decision.

The clipping hides one kind of novelty: an order far larger than any the tuning windows held (a
coupling misalignment whose 2X is seven times the 1X, where the space's reach half of it) would
count as the most crack-like 2X the models know. So the **order ratios** (``RANGE_FEATURES``: the
2X and 3X amplitude, major-axis and whirl ratios to the 1X, properties of the motion, not of the
noise floor, which a noise-free window legitimately drives far beyond the tuning range) are also
checked unclipped: a window where one exceeds ``RANGE_FACTOR`` (2) times the largest value the
tuning windows held is novel too (``beyond``: the feature, its value, the largest fitted on).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from msgs_util.errors import fail

__all__ = ["RIDGE", "QUANTILE", "RANGE_FEATURES", "RANGE_FACTOR", "NoveltyModel", "fit_novelty", "novelty_from_dict"]

#: ridge added to each class covariance (z units squared)
RIDGE = 0.05
#: the limit is this quantile of the tuning windows' own novelty distance
QUANTILE = 0.999
#: order ratios checked unclipped against the largest value of the tuning windows
RANGE_FEATURES = ("lat_2x_1x", "lat_3x_1x", "lat_2x_major", "lat_3x_major", "lat_2x_whirl", "lat_3x_whirl")
#: a window is novel where one of them exceeds this x that largest value
RANGE_FACTOR = 2.0


@dataclass(frozen=True)
class NoveltyModel:
    """Class-conditional Gaussian model of the standardised features of one channel mode."""

    features: tuple
    center: tuple
    scale: tuple
    z_min: tuple
    z_max: tuple
    floor: float
    classes: dict            # {class: {"mean": [...], "precision": [[...]]}}
    limit: float

    def __post_init__(self):
        n = len(self.features)
        for name in ("center", "scale", "z_min", "z_max"):
            if len(getattr(self, name)) != n:
                fail(f"NoveltyModel.{name}", getattr(self, name), f"{n} numbers, one per feature")
        if not self.classes:
            fail("NoveltyModel.classes", self.classes, "at least one class")
        if not (math.isfinite(self.limit) and self.limit > 0):
            fail("NoveltyModel.limit", self.limit, "a finite number > 0")
        cls = {}
        for k, v in self.classes.items():
            m = np.asarray(v["mean"], dtype=float)
            p = np.asarray(v["precision"], dtype=float)
            if m.shape != (n,) or p.shape != (n, n) or not (np.all(np.isfinite(m)) and np.all(np.isfinite(p))):
                fail(f"NoveltyModel.classes[{k!r}]", "arrays of other shapes", f"a mean of {n} and a {n}x{n} precision")
            cls[k] = (m, p)
        object.__setattr__(self, "_cls", cls)
        # the largest value of each order ratio the tuning windows held (z_max back in the feature's units)
        object.__setattr__(self, "_highest", {k: 10.0 ** (self.center[i] + self.scale[i] * self.z_max[i])
                                              for i, k in enumerate(self.features) if k in RANGE_FEATURES})

    def z(self, features: dict) -> np.ndarray:
        v = np.array([float(features[k]) for k in self.features])
        z = (np.log10(np.maximum(v, self.floor)) - np.asarray(self.center)) / np.asarray(self.scale)
        return np.minimum(np.maximum(z, np.asarray(self.z_min)), np.asarray(self.z_max))

    def beyond(self, features: dict) -> dict | None:
        """The order ratio farthest beyond ``RANGE_FACTOR`` x the largest value fitted on, or None."""
        worst, out = 1.0, None
        for k, hi in self._highest.items():
            over = float(features[k]) / (RANGE_FACTOR * hi)
            if over > worst:
                worst, out = over, {"feature": k, "value": round(float(features[k]), 6), "highest": round(hi, 6)}
        return out

    def assess(self, features: dict, factor: float = 1.0) -> dict:
        """The window's novelty distance, its limit, the nearest class and the feature farthest from it; and the
        order ratio beyond the range fitted on (``beyond``), if any."""
        z = self.z(features)
        best, nearest, contrib = math.inf, "", None
        for k, (m, p) in self._cls.items():
            d = z - m
            q = p @ d
            d2 = float(d @ q)
            if d2 < best:
                best, nearest, contrib = d2, k, d * q
        dist = math.sqrt(max(best, 0.0))
        i = int(np.argmax(contrib))
        m = self._cls[nearest][0]
        far = self.beyond(features)
        novel = bool(factor > 0 and (dist > factor * self.limit or far is not None))
        return {"distance": round(dist, 3), "limit": round(factor * self.limit, 3), "novel": novel,
                "nearest": nearest, "farthest": self.features[i], "farthest_z": round(float(z[i]), 2),
                "nearest_mean_z": round(float(m[i]), 2), "beyond": far}

    def as_dict(self) -> dict:
        return {"features": list(self.features), "center": list(self.center), "scale": list(self.scale),
                "z_min": list(self.z_min), "z_max": list(self.z_max), "floor": self.floor,
                "classes": {k: {"mean": [round(float(x), 8) for x in m],
                                "precision": [[round(float(x), 8) for x in row] for row in p]}
                            for k, (m, p) in self._cls.items()},
                "limit": round(self.limit, 6)}


def novelty_from_dict(data: dict) -> dict:
    """``{mode: NoveltyModel}`` from its JSON form (score_model.json's ``novelty``)."""
    if not isinstance(data, dict):
        fail("novelty", data, "a mapping mode -> novelty model")
    out = {}
    for mode, d in data.items():
        if isinstance(d, NoveltyModel):
            out[mode] = d
            continue
        out[mode] = NoveltyModel(features=tuple(d["features"]), center=tuple(d["center"]), scale=tuple(d["scale"]),
                                 z_min=tuple(d["z_min"]), z_max=tuple(d["z_max"]), floor=float(d["floor"]),
                                 classes=d["classes"], limit=float(d["limit"]))
    return out


def fit_novelty(Z: np.ndarray, truth: list, names, center, scale, floor: float) -> NoveltyModel:
    """The :class:`NoveltyModel` of the tuning windows' standardised (not yet clipped) features ``Z``
    (rows: windows) with class labels ``truth``."""
    Z = np.asarray(Z, dtype=float)
    lo, hi = Z.min(axis=0), Z.max(axis=0)
    Zc = np.minimum(np.maximum(Z, lo), hi)
    n = Z.shape[1]
    classes, d2 = {}, np.full(Z.shape[0], np.inf)
    labels = np.asarray(truth)
    for k in sorted(set(truth)):
        rows = Zc[labels == k]
        if rows.shape[0] < n + 2:
            continue
        m = rows.mean(axis=0)
        S = np.cov(rows, rowvar=False) + RIDGE * np.eye(n)
        p = np.linalg.inv(S)
        p = 0.5 * (p + p.T)
        classes[k] = {"mean": m.tolist(), "precision": p.tolist()}
        d = Zc - m
        d2 = np.minimum(d2, np.einsum("ij,jk,ik->i", d, p, d))
    limit = float(np.quantile(np.sqrt(d2), QUANTILE))
    return NoveltyModel(features=tuple(names), center=tuple(float(x) for x in center),
                        scale=tuple(float(x) for x in scale), z_min=tuple(float(x) for x in lo),
                        z_max=tuple(float(x) for x in hi), floor=float(floor), classes=classes, limit=limit)
