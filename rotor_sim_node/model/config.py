"""Typed, validated configuration of the rotor model (frozen dataclasses).

One :class:`RotorConfig` holds everything a simulation needs. Every field is
checked in ``__post_init__``; a bad value raises :class:`ConfigError` naming the
field, the value and what is allowed. ``from_dict`` rejects unknown keys, so a
typo in a YAML file is an error, never silently ignored.

The ``paper`` preset holds the parameters of Patel & Darpe (2009), see
``shared/spec/paper-case.md``; :func:`preset` returns it for one of the four
cases ``healthy``, ``crack``, ``rub``, ``crack_rub``.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field, fields, is_dataclass
from typing import Any, Mapping

__all__ = [
    "ConfigError", "Shaft", "Disc", "Bearings", "Damping", "Gravity", "Unbalance",
    "Crack", "Rub", "Integration", "RotorConfig", "CASES", "PRESETS", "preset",
    "from_dict", "to_dict", "load_yaml", "dump_yaml",
]


class ConfigError(ValueError):
    """An invalid configuration value: names the field, the value and the allowed range."""


def _fail(name: str, value: Any, allowed: str) -> None:
    raise ConfigError(f"{name} = {value!r} is invalid: allowed {allowed}")


def _num(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        _fail(name, value, "a real number")
    v = float(value)
    if not math.isfinite(v):
        _fail(name, value, "a finite number")
    return v


def _positive(name: str, value: Any) -> None:
    if _num(name, value) <= 0.0:
        _fail(name, value, "a finite number > 0")


def _nonneg(name: str, value: Any) -> None:
    if _num(name, value) < 0.0:
        _fail(name, value, "a finite number >= 0")


def _between(name: str, value: Any, lo: float, hi: float, lo_open=False, hi_open=False) -> None:
    v = _num(name, value)
    bad = (v <= lo if lo_open else v < lo) or (v >= hi if hi_open else v > hi)
    if bad:
        _fail(name, value, f"{'(' if lo_open else '['}{lo}, {hi}{')' if hi_open else ']'}")


def _int(name: str, value: Any, lo: int, hi: int | None = None) -> None:
    if isinstance(value, bool) or not isinstance(value, int):
        _fail(name, value, "an integer")
    if value < lo or (hi is not None and value > hi):
        _fail(name, value, f"an integer in [{lo}, {hi if hi is not None else 'inf'}]")


def _choice(name: str, value: Any, options: tuple) -> None:
    if value not in options:
        _fail(name, value, "one of " + ", ".join(repr(o) for o in options))


@dataclass(frozen=True)
class Shaft:
    """Uniform circular steel shaft, meshed into equal Timoshenko elements."""

    length_m: float = 0.7
    diameter_m: float = 0.025
    n_elements: int = 14
    youngs_modulus_pa: float = 2.08e11   # spec §5: reproduces 43.92 / 95.5 Hz
    poisson_ratio: float = 0.3
    density_kg_m3: float = 7850.0
    # Timoshenko shear coefficient kappa; 0 means Hutchinson/Cowper 6(1+nu)/(7+6nu) (spec §3).
    shear_coefficient: float = 0.0

    def __post_init__(self):
        for n in ("length_m", "diameter_m", "youngs_modulus_pa", "density_kg_m3"):
            _positive(f"shaft.{n}", getattr(self, n))
        _int("shaft.n_elements", self.n_elements, 2, 400)
        _between("shaft.poisson_ratio", self.poisson_ratio, 0.0, 0.5, lo_open=True, hi_open=True)
        _between("shaft.shear_coefficient", self.shear_coefficient, 0.0, 1.0, hi_open=False)

    @property
    def kappa(self) -> float:
        nu = self.poisson_ratio
        return self.shear_coefficient or 6.0 * (1.0 + nu) / (7.0 + 6.0 * nu)


@dataclass(frozen=True)
class Disc:
    """Rigid disc lumped at one node (0-based node index)."""

    node: int = 7
    mass_kg: float = 6.0
    diametral_inertia_kg_m2: float = 12.14e-3
    polar_inertia_kg_m2: float = 24.28e-3
    radius_m: float = 0.09

    def __post_init__(self):
        _int("disc.node", self.node, 0)
        for n in ("mass_kg", "diametral_inertia_kg_m2", "polar_inertia_kg_m2", "radius_m"):
            _positive(f"disc.{n}", getattr(self, n))


RESTRAINTS = ("drive", "both", "none")


@dataclass(frozen=True)
class Bearings:
    """Rigid pinned bearings at both shaft ends (v = w = 0; rotations free).

    ``axial`` and ``torsional`` say where u and theta_x are held: at the drive end
    (node 0), at both ends, or nowhere (a free-free mode then appears at 0 Hz;
    only allowed for modal analysis).
    """

    axial: str = "drive"
    torsional: str = "drive"

    def __post_init__(self):
        _choice("bearings.axial", self.axial, RESTRAINTS)
        _choice("bearings.torsional", self.torsional, RESTRAINTS)


DAMPING_FORMS = ("rayleigh", "modal")


@dataclass(frozen=True)
class Damping:
    """Structural damping of the shaft, of one of two forms (``form``), with one ratio for the
    lateral (bending) and axial motion, ``ratio``, and one for the torsional motion,
    ``torsional_ratio`` (the linear rotor does not couple torsion with the rest: M, K and Gt
    have no torsion/lateral terms, so C may treat the two families apart).

    * ``rayleigh``: C = a M + b K on each family, (a, b) giving the family's ratio at the two
      frequencies ``f1_hz`` and ``f2_hz`` (less in between, more outside).
    * ``modal``: every undamped, non-rotating mode of (K, M) gets its family's ratio,
      C = M Phi diag(2 zeta_i w_i) Phi^T M with Phi^T M Phi = I (e.g. Friswell et al.
      2010, §3.6); ``f1_hz``, ``f2_hz`` are then unused. C is dense: the full-order
      model then takes its dense Newmark path (slower; the reduced model is unaffected).

    The paper gives no damping. Default: Rayleigh at the first bending (43.9 Hz) and the
    first torsional (95.4 Hz) natural frequencies, lateral zeta = 0.35 %: a lightly
    damped steel rotor on rigid bearings (no bearing damping; material and joint damping
    only, typically 0.1-1 %). It is the damping at which the paper's rub case is period-2
    with 1/2X above 5 % of 1X (issue 13; maps in docs/rub_regime.md): at 1-3 % the rub
    case is period-1 or non-periodic at almost every stator offset. Torsional zeta = 2 %
    (the drive and coupling damp the torsional mode), so that the torsional ring after a
    rub contact decays before the next one as the paper describes: it loses 45 % of its
    amplitude per revolution at 14.64 Hz (13 % at 0.35 %). Torsion does not act back on
    the lateral rub motion (friction opposes the surface speed w R + v_t, v_t lateral),
    so ``torsional_ratio`` leaves the rub case's period unchanged. Ratio 0 = undamped.
    """

    ratio: float = 0.0035
    torsional_ratio: float = 0.02
    f1_hz: float = 43.9
    f2_hz: float = 95.4
    form: str = "rayleigh"

    def __post_init__(self):
        _between("damping.ratio", self.ratio, 0.0, 1.0)
        _between("damping.torsional_ratio", self.torsional_ratio, 0.0, 1.0)
        _choice("damping.form", self.form, DAMPING_FORMS)
        _positive("damping.f1_hz", self.f1_hz)
        _positive("damping.f2_hz", self.f2_hz)
        if self.f2_hz == self.f1_hz:
            _fail("damping.f2_hz", self.f2_hz, "a value different from damping.f1_hz")

    def coefficients(self, ratio: float | None = None) -> tuple[float, float]:
        """(a, b) of C = aM + bK with the ratio zeta (default ``ratio``) at f1 and f2."""
        w1, w2 = 2 * math.pi * self.f1_hz, 2 * math.pi * self.f2_hz
        z = self.ratio if ratio is None else ratio
        return 2 * z * w1 * w2 / (w1 + w2), 2 * z / (w1 + w2)


@dataclass(frozen=True)
class Gravity:
    """Gravity along -y (y vertical, up). ``model``: off, disc (disc weight only), full."""

    model: str = "disc"
    g_m_s2: float = 9.81

    def __post_init__(self):
        _choice("gravity.model", self.model, ("off", "disc", "full"))
        _positive("gravity.g_m_s2", self.g_m_s2)


@dataclass(frozen=True)
class Unbalance:
    """Mass unbalance at the disc: F_y = m e w^2 cos(wt + phase), F_z = m e w^2 sin(wt + phase)."""

    eccentricity_m: float = 1.0597e-5
    phase_deg: float = 0.0

    def __post_init__(self):
        _nonneg("unbalance.eccentricity_m", self.eccentricity_m)
        _num("unbalance.phase_deg", self.phase_deg)


@dataclass(frozen=True)
class Crack:
    """Breathing transverse crack (spec §1-2). ``element`` is 0-based; -1 = the element left of the disc."""

    enabled: bool = False
    depth_ratio: float = 0.3
    element: int = -1
    position: float = 0.5            # crack position inside its element, 0..1 from node 1
    orientation_deg: float = 0.0     # angle of the crack mouth from +y at t = 0
    plane: str = "stress"            # "stress" (E, as printed) or "strain" (E/(1-nu^2))
    shear_factor: float = 10.0 / 9.0 # k in K_II, K_III (spec §1.1, uncertain)
    n_strips: int = 200
    breathing: str = "front"         # "front": K_I at each strip's front; "grid": every (beta, alpha)

    def __post_init__(self):
        if not isinstance(self.enabled, bool):
            _fail("crack.enabled", self.enabled, "true or false")
        _between("crack.depth_ratio", self.depth_ratio, 0.0, 0.6)
        _int("crack.element", self.element, -1)
        _between("crack.position", self.position, 0.0, 1.0)
        _num("crack.orientation_deg", self.orientation_deg)
        _choice("crack.plane", self.plane, ("stress", "strain"))
        _positive("crack.shear_factor", self.shear_factor)
        _int("crack.n_strips", self.n_strips, 4, 4000)
        _choice("crack.breathing", self.breathing, ("front", "grid"))


@dataclass(frozen=True)
class Rub:
    """Rotor-stator rub at the disc (paper Eqs. 9-11, spec §4).

    e_r is measured from the stator centre, which sits at (offset_y, offset_z)
    from the bearing centre line. Normal force in contact (e_r >= clearance):
    F_N = max(0, k_s (e_r - clearance) + c_s de_r/dt), c_s = ``contact_damping_n_s_m``
    (a Kelvin-Voigt contact; the clip keeps F_N >= 0: the stator never pulls).
    ``c_s = 0`` is the paper's purely elastic law (Eq. 9). For scale, the disc mass
    on k_s alone has the contact damping ratio c_s / (2 sqrt(k_s m)): c_s = 4583 N s/m
    is 5 % at the paper's k_s and 6 kg.
    """

    enabled: bool = False
    clearance_m: float = 1.07e-4
    stator_stiffness_n_m: float = 3.5e8
    friction: float = 0.2
    offset_y_m: float = 0.0
    offset_z_m: float = 0.0
    contact_damping_n_s_m: float = 0.0

    def __post_init__(self):
        if not isinstance(self.enabled, bool):
            _fail("rub.enabled", self.enabled, "true or false")
        _positive("rub.clearance_m", self.clearance_m)
        _positive("rub.stator_stiffness_n_m", self.stator_stiffness_n_m)
        _between("rub.friction", self.friction, 0.0, 2.0)
        _num("rub.offset_y_m", self.offset_y_m)
        _num("rub.offset_z_m", self.offset_z_m)
        _nonneg("rub.contact_damping_n_s_m", self.contact_damping_n_s_m)


@dataclass(frozen=True)
class Integration:
    """Newmark-beta settings and the model order.

    ``steps_per_degree``: integration steps per degree of shaft rotation (paper: 50).
    ``warmup_revolutions``: integrated and discarded before the first sample; 100 is
    6.6 time constants 1/(zeta w_1) of the first bending mode at the default damping
    (15 revolutions each at 14.64 Hz), so transients are down to 0.14 %.
    ``model``: "full" (all FE DOFs) or "reduced" (modal truncation plus static
    correction at the disc and the crack element, spec issue 2; needs gamma = 1/2,
    beta = 1/4). ``n_modes``: complex mode pairs kept by the reduced model.
    """

    gamma: float = 0.5
    beta: float = 0.25
    steps_per_degree: int = 50
    warmup_revolutions: float = 100.0
    model: str = "full"
    n_modes: int = 12

    def __post_init__(self):
        _between("integration.gamma", self.gamma, 0.5, 1.0)
        _between("integration.beta", self.beta, 0.0, 0.5, lo_open=True)
        if self.beta < 0.25 * (0.5 + self.gamma) ** 2 - 1e-12:
            _fail("integration.beta", self.beta,
                  f">= (gamma + 1/2)^2 / 4 = {0.25 * (0.5 + self.gamma) ** 2:g} (unconditional stability)")
        _int("integration.steps_per_degree", self.steps_per_degree, 1, 10000)
        _nonneg("integration.warmup_revolutions", self.warmup_revolutions)
        _choice("integration.model", self.model, ("full", "reduced"))
        _int("integration.n_modes", self.n_modes, 1, 500)


@dataclass(frozen=True)
class RotorConfig:
    """The whole model: geometry, supports, loads, faults, speed and integration."""

    speed_hz: float = 14.64
    shaft: Shaft = field(default_factory=Shaft)
    disc: Disc = field(default_factory=Disc)
    bearings: Bearings = field(default_factory=Bearings)
    damping: Damping = field(default_factory=Damping)
    gravity: Gravity = field(default_factory=Gravity)
    unbalance: Unbalance = field(default_factory=Unbalance)
    crack: Crack = field(default_factory=Crack)
    rub: Rub = field(default_factory=Rub)
    integration: Integration = field(default_factory=Integration)

    def __post_init__(self):
        _positive("speed_hz", self.speed_hz)
        if self.disc.node < 1 or self.disc.node > self.shaft.n_elements - 1:
            _fail("disc.node", self.disc.node,
                  f"an interior node, 1..{self.shaft.n_elements - 1} (0 and {self.shaft.n_elements} are bearings)")
        if self.crack.element > self.shaft.n_elements - 1:
            _fail("crack.element", self.crack.element, f"-1 or 0..{self.shaft.n_elements - 1}")

    @property
    def crack_element(self) -> int:
        """0-based index of the cracked element (-1 resolves to the element left of the disc)."""
        return self.disc.node - 1 if self.crack.element < 0 else self.crack.element

    @property
    def sample_rate_hz(self) -> float:
        return 360.0 * self.speed_hz

    @property
    def dt_s(self) -> float:
        return 1.0 / (self.sample_rate_hz * self.integration.steps_per_degree)

    def replace(self, **changes) -> "RotorConfig":
        """Copy with dotted-path changes, e.g. ``cfg.replace(**{"rub.enabled": True})``."""
        d = to_dict(self)
        for path, value in changes.items():
            node = d
            *head, last = path.split(".")
            for h in head:
                node = node[h]
            if last not in node:
                raise ConfigError(f"{path} is not a configuration field")
            node[last] = value
        return from_dict(d)


CASES = ("healthy", "crack", "rub", "crack_rub")


def _paper(case: str) -> RotorConfig:
    if case not in CASES:
        _fail("case", case, "one of " + ", ".join(CASES))
    # Stator centre 0.61 um above the bearing centre line: with the disc weight only, sag plus
    # unbalance orbit reach 106.84 um, 0.16 um short of the stated clearance of 107 um, so a
    # centred stator is never touched. With 0.61 um (far inside any alignment tolerance) and the
    # default damping (zeta = 0.35 %) the rub case is period-2 (1/2X 10.7 % of 1X), touching the
    # stator in three short bounces per revolution near bottom dead centre, and crack_rub rubs
    # longer; docs/model.md and docs/rub_regime.md give the maps behind the choice.
    return RotorConfig(
        gravity=Gravity(model="disc"),
        crack=Crack(enabled=case in ("crack", "crack_rub")),
        rub=Rub(enabled=case in ("rub", "crack_rub"), offset_y_m=0.61e-6),
    )


PRESETS = {"paper": _paper}


def preset(name: str = "paper", case: str = "healthy") -> RotorConfig:
    """A named preset for one case (``paper``: Patel & Darpe 2009)."""
    if name not in PRESETS:
        _fail("preset", name, "one of " + ", ".join(PRESETS))
    return PRESETS[name](case)


def to_dict(cfg) -> dict:
    """Plain nested dict (YAML-ready) of a config dataclass."""
    return dataclasses.asdict(cfg)


def _build(cls, data: Mapping, prefix: str):
    if not isinstance(data, Mapping):
        _fail(prefix.rstrip(".") or "config", data, "a mapping of fields")
    known = {f.name: f for f in fields(cls)}
    for key in data:
        if key not in known:
            raise ConfigError(f"{prefix}{key} is not a configuration field: allowed "
                              + ", ".join(prefix + k for k in known))
    kwargs = {}
    for name, value in data.items():
        f = known[name]
        default = f.default_factory() if f.default_factory is not dataclasses.MISSING else f.default
        if is_dataclass(default):
            kwargs[name] = _build(type(default), value, f"{prefix}{name}.")
        else:
            if isinstance(default, float) and isinstance(value, int) and not isinstance(value, bool):
                value = float(value)
            kwargs[name] = value
    return cls(**kwargs)


def from_dict(data: Mapping) -> RotorConfig:
    """Build and validate a :class:`RotorConfig`; missing fields take their defaults."""
    return _build(RotorConfig, data, "")


def dump_yaml(cfg: RotorConfig) -> str:
    import yaml
    return yaml.safe_dump(to_dict(cfg), sort_keys=False)


def load_yaml(path) -> RotorConfig:
    """Read a YAML file written by :func:`dump_yaml` (or any subset of it)."""
    import yaml
    with open(path, encoding="utf-8") as fh:
        try:
            data = yaml.safe_load(fh)
        except yaml.YAMLError as exc:
            raise ConfigError(f"{path}: not valid YAML: {exc}") from None
    return from_dict(data or {})
