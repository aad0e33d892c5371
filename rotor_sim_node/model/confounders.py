"""Supports and confounding faults of a plant rotor: flexible bearings, coupling misalignment, shaft bow.

The configuration groups ``bearings`` (rigid pinned, the paper's, or flexible: anisotropic springs and
dampers), ``misalignment`` (2X coupling forces at the drive end) and ``bow`` (a residual bow turning
with the shaft). Everything is off by default, so the paper case is unchanged. The forces they make
are built in ``harmonic_loads``; the bearing matrices in ``assembly``; formulas and sources in
docs/model.md ("Flexible bearings", "Coupling misalignment", "Residual shaft bow").
"""
from __future__ import annotations

from dataclasses import dataclass, fields

from ._fields import _f, _fail, _validate_fields

__all__ = ["RESTRAINTS", "BEARING_MODELS", "Bearings", "Misalignment", "Bow", "check"]

RESTRAINTS = ("drive", "both", "none")
BEARING_MODELS = ("rigid", "flexible")
#: the fields of Bearings that only the flexible model reads
FLEXIBLE_FIELDS = ("k_yy_n_m", "k_zz_n_m", "c_yy_n_s_m", "c_zz_n_s_m", "k_xx_n_m")


@dataclass(frozen=True)
class Bearings:
    """The supports at both shaft ends (nodes 0 and the last).

    ``model``: ``rigid`` (the paper's pinned bearings, v = w = 0; rotations free) or ``flexible``:
    v and w of both end nodes are free and each bearing adds the stiffness k_yy (vertical, y up),
    k_zz (horizontal) and the damping c_yy, c_zz to them (the same at both bearings); where
    ``axial`` holds u, the flexible model holds it by the thrust stiffness ``k_xx_n_m`` instead.
    The stiffness and damping fields are read by the flexible model only: a value other than the
    default with ``model: rigid`` is an error.

    ``axial`` and ``torsional`` say where u and theta_x are held: at the drive end
    (node 0), at both ends, or nowhere (a free-free mode then appears at 0 Hz;
    only allowed for modal analysis).
    """

    axial: str = _f("drive", "Where the axial DOF is held", choices=RESTRAINTS)
    torsional: str = _f("drive", "Where torsion is held", choices=RESTRAINTS)
    model: str = _f("rigid", "Bearing model: rigid (pinned, v = w = 0, the paper's) or flexible (springs "
                    "k_yy, k_zz and dampers c_yy, c_zz at both end nodes)", choices=BEARING_MODELS)
    k_yy_n_m: float = _f(1.0e8, "Vertical (y) stiffness of each bearing (flexible model)", "N/m", lo=0.0,
                         lo_open=True)
    k_zz_n_m: float = _f(1.0e8, "Horizontal (z) stiffness of each bearing (flexible model)", "N/m", lo=0.0,
                         lo_open=True)
    c_yy_n_s_m: float = _f(0.0, "Vertical (y) damping of each bearing (flexible model)", "N s/m", lo=0.0)
    c_zz_n_s_m: float = _f(0.0, "Horizontal (z) damping of each bearing (flexible model)", "N s/m", lo=0.0)
    k_xx_n_m: float = _f(1.0e9, "Axial stiffness of the thrust bearing where bearings.axial holds u "
                         "(flexible model)", "N/m", lo=0.0, lo_open=True)

    def __post_init__(self):
        _validate_fields(self, "bearings.")
        if self.model == "rigid":
            defaults = {f.name: f.default for f in fields(self)}
            for name in FLEXIBLE_FIELDS:
                value = getattr(self, name)
                if value != defaults[name]:
                    _fail(f"bearings.{name}", value,
                          f"its default {defaults[name]!r} while bearings.model is 'rigid' (pinned bearings have "
                          "no stiffness or damping to set): set bearings.model: flexible to use it")


@dataclass(frozen=True)
class Misalignment:
    """Coupling misalignment at the drive end (node 0), a 2X excitation (docs/model.md).

    F_y + i F_z = k_r d e^{i phi} cos 2 theta (lateral, along the offset's direction phi from +y
    toward +z) and F_x = k_a r_c alpha cos 2 theta (axial), theta the shaft angle; d =
    ``parallel_m``, alpha = ``angular_rad``, k_r, k_a, r_c the coupling's radial and axial stiffness
    and the radius of its flexible elements. 0 = off. The forces act on the drive-end node's v, w and
    u, which rigid bearings hold: a misalignment then needs ``bearings.model: flexible``.
    """

    parallel_m: float = _f(0.0, "Parallel offset d of the coupling halves; 0 = none", "m", lo=0.0, hi=0.01)
    angular_rad: float = _f(0.0, "Angular misalignment alpha of the coupling halves; 0 = none", "rad", lo=0.0,
                            hi=0.05)
    direction_deg: float = _f(0.0, "Direction of the offset, from +y toward +z", "deg")
    radial_stiffness_n_m: float = _f(1.0e6, "Radial stiffness k_r of the flexible coupling", "N/m", lo=0.0,
                                     lo_open=True)
    axial_stiffness_n_m: float = _f(1.0e6, "Axial stiffness k_a of the flexible coupling", "N/m", lo=0.0,
                                    lo_open=True)
    coupling_radius_m: float = _f(0.03, "Radius r_c of the coupling's flexible elements", "m", lo=0.0,
                                  lo_open=True)

    def __post_init__(self):
        _validate_fields(self, "misalignment.")

    @property
    def lateral_force_n(self) -> float:
        """Amplitude k_r d of the 2X lateral force (N)."""
        return self.radial_stiffness_n_m * self.parallel_m

    @property
    def axial_force_n(self) -> float:
        """Amplitude k_a r_c alpha of the 2X axial force (N)."""
        return self.axial_stiffness_n_m * self.coupling_radius_m * self.angular_rad


@dataclass(frozen=True)
class Bow:
    """Residual shaft bow: a half-sine bow of the shaft between the bearings, turning with it.

    The elastic forces act from the bowed shape, K (q - q_b(theta)): F_bow = K q_b(theta); the bow
    at the disc is ``amplitude_m`` at the angle ``phase_deg`` in the shaft's frame, measured as
    ``unbalance.phase_deg`` is (so the angle from the unbalance is phase_deg - unbalance.phase_deg:
    with the default unbalance phase 0, phase_deg itself; a run-time change of the unbalance phase, a
    balance weight, leaves the bow where it is). 0 = off.
    """

    amplitude_m: float = _f(0.0, "Residual bow at the disc (half-sine shape between the bearings); 0 = none",
                            "m", lo=0.0, hi=1e-3)
    phase_deg: float = _f(0.0, "Angle of the bow in the shaft's frame, measured as unbalance.phase_deg (the angle "
                          "from the unbalance at its default phase 0)", "deg")

    def __post_init__(self):
        _validate_fields(self, "bow.")


def check(cfg) -> None:
    """Cross-group rules of a RotorConfig: a misalignment force on a DOF the supports hold rigidly
    would do nothing, so it is an error naming the field (never silently ignored)."""
    mis, br = cfg.misalignment, cfg.bearings
    if mis.parallel_m > 0.0 and br.model == "rigid":
        _fail("misalignment.parallel_m", mis.parallel_m,
              "0 while bearings.model is 'rigid' (the pinned drive-end bearing takes the coupling's lateral "
              "force: no motion): set bearings.model: flexible")
    if mis.angular_rad > 0.0 and br.model == "rigid" and br.axial in ("drive", "both"):
        _fail("misalignment.angular_rad", mis.angular_rad,
              f"0 while bearings.model is 'rigid' and bearings.axial is {br.axial!r} (the rigid thrust bearing "
              "takes the coupling's axial force: no motion): set bearings.model: flexible")
