"""Rotor-stator rub at the disc: paper Eqs. 9-11 (model-formulas §4), with an optional contact damping.

    F_N = k_s (e - delta) + c_s de/dt for e >= delta, clipped at F_N >= 0; else 0;  F_T = mu F_N
    F_y = -F_N y/e - psi F_T z/e,  F_z = -F_N z/e + psi F_T y/e,  M_x = psi R F_T
    psi = -sign(w R + v_t),  v_t = (z' y - y' z) / e,  de/dt = (y y' + z z') / e,  sign(0) = 0

(y, z) is the disc centre relative to the stator centre, which sits at
(offset_y, offset_z) from the bearing centre line. c_s = 0 (the default) is the
paper's elastic law. With c_s > 0 the contact is a Kelvin-Voigt element: while
the rotor leaves the stator faster than the spring relaxes, k_s pen + c_s de/dt
would pull, so F_N is clipped to 0 and the sample counts as out of contact (the
massless stator surface cannot follow). ``rub_force`` is the jitted kernel used
inside the Newmark loop; ``rub_force_py`` is its Python twin. Parameters: the record :data:`RUB`.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._records import new_record, record_dtype

__all__ = ["RUB", "rub_params", "rub_force", "rub_force_py"]

#: the rub's parameters (a record, see _records): clearance delta (m), stator stiffness k_s (N/m), friction
#: coefficient mu, disc radius R (m), stator centre (offset_y, offset_z) (m), contact damping c_s (N s/m)
RUB = record_dtype(clearance="f8", stiffness="f8", friction="f8", radius="f8", offset_y="f8", offset_z="f8",
                   damping="f8", enabled="?")


def rub_params(cfg) -> np.record:
    """The rub record of a RotorConfig (``enabled`` False: no rub)."""
    r = cfg.rub
    return new_record(RUB, clearance=r.clearance_m, stiffness=r.stator_stiffness_n_m, friction=r.friction,
                      radius=cfg.disc.radius_m, offset_y=r.offset_y_m, offset_z=r.offset_z_m,
                      damping=r.contact_damping_n_s_m, enabled=bool(r.enabled))


@njit(cache=True, inline="always", error_model="numpy")
def rub_force(y, z, yd, zd, omega, rub, out):
    """Contact forces on the disc at shaft speed omega (rad/s); writes out = [F_y, F_z, M_x, penetration, F_N].
    Returns True in contact."""
    ey = y - rub.offset_y
    ez = z - rub.offset_z
    e = math.sqrt(ey * ey + ez * ez)
    pen = e - rub.clearance
    touching = not (pen < 0.0 or not rub.enabled)
    fn = 0.0
    if touching:
        fn = rub.stiffness * pen
        if rub.damping != 0.0:
            fn += rub.damping * (ey * yd + ez * zd) / e      # contact damping c_s de/dt
            touching = fn > 0.0                             # the stator never pulls
    if not touching:
        out[0] = 0.0
        out[1] = 0.0
        out[2] = 0.0
        out[3] = pen
        out[4] = 0.0
        return False
    ft = rub.friction * fn
    vt = (zd * ey - yd * ez) / e
    slip = omega * rub.radius + vt
    psi = 0.0
    if slip > 0.0:
        psi = -1.0
    elif slip < 0.0:
        psi = 1.0
    out[0] = -fn * ey / e - psi * ft * ez / e
    out[1] = -fn * ez / e + psi * ft * ey / e
    out[2] = psi * rub.radius * ft
    out[3] = pen
    out[4] = fn
    return True


def rub_force_py(y, z, yd, zd, omega, rub):
    """Python twin of :func:`rub_force`: returns (F_y, F_z, M_x, penetration, F_N)."""
    ey, ez = y - rub.offset_y, z - rub.offset_z
    e = math.hypot(ey, ez)
    pen = e - rub.clearance
    if pen < 0 or not rub.enabled:
        return 0.0, 0.0, 0.0, pen, 0.0
    fn = rub.stiffness * pen + rub.damping * (ey * yd + ez * zd) / e
    if fn <= 0 and rub.damping != 0:
        return 0.0, 0.0, 0.0, pen, 0.0
    ft = rub.friction * fn
    vt = (zd * ey - yd * ez) / e
    psi = -float(np.sign(omega * rub.radius + vt))
    return -fn * ey / e - psi * ft * ez / e, -fn * ez / e + psi * ft * ey / e, psi * rub.radius * ft, pen, fn
