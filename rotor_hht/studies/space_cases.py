"""The labelled case space of the detector evaluation: many rotors, speeds, faults, clearances, noise.

    cases = make_space_cases(1000, seed=2)          # SpaceCase list, classes drawn in turn
    sim = simulate_space_case(cases[5])             # noise-free windows, contact truth, the rotor's modes
    noisy = with_noise(sim, 30.0)                   # the same windows at 30 dB SNR per channel

Each case draws, from its own generator ``numpy.random.default_rng([seed, index])``
(so a case does not depend on how many others are drawn or where it runs):

* the rotor: shaft length U(0.5, 0.9) m, diameter U(20, 30) mm, disc mass U(3, 10) kg
  (a thin steel disc of the paper's radius 0.09 m: I_p = m R^2 / 2, I_d = m R^2 / 4, which
  gives the paper's 24.28e-3 and 12.14e-3 kg m^2 at 6 kg); disc at mid-span, 14 elements;
* its first bending critical f_c and first torsional f_t from the modal analysis of the
  uncracked rotor at standstill (:func:`rotor_sim_node.model.modal.natural_frequencies`);
  Rayleigh damping 2 % at f_c and f_t of *this* rotor, lateral and torsional alike (not the paper
  preset's 3.3 % / 2 %: the space spans rotors, not the paper's rub regimes);
* speed U(0.2, 0.45) x f_c;
* crack: none, or a breathing crack of depth a/d U(0.1, 0.45) next to the disc;
* unbalance: the paper's eccentricity 1.0597e-5 m x 10^U(log 0.3, log 3) (0.3x-3x);
* clearance: ``excursion + margin x half_orbit`` around the radial excursion of the disc
  from the stator centre (on the bearing line) in a rub-free run of the same case, with
  margin in -[0.02, 1.5] for a case drawn to rub (from a graze to heavy contact) and
  +[0.02, 0.5] for one drawn not to; a rub whose integration diverges (the disc pressed into
  the stator beyond what the contact model holds, as soft supports' sag can do) is run again
  with half the interference, up to three times (``rub_margin_used`` in the record);
* classes drawn in turn (healthy, crack, rub, crack_rub, ...);
* what plants have (:mod:`.space_confounders`, a generator of its own): flexible bearings isotropic
  to 4:1 anisotropic, a coupling misalignment (2X), a residual bow (1X), probes mounted at other
  angles and shafts turning the other way. The speed ratio is of the first critical of the rotor *on
  its supports*. ``make_space_cases(..., confounders=False)`` draws the space without them.

The simulation is the reduced model; the warm-up lasts ``5`` time constants of the
least damped bending mode, ``5 x speed_ratio / (2 pi zeta)`` revolutions (at least 8),
then ``guard`` revolutions are kept to see contact just before a window, then the
windows. **Labels come from the simulation**: rub if the disc touched the stator in the
window (``contact``), crack if the case has a crack. The rotor's modal frequencies are
kept as metadata; they are never handed to the monitor.

Measurement noise (:func:`with_noise`): white Gaussian per channel at the given SNR
relative to the channel's dynamic (mean-removed) RMS over the analysed windows, from
``default_rng([seed, index, round(10 x snr)])``. A channel without any signal (the torsion
of an uncracked rotor without rub is zero to rounding, ~1e-19 rad) gets the noise of a
sensor that sees nothing: white noise at the SNR relative to the lateral RMS expressed as
a rotation of the disc rim (lateral RMS / disc radius). Its level is immaterial to the
monitor, whose features are ratios within a channel, but it must not be a clean tone of
rounding errors.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from .space_confounders import Confounders, apply_supports, draw_confounders, probe_readings, with_misalignment_and_bow

__all__ = ["SpaceCase", "make_space_cases", "rotor_config", "simulate_space_case", "with_noise", "add_noise",
           "label_of", "noisy_channels", "KINDS", "RANGES", "SNR_LEVELS_DB", "PAPER_ECCENTRICITY_M", "DISC_RADIUS_M",
           "warmup_revolutions"]

KINDS = ("healthy", "crack", "rub", "crack_rub")
PAPER_ECCENTRICITY_M = 1.0597e-5
DISC_RADIUS_M = 0.09
SNR_LEVELS_DB = (40.0, 30.0, 20.0)
DAMPING_RATIO = 0.02
#: a torsional RMS below this fraction of the lateral RMS / disc radius is no signal (rounding)
SILENT_CHANNEL = 1e-9
#: the drawn ranges (documented in docs/detector.md)
RANGES = {"length_m": (0.5, 0.9), "diameter_m": (0.020, 0.030), "disc_mass_kg": (3.0, 10.0),
          "speed_ratio": (0.2, 0.45), "crack_depth": (0.1, 0.45), "unbalance_factor": (0.3, 3.0),
          "rub_margin": (0.02, 1.5), "free_margin": (0.02, 0.5)}


def _check_int(value, name: str, lo: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < lo:
        raise ValueError(f"{name} = {value!r} is invalid: allowed an integer >= {lo}")
    return int(value)


@dataclass(frozen=True)
class SpaceCase:
    """One point of the space (what is simulated; the labels come from the simulation)."""

    index: int
    seed: int
    design: str                  # the class the case was drawn for (not its label)
    length_m: float
    diameter_m: float
    disc_mass_kg: float
    speed_ratio: float           # of the rotor's first bending critical speed
    crack_depth: float           # a/d; 0 = no crack
    unbalance_factor: float      # x the paper's eccentricity
    rub_margin: float            # clearance = excursion + rub_margin x half orbit (< 0: drawn to rub)
    confounders: Confounders = field(default_factory=Confounders)     # supports, misalignment, bow, probes

    def as_dict(self) -> dict:
        d = asdict(self)
        d["confounders"] = self.confounders.as_dict()
        return d


def make_space_cases(n_cases: int, seed: int, confounders: bool = True) -> list[SpaceCase]:
    """The first ``n_cases`` cases of the space for ``seed`` (``confounders``: with what plants have)."""
    n_cases = _check_int(n_cases, "n_cases", 1)
    seed = _check_int(seed, "seed", 0)
    R = RANGES
    out = []
    for i in range(n_cases):
        rng = np.random.default_rng([seed, i])
        design = KINDS[i % 4]
        length = float(rng.uniform(*R["length_m"]))
        diam = float(rng.uniform(*R["diameter_m"]))
        mass = float(rng.uniform(*R["disc_mass_kg"]))
        ratio = float(rng.uniform(*R["speed_ratio"]))
        depth = float(rng.uniform(*R["crack_depth"]))
        unb = float(10.0 ** rng.uniform(math.log10(R["unbalance_factor"][0]), math.log10(R["unbalance_factor"][1])))
        m_rub = float(rng.uniform(*R["rub_margin"]))
        m_free = float(rng.uniform(*R["free_margin"]))
        out.append(SpaceCase(index=i, seed=seed, design=design, length_m=length, diameter_m=diam,
                             disc_mass_kg=mass, speed_ratio=ratio,
                             crack_depth=depth if "crack" in design else 0.0, unbalance_factor=unb,
                             rub_margin=-m_rub if "rub" in design else m_free,
                             confounders=draw_confounders(seed, i) if confounders else Confounders()))
    return out


def warmup_revolutions(speed_ratio: float, zeta: float = DAMPING_RATIO, time_constants: float = 5.0) -> float:
    """Revolutions for ``time_constants`` decay times ``1 / (zeta w_c)`` of the first bending mode
    at ``speed_ratio = f_rot / f_c``: ``time_constants x speed_ratio / (2 pi zeta)``, at least 8."""
    return float(max(8, math.ceil(time_constants * speed_ratio / (2.0 * math.pi * zeta))))


def _rotor(case: SpaceCase):
    from rotor_sim_node.model.config import preset
    m, r = case.disc_mass_kg, DISC_RADIUS_M
    return apply_supports(preset("paper", "healthy").replace(**{
        "shaft.length_m": case.length_m, "shaft.diameter_m": case.diameter_m, "disc.mass_kg": m,
        "disc.radius_m": r, "disc.polar_inertia_kg_m2": m * r * r / 2.0,
        "disc.diametral_inertia_kg_m2": m * r * r / 4.0, "rub.offset_y_m": 0.0, "rub.offset_z_m": 0.0}),
        case.confounders)


def rotor_config(case: SpaceCase):
    """``(cfg, critical_hz, torsional_hz)``: the case's rub-free configuration (reduced model, its own
    warm-up) and the first bending and torsional natural frequencies of the uncracked rotor."""
    from rotor_sim_node.model.modal import natural_frequencies
    base = _rotor(case)
    nf = natural_frequencies(base, speed_hz=0.0)
    f_c = float(min(nf["forward"] + nf["backward"]))
    f_t = float(nf["torsional"][0])
    changes = {"speed_hz": case.speed_ratio * f_c, "damping.ratio": DAMPING_RATIO,
               "damping.torsional_ratio": DAMPING_RATIO, "damping.form": "rayleigh", "damping.f1_hz": f_c,
               "damping.f2_hz": f_t, "unbalance.eccentricity_m": PAPER_ECCENTRICITY_M * case.unbalance_factor,
               "integration.model": "reduced",
               "integration.warmup_revolutions": warmup_revolutions(case.speed_ratio),
               "crack.enabled": case.crack_depth > 0.0, "rub.enabled": False}
    if case.crack_depth > 0.0:
        changes["crack.depth_ratio"] = case.crack_depth
    return base.replace(**changes), f_c, f_t


def label_of(crack: bool, rub: bool) -> str:
    return "crack_rub" if crack and rub else "crack" if crack else "rub" if rub else "healthy"


def simulate_space_case(case: SpaceCase, *, windows: int = 2, revolutions: int = 4, guard: int = 3) -> dict:
    """Simulate one case: a rub-free run for the excursion, then the run with the stator.

    Returns a dict: ``case``, ``cfg``, ``critical_hz``, ``torsional_hz`` (metadata), ``speed_hz``,
    ``fs``, ``clearance_m``, ``excursion_m``, the noise-free analysed channels ``shaft_angle_deg``
    (from 0), ``lateral_y_m``, ``lateral_z_m``, ``torsional_rad``, ``contact`` (per sample), and per
    window ``contact_fraction``, ``contact_before`` (contact in the ``guard`` revolutions before
    it) and ``truth``.
    """
    from rotor_sim_node.model.newmark import SimulationDiverged
    from rotor_sim_node.model.simulate import run
    windows = _check_int(windows, "windows", 1)
    base, f_c, f_t = rotor_config(case)
    n_rev = revolutions * windows
    base = with_misalignment_and_bow(base, case.confounders, n_rev)
    free = run(base, revolutions=n_rev, model="reduced")
    er = np.hypot(free.lateral_y_m - base.rub.offset_y_m, free.lateral_z_m - base.rub.offset_z_m)
    excursion = float(er.max())
    half_orbit = 0.5 * float(er.max() - er.min())
    warm = base.integration.warmup_revolutions
    margin = case.rub_margin
    for attempt in range(4):
        clearance = excursion + margin * half_orbit
        cfg = base.replace(**{"rub.enabled": True, "rub.clearance_m": clearance,
                              "integration.warmup_revolutions": float(max(0.0, warm - guard))})
        try:
            res = run(cfg, revolutions=n_rev + guard, model="reduced")
            break
        except SimulationDiverged:
            # the disc pressed into the stator beyond what the contact model holds (soft supports sag
            # more): the case is run again with half the interference, and the record says so
            if attempt == 3 or margin >= 0:
                raise
            margin *= 0.5
    g = 360 * guard
    win = 360 * revolutions
    contact = res.contact
    out = {"case": case, "cfg": cfg, "critical_hz": f_c, "torsional_hz": f_t, "speed_hz": float(cfg.speed_hz),
           "fs": float(res.sample_rate_hz), "clearance_m": clearance, "excursion_m": excursion,
           "half_orbit_m": half_orbit, "rub_margin_used": margin, "revolutions": revolutions, "windows": windows,
           "shaft_angle_deg": res.shaft_angle_deg[g:] - res.shaft_angle_deg[g],
           "contact": contact[g:].copy()}
    for ch in ("lateral_y_m", "lateral_z_m", "torsional_rad"):
        out[ch] = getattr(res, ch)[g:].copy()
    # what the case's probes read (the rotor frame turned into their mounting; the monitor is told it)
    out["lateral_y_m"], out["lateral_z_m"] = probe_readings(out["lateral_y_m"], out["lateral_z_m"], case.confounders)
    out["contact_fraction"] = [float(contact[g + w * win:g + (w + 1) * win].mean()) for w in range(windows)]
    out["contact_before"] = [bool(contact[g + w * win - g:g + w * win].any()) if g else False
                             for w in range(windows)]
    crack = case.crack_depth > 0.0
    out["truth"] = [label_of(crack, c > 0.0) for c in out["contact_fraction"]]
    return out


def add_noise(x: np.ndarray, snr_db: float, rng: np.random.Generator) -> np.ndarray:
    """``x`` plus white Gaussian noise at ``snr_db`` relative to the RMS of ``x - mean(x)``."""
    x = np.asarray(x, dtype=np.float64)
    s = float(np.std(x))
    return x + rng.standard_normal(x.size) * (s * 10.0 ** (-snr_db / 20.0))


def noisy_channels(arrays: dict, snr_db: float, rng: np.random.Generator) -> dict:
    """``lateral_y_m``, ``lateral_z_m``, ``torsional_rad`` of ``arrays`` with measurement noise at ``snr_db``
    (see the module notes: a torsional channel without signal becomes white noise)."""
    out = {ch: add_noise(arrays[ch], snr_db, rng) for ch in ("lateral_y_m", "lateral_z_m", "torsional_rad")}
    lat = math.sqrt(0.5 * (float(np.var(arrays["lateral_y_m"])) + float(np.var(arrays["lateral_z_m"]))))
    ref = lat / DISC_RADIUS_M
    if float(np.std(arrays["torsional_rad"])) < SILENT_CHANNEL * ref:
        out["torsional_rad"] = rng.standard_normal(np.size(arrays["torsional_rad"])) * (ref * 10.0 ** (-snr_db / 20.0))
    return out


def with_noise(sim: dict, snr_db: float) -> dict:
    """The simulated channels with measurement noise at ``snr_db`` (a new dict; the angle stays exact)."""
    if isinstance(snr_db, bool) or not isinstance(snr_db, (int, float)) or not math.isfinite(snr_db):
        raise ValueError(f"snr_db = {snr_db!r} is invalid: allowed a finite SNR in dB")
    c = sim["case"]
    rng = np.random.default_rng([c.seed, c.index, int(round(10 * snr_db)) + 10_000])
    out = dict(sim)
    out.update(noisy_channels(sim, snr_db, rng))
    out["snr_db"] = float(snr_db)
    return out
