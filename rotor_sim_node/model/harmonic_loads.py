"""The shaft-angle harmonic loads of the confounding faults: residual bow and coupling misalignment.

Each load is a *pattern* p (a vector on the free DOFs) times a harmonic of the shaft angle theta,
F(theta) = p (a cos k theta + b sin k theta). The integrators carry a pattern as one more local
coordinate (a row p^T of Lambda, ``newmark.LocalForces``) whose generalised force the kernels set each
step (``_kernels.harmonic_into``), so it acts on every path (banded, dense, reduced, variable speed)
where the unbalance does; the reduced model's static correction covers it like any local force.

* Bow (config.Bow, docs/model.md "Residual shaft bow"): q_b(theta) = A [Q_y cos psi + Q_z sin psi],
  psi = theta + phase_b (phase_b measured as the unbalance's phase_deg), Q_y the half-sine sin(pi x / L) / sin(pi x_d / L) in v with its
  slope in theta_z, Q_z the same in w with theta_y = -dw/dx; F_bow = K q_b(theta): two patterns K Q_y,
  K Q_z at order 1.
* Misalignment (config.Misalignment): k_r d cos 2 theta along (cos phi, sin phi) on the drive end's
  (v, w) and k_a r_c alpha cos 2 theta on its u: patterns at order 2.
"""
from __future__ import annotations

import math

import numpy as np

from .assembly import TY, TZ, RotorSystem, U, V, W, dof

__all__ = ["HarmonicLoad", "harmonic_loads", "bow_shape", "steady_response"]


class HarmonicLoad:
    """One pattern: ``terms`` [(free DOF, coefficient)], F = p (a cos k theta + b sin k theta)."""

    def __init__(self, name: str, terms: list[tuple[int, float]], order: int, a: float, b: float):
        self.name, self.terms, self.order, self.a, self.b = name, terms, int(order), float(a), float(b)


def bow_shape(sys_: RotorSystem, plane: str) -> np.ndarray:
    """Unit half-sine bow (1 at the disc) in the x-y (``"y"``: v, theta_z) or x-z (``"z"``: w,
    theta_y) plane, on all 6 x nodes DOFs (zero at both bearings)."""
    cfg = sys_.cfg
    ne, L = cfg.shaft.n_elements, cfg.shaft.length_m
    xd = cfg.disc.node * L / ne
    scale = 1.0 / math.sin(math.pi * xd / L)
    q = np.zeros(6 * (ne + 1))
    for i in range(ne + 1):
        x = i * L / ne
        val = 0.0 if i in (0, ne) else math.sin(math.pi * x / L) * scale
        slope = math.pi / L * math.cos(math.pi * x / L) * scale
        if plane == "y":
            q[dof(i, V)] = val
            q[dof(i, TZ)] = slope           # theta_z = +dv/dx (model-formulas §0)
        else:
            q[dof(i, W)] = val
            q[dof(i, TY)] = -slope          # theta_y = -dw/dx
    return q


def _pattern(name: str, vec: np.ndarray, order: int, a: float, b: float) -> HarmonicLoad:
    idx = np.nonzero(vec)[0]
    return HarmonicLoad(name, [(int(j), float(vec[j])) for j in idx], order, a, b)


def harmonic_loads(sys_: RotorSystem) -> list[HarmonicLoad]:
    """The configured bow and misalignment loads (empty when both are off, the default)."""
    cfg = sys_.cfg
    out: list[HarmonicLoad] = []
    bow = cfg.bow
    if bow.amplitude_m > 0.0:
        ph = math.radians(bow.phase_deg)
        for plane, a, b in (("y", math.cos(ph), -math.sin(ph)), ("z", math.sin(ph), math.cos(ph))):
            qb = bow.amplitude_m * bow_shape(sys_, plane)[sys_.free]
            out.append(_pattern(f"bow_{plane}", sys_.K @ qb, 1, a, b))
    mis = cfg.misalignment
    if mis.lateral_force_n > 0.0:
        phi = math.radians(mis.direction_deg)
        vec = np.zeros(sys_.n)
        vec[sys_.index(0, V)] = math.cos(phi)
        vec[sys_.index(0, W)] = math.sin(phi)
        out.append(_pattern("misalignment_lateral", vec, 2, mis.lateral_force_n, 0.0))
    if mis.axial_force_n > 0.0:
        vec = np.zeros(sys_.n)
        vec[sys_.index(0, U)] = 1.0
        out.append(_pattern("misalignment_axial", vec, 2, mis.axial_force_n, 0.0))
    return out


def steady_response(sys_: RotorSystem, loads: list[HarmonicLoad], w: float, theta: float = 0.0):
    """Linear steady response (dq, dv) to the loads at constant speed w, at shaft angle theta:
    q = sum_k Re(X_k e^{i k theta}), (K - (k w)^2 M + i k w (C + w Gt)) X_k = sum p (a - i b)."""
    n = sys_.n
    dq = np.zeros(n)
    dv = np.zeros(n)
    D = sys_.damping_matrix(w)
    for k in sorted({ld.order for ld in loads}):
        F = np.zeros(n, dtype=complex)
        for ld in loads:
            if ld.order == k:
                for j, c in ld.terms:
                    F[j] += c * complex(ld.a, -ld.b)
        wk = k * w
        X = np.linalg.solve(sys_.K - wk * wk * sys_.M + 1j * wk * D, F) * np.exp(1j * k * theta)
        dq += X.real
        dv += (1j * wk * X).real
    return dq, dv

