"""RotorConfig <-> ROS 2 parameters of ``rotor_sim_node`` (no rclpy here).

Every field of :class:`~rotor_sim_node.model.config.RotorConfig` is one ROS
parameter, nested names dotted (``shaft.length_m``, ``rub.clearance_m``). A
:class:`ParamSpec` holds what its ``ParameterDescriptor`` needs: description,
closed range, read-only flag. Ranges repeat the config's validation where it
has one (open ends, e.g. ``> 0``, are closed here and still refused by
:func:`config_from_params`, which builds and validates the config).

Only :data:`RUNTIME` parameters may change while the node runs; all others are
read-only. The node's own parameters (``case``, ``model``, timing) are in
:func:`node_specs`.

:func:`paper_params_yaml` writes the ROS ``--params-file`` YAML of one paper
case; ``config/paper_<case>.yaml`` are its output (a test checks they agree)::

    python -m rotor_sim_node.ros_params config/     # regenerate the four files
"""
from __future__ import annotations

import dataclasses
import math
import sys
from dataclasses import dataclass, fields, is_dataclass
from pathlib import Path
from typing import Any, Mapping

from rotor_sim_node.model.config import CASES, RotorConfig, from_dict, preset

__all__ = [
    "ParamSpec", "RUNTIME", "MODELS", "flatten", "unflatten", "model_specs", "node_specs",
    "all_specs", "config_from_params", "descriptor", "paper_params_yaml", "write_paper_params",
]

INF = math.inf
INT_MAX = 2**31 - 1

# Parameters that may change while the node runs (the streaming simulator can apply them).
RUNTIME = frozenset({"speed_hz", "rub.clearance_m", "unbalance.eccentricity_m", "unbalance.phase_deg"})

MODELS = ("reduced", "full")

_POS = (0.0, INF)

# name: (description, range or None, choices or None)
_MODEL: dict[str, tuple[str, tuple | None, tuple | None]] = {
    "speed_hz": ("Shaft speed [Hz]; the sample rate is 360 x speed (one sample per degree)", _POS, None),
    "shaft.length_m": ("Shaft length between the bearings [m]", _POS, None),
    "shaft.diameter_m": ("Shaft diameter [m]", _POS, None),
    "shaft.n_elements": ("Number of equal Timoshenko beam elements", (2, 400), None),
    "shaft.youngs_modulus_pa": ("Young's modulus of the shaft [Pa]", _POS, None),
    "shaft.poisson_ratio": ("Poisson's ratio, in (0, 0.5)", (0.0, 0.5), None),
    "shaft.density_kg_m3": ("Shaft density [kg/m^3]", _POS, None),
    "shaft.shear_coefficient": ("Timoshenko shear coefficient kappa; 0 = Hutchinson/Cowper", (0.0, 1.0), None),
    "disc.node": ("0-based node of the disc (an interior node)", (0, INT_MAX), None),
    "disc.mass_kg": ("Disc mass [kg]", _POS, None),
    "disc.diametral_inertia_kg_m2": ("Disc diametral moment of inertia [kg m^2]", _POS, None),
    "disc.polar_inertia_kg_m2": ("Disc polar moment of inertia [kg m^2]", _POS, None),
    "disc.radius_m": ("Disc radius [m] (rub friction arm)", _POS, None),
    "bearings.axial": ("Where the axial DOF is held", None, ("drive", "both", "none")),
    "bearings.torsional": ("Where torsion is held", None, ("drive", "both", "none")),
    "damping.ratio": ("Damping ratio zeta of the lateral and axial motion: Rayleigh at f1_hz and f2_hz, "
                      "or of every such mode (modal); 0 = undamped", (0.0, 1.0), None),
    "damping.torsional_ratio": ("Damping ratio of the torsional motion (as damping.ratio)", (0.0, 1.0), None),
    "damping.f1_hz": ("First frequency where the Rayleigh damping ratio holds [Hz]", _POS, None),
    "damping.f2_hz": ("Second frequency where the Rayleigh damping ratio holds [Hz]", _POS, None),
    "damping.form": ("Damping form: rayleigh (C = aM + bK) or modal (every mode zeta)", None,
                     ("rayleigh", "modal")),
    "gravity.model": ("Gravity: off, disc (disc weight only) or full", None, ("off", "disc", "full")),
    "gravity.g_m_s2": ("Gravitational acceleration [m/s^2], along -y", _POS, None),
    "unbalance.eccentricity_m": ("Unbalance eccentricity at the disc [m] (run time)", (0.0, INF), None),
    "unbalance.phase_deg": ("Unbalance phase [deg] (run time)", None, None),
    "crack.enabled": ("Breathing transverse crack present", None, None),
    "crack.depth_ratio": ("Crack depth a/d", (0.0, 0.6), None),
    "crack.element": ("0-based cracked element; -1 = the element left of the disc", (-1, INT_MAX), None),
    "crack.position": ("Crack position inside its element, 0..1 from node 1", (0.0, 1.0), None),
    "crack.orientation_deg": ("Angle of the crack mouth from +y at t = 0 [deg]", None, None),
    "crack.plane": ("Plane stress (E) or plane strain (E/(1-nu^2)) compliance", None, ("stress", "strain")),
    "crack.shear_factor": ("Shear factor k in K_II, K_III", _POS, None),
    "crack.n_strips": ("Strips across the crack for the compliance integrals", (4, 4000), None),
    "crack.breathing": ("Breathing model: front or grid", None, ("front", "grid")),
    "rub.enabled": ("Rotor-stator rub at the disc present", None, None),
    "rub.clearance_m": ("Radial rotor-stator clearance [m] (run time)", _POS, None),
    "rub.stator_stiffness_n_m": ("Stator contact stiffness [N/m]", _POS, None),
    "rub.friction": ("Coulomb friction coefficient", (0.0, 2.0), None),
    "rub.offset_y_m": ("Stator centre offset along y from the bearing line [m]", None, None),
    "rub.offset_z_m": ("Stator centre offset along z from the bearing line [m]", None, None),
    "rub.contact_damping_n_s_m": ("Contact damping c_s in F_N = max(0, k_s pen + c_s de/dt) [N s/m]; "
                                  "0 = elastic (paper)", (0.0, INF), None),
    "integration.gamma": ("Newmark gamma", (0.5, 1.0), None),
    "integration.beta": ("Newmark beta, >= (gamma + 1/2)^2 / 4", (0.0, 0.5), None),
    "integration.steps_per_degree": ("Integration steps per degree of rotation (paper: 50)", (1, 10000), None),
    "integration.warmup_revolutions": ("Revolutions integrated and discarded before the first sample",
                                       (0.0, INF), None),
    "integration.model": ("Model order of batch runs; the node's stream uses the parameter 'model'",
                          None, ("full", "reduced")),
    "integration.n_modes": ("Complex mode pairs kept by the reduced model", (1, 500), None),
}


@dataclass(frozen=True)
class ParamSpec:
    """What one ROS parameter's declaration needs."""

    name: str
    default: Any
    description: str
    range: tuple | None = None      # closed (lo, hi); ints for integer parameters
    read_only: bool = True
    choices: tuple | None = None

    @property
    def constraints(self) -> str:
        parts = []
        if self.choices:
            parts.append("one of " + ", ".join(map(str, self.choices)))
        if self.range is not None:
            parts.append(f"in [{self.range[0]}, {self.range[1]}]")
        if self.name in RUNTIME or not self.read_only:
            parts.append("may change at run time")
        else:
            parts.append("read-only: fixed when the node starts")
        return "; ".join(parts)


def flatten(cfg) -> dict[str, Any]:
    """Dotted-name dict of a config dataclass: ``{"speed_hz": ..., "shaft.length_m": ...}``."""
    out: dict[str, Any] = {}

    def walk(obj, prefix):
        for f in fields(obj):
            value = getattr(obj, f.name)
            if is_dataclass(value):
                walk(value, f"{prefix}{f.name}.")
            else:
                out[prefix + f.name] = value
    walk(cfg, "")
    return out


def unflatten(values: Mapping[str, Any]) -> dict:
    """Nested dict from dotted names (the inverse of :func:`flatten` on plain dicts)."""
    out: dict = {}
    for name, value in values.items():
        node = out
        *head, last = name.split(".")
        for h in head:
            node = node.setdefault(h, {})
        node[last] = value
    return out


def model_specs(cfg: RotorConfig | None = None) -> list[ParamSpec]:
    """One spec per config field, defaults taken from ``cfg`` (default: ``RotorConfig()``)."""
    cfg = RotorConfig() if cfg is None else cfg
    specs = []
    for name, value in flatten(cfg).items():
        if name not in _MODEL:
            raise KeyError(f"config field {name} has no ROS parameter description in ros_params._MODEL")
        desc, rng, choices = _MODEL[name]
        specs.append(ParamSpec(name, value, desc, rng, name not in RUNTIME, choices))
    return specs


def node_specs() -> list[ParamSpec]:
    """The node's own parameters (not part of the model)."""
    return [
        ParamSpec("case", "", "Paper case preset (healthy, crack, rub, crack_rub) giving the defaults of "
                  "the model parameters; '' = RotorConfig defaults. Explicit parameters override it.",
                  None, True, ("",) + CASES),
        ParamSpec("model", "reduced", "Model of the streaming simulator: reduced (modal, real-time) or full",
                  None, True, MODELS),
        ParamSpec("real_time_factor", 1.0, "Simulated seconds per wall second; 0 = as fast as possible "
                  "(then throttled to what the subscribers acknowledge)", (0.0, 1000.0), False),
        ParamSpec("chunk_samples", 90, "Samples per published chunk (90 = a quarter revolution)",
                  (1, 100000), False),
        ParamSpec("publish_clock", False, "Publish the simulation time on /clock", None, True),
        ParamSpec("duration_s", 0.0, "Simulated seconds to publish, then exit; 0 = run until stopped",
                  (0.0, INF), True),
        ParamSpec("wait_for_subscribers", 0, "Hold the first chunk until /rotor/vibration has this many "
                  "subscribers (so they receive sample 0 on)", (0, 1000), True),
        ParamSpec("max_lag_s", 0.5, "Lag behind real time [s] above which diagnostics WARN; after 4x "
                  "this lag the pacing clock is reset (the data stay contiguous)", (0.0, INF), False),
    ]


def all_specs(cfg: RotorConfig | None = None) -> list[ParamSpec]:
    return node_specs() + model_specs(cfg)


def config_from_params(values: Mapping[str, Any]) -> RotorConfig:
    """Build and validate a :class:`RotorConfig` from dotted model-parameter values.

    Unknown names raise :class:`~rotor_sim_node.model.config.ConfigError`; so does
    any invalid value, with the field, the value and what is allowed.
    """
    return from_dict(unflatten(values))


def descriptor(spec: ParamSpec):
    """The ``rcl_interfaces/ParameterDescriptor`` of one spec (needs the ROS message packages)."""
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor

    d = ParameterDescriptor(name=spec.name, description=spec.description,
                            additional_constraints=spec.constraints, read_only=spec.read_only)
    if spec.range is not None:
        lo, hi = spec.range
        if isinstance(spec.default, bool):
            pass
        elif isinstance(spec.default, int):
            d.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=1)]
        else:
            d.floating_point_range = [FloatingPointRange(from_value=float(lo), to_value=float(hi), step=0.0)]
    return d


def paper_params_yaml(case: str) -> str:
    """The ``--params-file`` YAML holding every model parameter of ``preset('paper', case)``."""
    import yaml

    cfg = preset("paper", case)
    body = yaml.safe_dump({"/**": {"ros__parameters": dataclasses.asdict(cfg)}}, sort_keys=False)
    return (f"# rotor_sim_node parameters: Patel & Darpe (2009), case '{case}'.\n"
            f"# Generated by rotor_sim_node.ros_params.paper_params_yaml('{case}'); do not edit by hand.\n"
            f"# ros2 run rotor_hht rotor_sim_node --ros-args --params-file paper_{case}.yaml\n" + body)


def write_paper_params(directory) -> list[Path]:
    """Write ``paper_<case>.yaml`` for the four cases into ``directory``."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    paths = []
    for case in CASES:
        p = directory / f"paper_{case}.yaml"
        p.write_text(paper_params_yaml(case), encoding="utf-8")
        paths.append(p)
    return paths


if __name__ == "__main__":
    for path in write_paper_params(sys.argv[1] if len(sys.argv) > 1 else "config"):
        print(path)
