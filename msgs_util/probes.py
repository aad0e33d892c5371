"""Probe geometry: where the two lateral proximity probes look, which way the shaft turns, and the
transform of their signals into the rotor frame the monitor analyses.

    g = ProbeGeometry((45.0, -45.0), "cw")          # X and Y probes 45 deg right and left of vertical
    y, z = g.to_rotor_frame(p1, p2)                  # rotor frame: forward whirl is y -> z
    ProbeGeometry().to_rotor_frame(p1, p2)           # the default (the simulator's): (p1, p2) untouched

Convention (viewed from the drive end, looking along the shaft):

* a probe's angle is in degrees from vertical up, positive clockwise as seen from the drive end
  (90 = horizontal, to the viewer's right; -90 or 270 = to the viewer's left);
* a probe reads ``p = r . u``: the shaft centre's displacement ``r`` along the unit vector ``u``
  at its angle (positive when the shaft moves towards the probe);
* ``rotation`` is ``cw`` or ``ccw``: the sense in which the shaft turns, as seen from the drive end.

The rotor frame: ``y`` up, ``z`` at 90 deg from it in the direction of rotation (to the viewer's
right for ``cw``, to the left for ``ccw``). In it forward whirl (the sense of rotation) is
y -> z: the orbit ``q = y + j z`` turns as ``exp(+j theta)`` with the shaft angle theta, which is
what the monitor's whirl features assume.

The simulator's frame is that frame with the default geometry: x along the shaft away from the
drive end (node 0, where torsion and axial motion are held), y up, z = x cross y (to the
viewer's right), the shaft spinning at +omega about +x, which is clockwise from the drive end
(docs/model-formulas.md §0; the unbalance force at the disc is m e w^2 (cos wt, sin wt) on
(y, z), a forward orbit y -> z). So ``lateral_y`` is a probe at 0 deg, ``lateral_z`` one at
+90 deg, rotation ``cw``: :data:`DEFAULT_ANGLES_DEG`, :data:`DEFAULT_ROTATION`; with them the
transform returns its inputs themselves (no arithmetic, not a near-identity).

Two probes: ``p_i = cos(a_i) r_up + sin(a_i) r_right``; the 2 x 2 system has determinant
``sin(a_2 - a_1)``, so probes closer than :data:`MIN_SEPARATION_DEG` to parallel (``a_2 - a_1``
within 10 deg of 0 or 180 modulo 360) are refused (one error naming the field). One probe: it stays
a single probe (no orbit), its signal is not changed and its angle is recorded. Recordings carry
the geometry as the MCAP metadata record :data:`METADATA_NAME` (:meth:`ProbeGeometry.to_metadata`)
or the ``.npz`` arrays :data:`NPZ_ANGLES`, :data:`NPZ_ROTATION` (:meth:`ProbeGeometry.npz_arrays`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import fail

__all__ = ["ProbeGeometry", "DEFAULT_ANGLES_DEG", "DEFAULT_ROTATION", "ROTATIONS", "MIN_SEPARATION_DEG",
           "METADATA_NAME", "NPZ_ANGLES", "NPZ_ROTATION", "CONVENTION", "check_angles", "check_rotation",
           "parse_angles", "describe", "DEFAULT_NOTE"]

DEFAULT_ANGLES_DEG = (0.0, 90.0)
DEFAULT_ROTATION = "cw"
ROTATIONS = ("cw", "ccw")
MIN_SEPARATION_DEG = 10.0
METADATA_NAME = "rotor_hht.probes"
NPZ_ANGLES = "probe_angles_deg"
NPZ_ROTATION = "probe_rotation"
CONVENTION = ("viewed from the drive end: probe angles in deg from vertical up, positive clockwise; rotation cw or "
              "ccw as seen from the drive end; rotor frame y up, z 90 deg from it in the direction of rotation")
DEFAULT_NOTE = "probe geometry: not in the recording; the simulator's default assumed"
_ALLOWED_ANGLES = ("one or two finite probe angles in deg in [-360, 360] (from vertical up, clockwise seen from the "
                   f"drive end), two at least {MIN_SEPARATION_DEG:g} deg from parallel: (A2 - A1) mod 180 in "
                   f"[{MIN_SEPARATION_DEG:g}, {180 - MIN_SEPARATION_DEG:g}] deg (closer, the two probes measure "
                   "nearly one direction and the orbit cannot be formed)")


def check_angles(angles, name: str = "probe_angles_deg", shown=None) -> tuple:
    """``angles`` as a tuple of one or two floats; ValueError naming ``name`` (and ``shown`` as the value)."""
    value = (list(angles) if isinstance(angles, (tuple, np.ndarray)) else angles) if shown is None else shown
    try:
        vals = tuple(float(a) for a in (angles if isinstance(angles, (list, tuple, np.ndarray)) else [angles]))
    except (TypeError, ValueError):
        fail(name, value, _ALLOWED_ANGLES)
    if any(isinstance(a, (bool, np.bool_)) for a in (angles if isinstance(angles, (list, tuple)) else [angles])):
        fail(name, value, _ALLOWED_ANGLES)
    if not 1 <= len(vals) <= 2 or not all(math.isfinite(a) and -360.0 <= a <= 360.0 for a in vals):
        fail(name, value, _ALLOWED_ANGLES)
    if len(vals) == 2:
        d = math.fmod(vals[1] - vals[0], 180.0) % 180.0
        if min(d, 180.0 - d) < MIN_SEPARATION_DEG - 1e-9:
            fail(name, value, _ALLOWED_ANGLES + f"; these are {abs(vals[1] - vals[0]):g} deg apart")
    return vals


def check_rotation(rotation, name: str = "rotation") -> str:
    if rotation not in ROTATIONS:
        fail(name, rotation, "one of 'cw', 'ccw' (the sense of rotation as seen from the drive end)")
    return rotation


def parse_angles(text: str, name: str = "--probe-angles") -> tuple:
    """'45,-45' or '45' -> (45.0, -45.0) / (45.0,); ValueError naming ``name``."""
    parts = [s.strip() for s in str(text).split(",")]
    try:
        vals = [float(s) for s in parts]
    except ValueError:
        fail(name, text, "A1 or A1,A2: " + _ALLOWED_ANGLES)
    return check_angles(vals, name, shown=text)


def _cos_sin(deg: float) -> tuple[float, float]:
    """cos, sin of an angle in degrees, exact at multiples of 90 deg."""
    q, r = divmod(deg, 90.0)
    if r == 0.0:
        return ((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0))[int(q) % 4]
    t = math.radians(deg)
    return math.cos(t), math.sin(t)


@dataclass(frozen=True)
class ProbeGeometry:
    """The lateral probes' mounting angles (deg, one or two) and the rotation (module notes)."""

    angles_deg: tuple = DEFAULT_ANGLES_DEG
    rotation: str = DEFAULT_ROTATION

    def __post_init__(self):
        object.__setattr__(self, "angles_deg", check_angles(self.angles_deg))
        check_rotation(self.rotation)

    @property
    def n_probes(self) -> int:
        return len(self.angles_deg)

    @property
    def is_default(self) -> bool:
        """The simulator's frame: the transform is the identity."""
        return self.rotation == DEFAULT_ROTATION and self.angles_deg[0] == 0.0 and (
            self.n_probes == 1 or self.angles_deg[1] == 90.0)

    @property
    def sense(self) -> float:
        """+1 for cw (z to the viewer's right), -1 for ccw (z to the left)."""
        return 1.0 if self.rotation == "cw" else -1.0

    def matrix(self) -> np.ndarray:
        """The 2 x 2 ``M`` with ``[y, z] = M [p1, p2]`` (two probes)."""
        if self.n_probes != 2:
            fail("probe_angles_deg", list(self.angles_deg), "two angles for two lateral probes")
        (c1, s1), (c2, s2) = _cos_sin(self.angles_deg[0]), _cos_sin(self.angles_deg[1])
        det = c1 * s2 - s1 * c2                       # sin(a2 - a1)
        return np.array([[s2 / det, -s1 / det], [self.sense * -c2 / det, self.sense * c1 / det]])

    def to_rotor_frame(self, p1, p2=None):
        """``(y, z)`` in the rotor frame from the probe signals; ``p2`` None: one probe, ``(p1, None)``
        unchanged. The default geometry returns ``(p1, p2)`` themselves."""
        if p2 is None:
            return p1, None
        if self.n_probes != 2:
            fail("probe_angles_deg", list(self.angles_deg), "two angles: the stream carries two lateral probes "
                                                            "(lateral_y, lateral_z)")
        if self.is_default:
            return p1, p2
        m = self.matrix()
        a, b = np.asarray(p1, dtype=np.float64), np.asarray(p2, dtype=np.float64)
        return m[0, 0] * a + m[0, 1] * b, m[1, 0] * a + m[1, 1] * b

    def to_rotor_frame_dict(self, arrays: dict, y_key: str, z_key: str) -> dict:
        """``arrays`` with ``y_key``, ``z_key`` in the rotor frame (a new dict; ``arrays`` itself when
        nothing changes: default geometry or no second probe)."""
        if z_key not in arrays or y_key not in arrays or self.is_default:
            return arrays
        y, z = self.to_rotor_frame(arrays[y_key], arrays[z_key])
        return {**arrays, y_key: y, z_key: z}

    def zone_probes(self):
        """The probes as (name, direction from +y towards +z in the rotor frame) for
        :func:`hht_monitor_node.zones.assess` (S_pp in each probe's own direction): Y = the first
        (lateral_y), Z = the second."""
        return tuple((n, self.sense * a) for n, a in zip(("Y", "Z"), self.angles_deg))

    def as_dict(self) -> dict:
        return {"probe_angles_deg": list(self.angles_deg), "rotation": self.rotation, "default": self.is_default}

    def text(self) -> str:
        return f"probes at {', '.join(f'{a:g}' for a in self.angles_deg)} deg, rotation {self.rotation}"

    def to_metadata(self) -> dict:
        """The MCAP metadata record's map (strings)."""
        return {"probe_angles_deg": ",".join(repr(a) for a in self.angles_deg), "rotation": self.rotation,
                "convention": CONVENTION}

    @classmethod
    def from_metadata(cls, meta: dict, where: str = METADATA_NAME) -> "ProbeGeometry":
        """From :meth:`to_metadata`'s map; ValueError naming the record's field."""
        if "probe_angles_deg" not in meta:
            fail(f"{where}.probe_angles_deg", None, "one or two comma-separated angles in deg")
        return cls(parse_angles(meta["probe_angles_deg"], f"{where}.probe_angles_deg"),
                   check_rotation(meta.get("rotation", DEFAULT_ROTATION), f"{where}.rotation"))

    def npz_arrays(self) -> dict:
        """Arrays to save in a ``.npz`` beside the channels."""
        return {NPZ_ANGLES: np.asarray(self.angles_deg, dtype=np.float64), NPZ_ROTATION: np.asarray(self.rotation)}


def describe(geometry: ProbeGeometry, source: str, recorded: ProbeGeometry | None = None) -> dict:
    """The report's ``probes``: the geometry used, whether it is the default, where it came from
    (``recording``, ``default``: not in the recording, ``option`` / ``parameter``: given) and a note."""
    d = geometry.as_dict()
    if source == "default":
        note = DEFAULT_NOTE
    elif source == "recording":
        note = f"probe geometry: from the recording ({geometry.text()})"
    else:
        was = f"the recording's: {recorded.text()}" if recorded is not None else "not in the recording"
        note = f"probe geometry: given ({source}: {geometry.text()}; {was})"
    d.update(source=source, recorded=None if recorded is None else recorded.as_dict(), note=note,
             convention=CONVENTION)
    return d
