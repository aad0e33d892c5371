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
inside the Newmark loop; ``rub_force_py`` is its Python twin.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["rub_params", "rub_force", "rub_force_py", "RUB_NPARAM"]

RUB_NPARAM = 9   # [clearance, k_s, mu, R, offset_y, offset_z, omega, enabled, c_s]


def rub_params(cfg) -> np.ndarray:
    """Parameter vector of the rub kernel from a RotorConfig."""
    r = cfg.rub
    return np.array([r.clearance_m, r.stator_stiffness_n_m, r.friction, cfg.disc.radius_m,
                     r.offset_y_m, r.offset_z_m, 2.0 * math.pi * cfg.speed_hz, 1.0 if r.enabled else 0.0,
                     r.contact_damping_n_s_m])


@njit(cache=True, inline="always", error_model="numpy")
def rub_force(y, z, yd, zd, p, out):
    """Contact forces on the disc; writes out = [F_y, F_z, M_x, penetration, F_N]. Returns True in contact."""
    ey = y - p[4]
    ez = z - p[5]
    e = math.sqrt(ey * ey + ez * ez)
    pen = e - p[0]
    touching = not (pen < 0.0 or p[7] == 0.0)
    fn = 0.0
    if touching:
        fn = p[1] * pen
        if p[8] != 0.0:
            fn += p[8] * (ey * yd + ez * zd) / e      # contact damping c_s de/dt
            touching = fn > 0.0                       # the stator never pulls
    if not touching:
        out[0] = 0.0
        out[1] = 0.0
        out[2] = 0.0
        out[3] = pen
        out[4] = 0.0
        return False
    ft = p[2] * fn
    vt = (zd * ey - yd * ez) / e
    slip = p[6] * p[3] + vt
    psi = 0.0
    if slip > 0.0:
        psi = -1.0
    elif slip < 0.0:
        psi = 1.0
    out[0] = -fn * ey / e - psi * ft * ez / e
    out[1] = -fn * ez / e + psi * ft * ey / e
    out[2] = psi * p[3] * ft
    out[3] = pen
    out[4] = fn
    return True


def rub_force_py(y, z, yd, zd, p):
    """Python twin of :func:`rub_force`: returns (F_y, F_z, M_x, penetration, F_N)."""
    ey, ez = y - p[4], z - p[5]
    e = math.hypot(ey, ez)
    pen = e - p[0]
    if pen < 0 or p[7] == 0:
        return 0.0, 0.0, 0.0, pen, 0.0
    fn = p[1] * pen + p[8] * (ey * yd + ez * zd) / e
    if fn <= 0 and p[8] != 0:
        return 0.0, 0.0, 0.0, pen, 0.0
    ft = p[2] * fn
    vt = (zd * ey - yd * ez) / e
    psi = -float(np.sign(p[6] * p[3] + vt))
    return -fn * ey / e - psi * ft * ez / e, -fn * ez / e + psi * ft * ey / e, psi * p[3] * ft, pen, fn
