"""What a plant has that the paper's rotor does not: the confounders of the evaluation's case space.

    conf = draw_confounders(seed, index)       # Confounders of one case (its own generator)
    cfg = apply_supports(cfg, conf)             # flexible, anisotropic bearings (before the modal analysis)
    p1, p2 = probe_readings(y, z, conf)         # what probes mounted at conf's angles read
    geometry(conf)                              # the ProbeGeometry the monitor is told

Each case draws them from ``numpy.random.default_rng([seed, index, 7])``, a generator apart from the
one of the rotor and the fault (so the rotors, faults and clearances of a seed stay what they were):

* **supports** (probability 1/2 flexible): each bearing's vertical stiffness ``k_yy = f k_s`` with
  ``k_s = 48 E I / L^3`` the shaft's own stiffness at mid-span and ``f = 10^U(log 2, log 20)``, the
  horizontal ``k_zz = k_yy / a`` with anisotropy ``a = U(1, 4)`` (isotropic to 4:1, the pedestal softer
  horizontally, as plants' are), no bearing damping (the space's Rayleigh damping stays);
* **misalignment** (probability 1/5; needs flexible supports, so such a case has them): a parallel offset of
  the drive coupling, at a direction U(0, 360) deg, sized so that its 2X response at the disc is
  ``U(0.05, 0.5)`` of the 1X response of the same rotor (found from a run of the misalignment alone:
  the response is linear in the offset);
* **bow** (probability 1/5): a residual bow at the disc of ``U(0.2, 2)`` x the 1X response, at a phase
  U(0, 360) deg from the unbalance;
* **probe mounting** (probability 1/2 other than the simulator's): the two probes at (-45, 45),
  (45, -45), (90, 0) or (30, 120) deg from vertical (clockwise seen from the drive end), the shaft
  turning cw or ccw seen from the drive end; the monitor is told the geometry, as a plant configures it
  (``msgs_util.probes``).

Misalignment and bow are confounders, not faults: a healthy rotor with them is labelled healthy.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

__all__ = ["Confounders", "draw_confounders", "apply_supports", "with_misalignment_and_bow", "probe_readings",
           "geometry", "PROBE_MOUNTINGS", "CONFOUNDER_RANGES"]

PROBE_MOUNTINGS = ((-45.0, 45.0), (45.0, -45.0), (90.0, 0.0), (30.0, 120.0))
#: the drawn ranges (documented above and in docs/detector.md)
CONFOUNDER_RANGES = {"support_factor": (2.0, 20.0), "anisotropy": (1.0, 4.0), "misalignment_2x_1x": (0.05, 0.5),
                     "bow_1x": (0.2, 2.0)}


@dataclass(frozen=True)
class Confounders:
    """The plant-like conditions of one case (0 / None: absent)."""

    support_factor: float = 0.0        # k_yy / k_s; 0 = rigid bearings
    anisotropy: float = 1.0            # k_yy / k_zz
    misalignment_2x_1x: float = 0.0    # target 2X / 1X of the misalignment's response
    misalignment_deg: float = 0.0
    bow_1x: float = 0.0                # bow at the disc / 1X response
    bow_deg: float = 0.0
    probe_angles_deg: tuple = (0.0, 90.0)
    rotation: str = "cw"

    def as_dict(self) -> dict:
        d = asdict(self)
        d["probe_angles_deg"] = list(self.probe_angles_deg)
        return d

    @property
    def labels(self) -> list[str]:
        """The confounders present, by name (empty: none)."""
        out = []
        if self.support_factor > 0:
            out.append("anisotropic supports" if self.anisotropy >= 1.5 else "flexible supports")
        if self.misalignment_2x_1x > 0:
            out.append("misalignment")
        if self.bow_1x > 0:
            out.append("bow")
        if tuple(self.probe_angles_deg) != (0.0, 90.0) or self.rotation != "cw":
            out.append("probe mounting")
        return out


def draw_confounders(seed: int, index: int) -> Confounders:
    """The confounders of case ``index`` of ``seed`` (see the module notes)."""
    rng = np.random.default_rng([int(seed), int(index), 7])
    R = CONFOUNDER_RANGES
    flexible = rng.random() < 0.5
    f = float(10.0 ** rng.uniform(math.log10(R["support_factor"][0]), math.log10(R["support_factor"][1])))
    a = float(rng.uniform(*R["anisotropy"]))
    mis = rng.random() < 0.2
    m_ratio, m_deg = float(rng.uniform(*R["misalignment_2x_1x"])), float(rng.uniform(0.0, 360.0))
    bow = rng.random() < 0.2
    b_ratio, b_deg = float(rng.uniform(*R["bow_1x"])), float(rng.uniform(0.0, 360.0))
    other = rng.random() < 0.5
    mount = PROBE_MOUNTINGS[int(rng.integers(len(PROBE_MOUNTINGS)))]
    rot = "ccw" if rng.random() < 0.5 else "cw"
    flexible = flexible or mis
    return Confounders(support_factor=f if flexible else 0.0, anisotropy=a if flexible else 1.0,
                       misalignment_2x_1x=m_ratio if mis else 0.0, misalignment_deg=m_deg if mis else 0.0,
                       bow_1x=b_ratio if bow else 0.0, bow_deg=b_deg if bow else 0.0,
                       probe_angles_deg=tuple(mount) if other else (0.0, 90.0), rotation=rot if other else "cw")


def apply_supports(cfg, conf: Confounders):
    """``cfg`` on the case's bearings (rigid when ``support_factor`` is 0)."""
    if conf.support_factor <= 0:
        return cfg
    sh = cfg.shaft
    ks = 48.0 * sh.youngs_modulus_pa * (math.pi * sh.diameter_m ** 4 / 64.0) / sh.length_m ** 3
    kyy = conf.support_factor * ks
    return cfg.replace(**{"bearings.model": "flexible", "bearings.k_yy_n_m": kyy,
                          "bearings.k_zz_n_m": kyy / conf.anisotropy})


def _order_amplitude(y, z, angle_deg, k: int) -> float:
    """Amplitude of order k of the orbit (the larger semi-axis of its ellipse) over whole revolutions."""
    th = np.deg2rad(np.asarray(angle_deg, dtype=float))
    e = np.exp(-1j * k * th)
    q = (np.asarray(y) - np.mean(y)) + 1j * (np.asarray(z) - np.mean(z))
    fwd = abs(np.mean(q * e))
    bwd = abs(np.mean(np.conj(q) * e))
    return float(fwd + bwd)


def with_misalignment_and_bow(cfg, conf: Confounders, revolutions: int):
    """``cfg`` with the case's misalignment and bow, sized against the 1X response of ``cfg`` itself (a run
    of ``revolutions``); ``cfg`` unchanged without them."""
    from rotor_sim_node.model.simulate import run
    if conf.misalignment_2x_1x <= 0 and conf.bow_1x <= 0:
        return cfg
    free = run(cfg, revolutions=revolutions, model="reduced")
    a1 = _order_amplitude(free.lateral_y_m, free.lateral_z_m, free.shaft_angle_deg, 1)
    changes = {}
    if conf.misalignment_2x_1x > 0:
        d0 = 1e-6
        probe = cfg.replace(**{"unbalance.eccentricity_m": 0.0, "misalignment.parallel_m": d0,
                               "misalignment.direction_deg": conf.misalignment_deg})
        r = run(probe, revolutions=revolutions, model="reduced")
        a2 = _order_amplitude(r.lateral_y_m, r.lateral_z_m, r.shaft_angle_deg, 2)
        if a2 > 0 and a1 > 0:
            changes["misalignment.parallel_m"] = min(0.01, d0 * conf.misalignment_2x_1x * a1 / a2)
            changes["misalignment.direction_deg"] = conf.misalignment_deg
    if conf.bow_1x > 0 and a1 > 0:
        changes["bow.amplitude_m"] = min(1e-3, conf.bow_1x * a1)
        changes["bow.phase_deg"] = conf.bow_deg
    return cfg.replace(**changes) if changes else cfg


def geometry(conf: Confounders):
    """The probe geometry the monitor is told (msgs_util.probes.ProbeGeometry)."""
    from msgs_util.probes import ProbeGeometry
    return ProbeGeometry(tuple(conf.probe_angles_deg), conf.rotation)


def probe_readings(y, z, conf: Confounders):
    """What the case's two probes read of the rotor-frame motion ``(y, z)``: ``p_i = y cos a_i + s z sin a_i``
    (a_i clockwise from vertical seen from the drive end; s = +1 when the shaft turns cw there, so that z
    points right, -1 for ccw). The simulator's own geometry returns ``(y, z)`` themselves."""
    if tuple(conf.probe_angles_deg) == (0.0, 90.0) and conf.rotation == "cw":
        return y, z
    s = 1.0 if conf.rotation == "cw" else -1.0
    y, z = np.asarray(y, dtype=float), np.asarray(z, dtype=float)
    out = []
    for a in conf.probe_angles_deg:
        r = math.radians(a)
        out.append(y * math.cos(r) + s * z * math.sin(r))
    return out[0], out[1]
