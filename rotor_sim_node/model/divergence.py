"""Divergence bounds of the time integrators and the message that reports a divergence.

A run is declared diverged when some |q_i| leaves its bound (or stops being finite): displacements
against one metre bound (:func:`displacement_limit`), rotations against ROTATION_LIMIT_RAD. The
report names the DOF furthest beyond its bound, value and bound in its own unit
(:func:`worst_dof`). Used by the constant-speed (``newmark``) and variable-speed (``varspeed``)
integrators alike.
"""
from __future__ import annotations

import numpy as np

from .assembly import TX
from .config import RotorConfig

__all__ = ["ROTATION_LIMIT_RAD", "displacement_limit", "limit_text", "dof_limits", "worst_dof"]

#: rotation bound (rad) beyond which a run is declared diverged: far outside small-rotation beam theory
ROTATION_LIMIT_RAD = 0.5


def displacement_limit(cfg: RotorConfig, static_m: float = 0.0) -> float:
    """Displacement bound (m) beyond which the run is declared diverged: with rub the larger of
    100 x clearance and 10 x the largest static displacement ``static_m``, else 0.1 x shaft length."""
    return max(100.0 * cfg.rub.clearance_m, 10.0 * static_m) if cfg.rub.enabled else 0.1 * cfg.shaft.length_m


def limit_text(cfg: RotorConfig) -> str:
    return ("max(100 x rub.clearance_m, 10 x static sag)" if cfg.rub.enabled else "0.1 x shaft.length_m")


_COMP = {0: ("axial u", "m"), 1: ("lateral v (y)", "m"), 2: ("lateral w (z)", "m"), 3: ("torsion thx", "rad"),
         4: ("rotation thy", "rad"), 5: ("rotation thz", "rad")}


def dof_limits(free: np.ndarray, limit_m: float) -> np.ndarray:
    """Per free DOF (assembly order) the bound of |q|: ``limit_m`` for displacements (m),
    ROTATION_LIMIT_RAD for rotations (rad)."""
    return np.where((free % 6) >= TX, ROTATION_LIMIT_RAD, limit_m)


def worst_dof(cfg: RotorConfig, free: np.ndarray, q: np.ndarray, dof_limit: np.ndarray) -> str:
    """The DOF furthest beyond its bound, its value and bound in its own unit (``free``: the
    global DOF number of each entry of ``q``)."""
    ratio = np.where(np.isfinite(q), np.abs(q) / dof_limit, np.inf)
    i = int(np.argmax(ratio))
    dof = int(free[i])
    name, unit = _COMP[dof % 6]
    lim = f"{dof_limit[i]:g} {unit}" if unit == "rad" else f"{dof_limit[i]:g} m = {limit_text(cfg)}"
    return f"node {dof // 6} {name} = {q[i]:.4g} {unit} (limit {lim})"
