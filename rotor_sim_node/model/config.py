"""Typed, validated configuration of the rotor model (frozen dataclasses).

One :class:`RotorConfig` holds everything a simulation needs. Every field is checked in ``__post_init__``;
a bad value raises :class:`ConfigError` naming the field, the value and what is allowed. ``from_dict``
rejects unknown keys, so a typo in a YAML file is an error, never silently ignored. :func:`preset` gives
Patel & Darpe (2009) (``paper``; ``paper_light_damping``: lightly damped, docs/model.md) for a case.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field, fields, is_dataclass
from typing import Any, Mapping

from msgs_util.errors import allowed_text

from ._fields import ConfigError, _f, _fail, _validate_fields
from .confounders import BEARING_MODELS, RESTRAINTS, Bearings, Bow, Misalignment  # noqa: F401
from .confounders import check as check_confounders

__all__ = [
    "ConfigError", "Shaft", "Disc", "Bearings", "Damping", "Gravity", "Unbalance",
    "Crack", "Rub", "Misalignment", "Bow", "Integration", "RotorConfig", "CASES", "PRESETS", "preset", "field_specs",
    "parameter_table_markdown", "MAX_SPEED_HZ",
    "from_dict", "to_dict", "load_yaml", "dump_yaml",
]


@dataclass(frozen=True)
class Shaft:
    """Uniform circular steel shaft, meshed into equal Timoshenko elements."""

    length_m: float = _f(0.7, "Shaft length between the bearings", "m", lo=0.0, lo_open=True)
    diameter_m: float = _f(0.025, "Shaft diameter", "m", lo=0.0, lo_open=True)
    n_elements: int = _f(14, "Number of equal Timoshenko beam elements", lo=2, hi=400)
    # 2.08e11 reproduces the paper's 43.92 / 95.5 Hz (docs/model.md)
    youngs_modulus_pa: float = _f(2.08e11, "Young's modulus of the shaft", "Pa", lo=0.0, lo_open=True)
    poisson_ratio: float = _f(0.3, "Poisson's ratio", lo=0.0, hi=0.5, lo_open=True, hi_open=True)
    density_kg_m3: float = _f(7850.0, "Shaft density", "kg/m^3", lo=0.0, lo_open=True)
    shear_coefficient: float = _f(0.0, "Timoshenko shear coefficient kappa; 0 = Hutchinson/Cowper "
                                  "6(1+nu)/(7+6nu)", lo=0.0, hi=1.0)

    def __post_init__(self):
        _validate_fields(self, "shaft.")

    @property
    def kappa(self) -> float:
        nu = self.poisson_ratio
        return self.shear_coefficient or 6.0 * (1.0 + nu) / (7.0 + 6.0 * nu)


@dataclass(frozen=True)
class Disc:
    """Rigid disc lumped at one node (0-based node index)."""

    node: int = _f(7, "0-based node of the disc (an interior node)", lo=0)
    mass_kg: float = _f(6.0, "Disc mass", "kg", lo=0.0, lo_open=True)
    diametral_inertia_kg_m2: float = _f(12.14e-3, "Disc diametral moment of inertia", "kg m^2", lo=0.0,
                                        lo_open=True)
    polar_inertia_kg_m2: float = _f(24.28e-3, "Disc polar moment of inertia", "kg m^2", lo=0.0, lo_open=True)
    radius_m: float = _f(0.09, "Disc radius (arm of the rub friction torque)", "m", lo=0.0, lo_open=True)

    def __post_init__(self):
        _validate_fields(self, "disc.")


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
    first torsional (95.4 Hz) natural frequencies, lateral zeta = 3.3 %: the damping at which, with
    the stator 0.752 um up, the paper's rub case is period-2 (1/2X 5.3 % of 1X) and its crack_rub
    case period-1 with one long contact arc per revolution, both the only attractor there, so every
    case repeats on any machine (maps in docs/rub_regime.md). It is more than the material damping
    of a shaft on rigid bearings (0.1-1 %) and stands for the supports' and joints' damping as well;
    the ``paper_light_damping`` preset keeps zeta = 0.35 % (rub period-2 with 1/2X 10.7 %, but
    crack_rub not periodic). Torsional zeta = 2 % (the drive and coupling damp the torsional mode),
    so that the torsional ring after a rub contact decays before the next one as the paper
    describes: one revolution at 14.64 Hz leaves exp(-2 pi 0.02 95.35 / 14.64) = 0.44 of its
    amplitude. Torsion does not act back on the lateral rub motion (friction opposes w R + v_t, v_t
    lateral): ``torsional_ratio`` leaves the rub's period. 0 = undamped.
    """

    ratio: float = _f(0.033, "Damping ratio zeta of the lateral and axial motion: Rayleigh at f1_hz and "
                      "f2_hz, or of every such mode (modal); 0 = undamped", lo=0.0, hi=1.0)
    torsional_ratio: float = _f(0.02, "Damping ratio of the torsional motion (as damping.ratio)", lo=0.0, hi=1.0)
    f1_hz: float = _f(43.9, "First frequency where the Rayleigh damping ratio holds", "Hz", lo=0.0, lo_open=True)
    f2_hz: float = _f(95.4, "Second frequency where the Rayleigh damping ratio holds", "Hz", lo=0.0, lo_open=True)
    form: str = _f("rayleigh", "Damping form: rayleigh (C = aM + bK per motion family) or modal (every "
                   "undamped mode its family's ratio)", choices=DAMPING_FORMS)

    def __post_init__(self):
        _validate_fields(self, "damping.")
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

    model: str = _f("disc", "Gravity: off, disc (disc weight only) or full (shaft and disc)",
                    choices=("off", "disc", "full"))
    g_m_s2: float = _f(9.81, "Gravitational acceleration, along -y", "m/s^2", lo=0.0, lo_open=True)

    def __post_init__(self):
        _validate_fields(self, "gravity.")


@dataclass(frozen=True)
class Unbalance:
    """Mass unbalance at the disc: F_y = m e w^2 cos(wt + phase), F_z = m e w^2 sin(wt + phase)."""

    eccentricity_m: float = _f(1.0597e-5, "Unbalance eccentricity at the disc", "m", lo=0.0, runtime=True)
    phase_deg: float = _f(0.0, "Unbalance phase", "deg", runtime=True)

    def __post_init__(self):
        _validate_fields(self, "unbalance.")


@dataclass(frozen=True)
class Crack:
    """Breathing transverse crack (docs/model.md). ``element`` is 0-based; -1 = the element left of the disc."""

    enabled: bool = _f(False, "Breathing transverse crack present")
    depth_ratio: float = _f(0.3, "Crack depth a/d", lo=0.0, hi=0.6)
    element: int = _f(-1, "0-based cracked element; -1 = the element left of the disc", lo=-1)
    position: float = _f(0.5, "Crack position inside its element, 0..1 from node 1", lo=0.0, hi=1.0)
    orientation_deg: float = _f(0.0, "Angle of the crack mouth from +y at t = 0", "deg")
    plane: str = _f("stress", "Compliance modulus: plane stress (E, as the paper prints) or plane strain "
                    "(E/(1-nu^2))", choices=("stress", "strain"))
    shear_factor: float = _f(10.0 / 9.0, "Shear factor k of K_II, K_III (uncertain in the paper)", lo=0.0,
                             lo_open=True)
    n_strips: int = _f(200, "Strips across the crack for the compliance integrals", lo=4, hi=4000)
    breathing: str = _f("front", "Breathing test: K_I at each strip's front, or at every (beta, alpha) grid "
                        "point", choices=("front", "grid"))

    def __post_init__(self):
        _validate_fields(self, "crack.")


@dataclass(frozen=True)
class Rub:
    """Rotor-stator rub at the disc (paper Eqs. 9-11, docs/model.md).

    e_r is measured from the stator centre, which sits at (offset_y, offset_z)
    from the bearing centre line. Normal force in contact (e_r >= clearance):
    F_N = max(0, k_s (e_r - clearance) + c_s de_r/dt), c_s = ``contact_damping_n_s_m``
    (a Kelvin-Voigt contact; the clip keeps F_N >= 0: the stator never pulls).
    ``c_s = 0`` is the paper's purely elastic law (Eq. 9). For scale, the disc mass
    on k_s alone has the contact damping ratio c_s / (2 sqrt(k_s m)): c_s = 4583 N s/m
    is 5 % at the paper's k_s and 6 kg.
    """

    enabled: bool = _f(False, "Rotor-stator rub at the disc present")
    clearance_m: float = _f(1.07e-4, "Radial rotor-stator clearance", "m", lo=0.0, lo_open=True, runtime=True)
    stator_stiffness_n_m: float = _f(3.5e8, "Stator contact stiffness", "N/m", lo=0.0, lo_open=True)
    friction: float = _f(0.2, "Coulomb friction coefficient", lo=0.0, hi=2.0)
    offset_y_m: float = _f(0.0, "Stator centre offset along y (up) from the bearing line", "m")
    offset_z_m: float = _f(0.0, "Stator centre offset along z from the bearing line", "m")
    contact_damping_n_s_m: float = _f(0.0, "Contact damping c_s in F_N = max(0, k_s pen + c_s de/dt); "
                                      "0 = elastic (paper)", "N s/m", lo=0.0)

    def __post_init__(self):
        _validate_fields(self, "rub.")


@dataclass(frozen=True)
class Integration:
    """Newmark-beta settings and the model order.

    ``steps_per_degree``: integration steps per degree of shaft rotation (paper: 50).
    ``warmup_revolutions``: integrated and discarded before the first sample; 100 is
    62 time constants 1/(zeta w_1) of the first bending mode at the default damping
    (1.6 revolutions each at 14.64 Hz), and 6.6 at the light preset's 0.35 % (0.14 % left).
    ``model``: "full" (all FE DOFs) or "reduced" (modal truncation plus static
    correction at the disc and the crack element; needs gamma = 1/2,
    beta = 1/4). ``n_modes``: complex mode pairs kept by the reduced model.
    """

    gamma: float = _f(0.5, "Newmark gamma", lo=0.5, hi=1.0)
    beta: float = _f(0.25, "Newmark beta, >= (gamma + 1/2)^2 / 4", lo=0.0, hi=0.5, lo_open=True)
    steps_per_degree: int = _f(50, "Integration steps per degree of shaft rotation (paper: 50)", lo=1, hi=10000)
    warmup_revolutions: float = _f(100.0, "Revolutions integrated and discarded before the first sample",
                                   lo=0.0, hi=100000.0)
    model: str = _f("full", "Model order of batch runs and streams (the node's 'model' parameter overrides it)",
                    choices=("full", "reduced"))
    n_modes: int = _f(12, "Complex mode pairs kept by the reduced model", lo=1, hi=500)

    def __post_init__(self):
        _validate_fields(self, "integration.")
        if self.beta < 0.25 * (0.5 + self.gamma) ** 2 - 1e-12:
            _fail("integration.beta", self.beta,
                  f">= (gamma + 1/2)^2 / 4 = {0.25 * (0.5 + self.gamma) ** 2:g} (unconditional stability)")


#: Highest spin speed accepted [Hz] (12,000 r/min). The model is a linear FE beam with 14 elements;
#: at 200 Hz the 1X-3X orders already reach the elements' validity, and the step (1/50 degree)
#: stays > 0.1 us.
MAX_SPEED_HZ = 200.0


@dataclass(frozen=True)
class RotorConfig:
    """The whole model: geometry, supports, loads, faults, speed and integration."""

    speed_hz: float = _f(14.64, "Shaft speed; in the simulator node a change at run time is a ramp at "
                         "max_accel_hz_s, sampled at output_rate_hz (with output_rate_hz 0: one sample per "
                         "degree, 360 x speed, and a change jumps)", "Hz",
                         lo=0.0, hi=MAX_SPEED_HZ, lo_open=True, runtime=True)
    shaft: Shaft = field(default_factory=Shaft)
    disc: Disc = field(default_factory=Disc)
    bearings: Bearings = field(default_factory=Bearings)
    damping: Damping = field(default_factory=Damping)
    gravity: Gravity = field(default_factory=Gravity)
    unbalance: Unbalance = field(default_factory=Unbalance)
    crack: Crack = field(default_factory=Crack)
    rub: Rub = field(default_factory=Rub)
    misalignment: Misalignment = field(default_factory=Misalignment)
    bow: Bow = field(default_factory=Bow)
    integration: Integration = field(default_factory=Integration)

    def __post_init__(self):
        _validate_fields(self, "")
        if self.disc.node < 1 or self.disc.node > self.shaft.n_elements - 1:
            _fail("disc.node", self.disc.node,
                  f"an interior node, 1..{self.shaft.n_elements - 1} (0 and {self.shaft.n_elements} are bearings)")
        if self.crack.element > self.shaft.n_elements - 1:
            _fail("crack.element", self.crack.element, f"-1 or 0..{self.shaft.n_elements - 1}")
        check_confounders(self)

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
                node = node.get(h) if isinstance(node, dict) else None
            if not isinstance(node, dict) or last not in node or isinstance(node[last], dict):
                raise ConfigError(f"{path} is not a configuration field: allowed a dotted field name such as "
                                  "rub.clearance_m ('rotor-hht config --fields' lists them all; groups: "
                                  + ", ".join(k for k, v in d.items() if isinstance(v, dict)) + ")")
            node[last] = value
        return from_dict(d)


def field_specs(cls=None, prefix: str = "") -> list[tuple[str, Any, type, Mapping]]:
    """Every leaf field as (dotted name, default, type, metadata), in declaration order."""
    cls = RotorConfig if cls is None else cls
    out = []
    for f in fields(cls):
        default = f.default_factory() if f.default_factory is not dataclasses.MISSING else f.default
        if is_dataclass(default):
            out += field_specs(type(default), f"{prefix}{f.name}.")
        else:
            out.append((prefix + f.name, default, type(default), f.metadata))
    return out


def parameter_table_markdown() -> str:
    """The README's parameter table, generated from the field metadata."""
    rows = ["| parameter | default | unit | allowed | run time | meaning |", "| --- | --- | --- | --- | --- | --- |"]
    for name, default, kind, meta in field_specs():
        rows.append(f"| `{name}` | `{default!r}` | {meta.get('unit') or '-'} | {allowed_text(meta, kind)} | "
                    f"{'yes' if meta.get('runtime') else 'no'} | {meta['description']} |")
    return "\n".join(rows)


CASES = ("healthy", "crack", "rub", "crack_rub")


def _paper(case: str) -> RotorConfig:
    if case not in CASES:
        _fail("case", case, "one of " + ", ".join(CASES))
    # Stator centre 0.752 um above the bearing centre line: with the disc weight only, sag plus
    # unbalance orbit reach 106.84 um, 0.16 um short of the stated clearance of 107 um, so a
    # centred stator is never touched. With 0.752 um (far inside any alignment tolerance) and the
    # default zeta = 3.3 % the rub case is period-2 (1/2X 5.3 % of 1X, four bounces a revolution) and
    # crack_rub period-1 (an arc of 127-279 deg after three bounces): docs/model.md, docs/rub_regime.md.
    return RotorConfig(
        gravity=Gravity(model="disc"),
        crack=Crack(enabled=case in ("crack", "crack_rub")),
        rub=Rub(enabled=case in ("rub", "crack_rub"), offset_y_m=7.52e-7),
    )


def _paper_light_damping(case: str) -> RotorConfig:
    # zeta 0.35 %, stator 0.61 um up: rub period-2, 1/2X 10.7 %, in ~20 nm of offset; crack_rub not periodic
    return _paper(case).replace(**{"damping.ratio": 0.0035, "rub.offset_y_m": 6.1e-7})


PRESETS = {"paper": _paper, "paper_light_damping": _paper_light_damping}


def preset(name: str = "paper", case: str = "healthy") -> RotorConfig:
    """A named preset for one case (``paper``: Patel & Darpe 2009 at lateral zeta 3.3 %, where every case
    is periodic; ``paper_light_damping``: the same rotor at zeta 0.35 %, stator 0.61 um up:
    docs/rub_regime.md)."""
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
    """Read a YAML file written by :func:`dump_yaml` (or any subset of it); a key given twice is an error."""
    import yaml

    from msgs_util.strict_yaml import DuplicateKeyError, safe_load_unique
    with open(path, encoding="utf-8") as fh:
        try:
            data = safe_load_unique(fh, str(path))
        except DuplicateKeyError as exc:
            raise ConfigError(str(exc)) from None
        except yaml.YAMLError as exc:
            raise ConfigError(f"{path}: not valid YAML: {exc}") from None
    return from_dict(data or {})
