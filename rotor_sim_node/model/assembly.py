"""Global matrices of the rotor: DOF map, assembly, supports, loads.

Global DOF ``6 * node + k`` with k in [u, v, w, thx, thy, thz] (model-formulas §0). The
equation of motion on the free DOFs is

    M q'' + (C + w Gt) q' + K q = F_g + F_u(t) + F_nl(q, q', t)

with C the Rayleigh or modal damping (:func:`damping_matrix`, config.Damping),
F_g the gravity load (y up, so weight is along -y) and F_u the unbalance at the
disc (model-formulas §3, "Unbalance"). Supports: rigid pinned bearings (v = w = 0 at both
ends) or, with ``bearings.model: flexible``, springs and dampers there (:func:`_bearing_terms`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .beam import element_matrices, section
from .config import RotorConfig
from .disc import disc_matrices

__all__ = ["U", "V", "W", "TX", "TY", "TZ", "RotorSystem", "assemble", "damping_matrix", "dof"]

U, V, W, TX, TY, TZ = range(6)


def dof(node: int, k: int) -> int:
    """Global DOF index of component k (U..TZ) at a node."""
    return 6 * node + k


@dataclass
class RotorSystem:
    """Assembled matrices on the free DOFs plus the maps needed to use them."""

    cfg: RotorConfig
    M: np.ndarray
    K: np.ndarray
    Gt: np.ndarray          # skew gyroscopic matrix per unit spin speed (rad/s)
    C: np.ndarray           # structural damping (Rayleigh or modal, damping_matrix)
    F_gravity: np.ndarray   # static load on the free DOFs
    free: np.ndarray        # global DOF index of each free DOF
    K_element: np.ndarray   # 12x12 stiffness of one (uncracked) element
    element_length: float

    @property
    def n(self) -> int:
        return len(self.free)

    def index(self, node: int, k: int) -> int:
        """Position of global DOF (node, k) among the free DOFs (ValueError if constrained)."""
        g = dof(node, k)
        pos = np.searchsorted(self.free, g)
        if pos >= len(self.free) or self.free[pos] != g:
            raise ValueError(f"DOF {k} of node {node} is constrained")
        return int(pos)

    def element_dofs(self, e: int) -> np.ndarray:
        """Free-DOF positions of element e's 12 DOFs (-1 where constrained)."""
        out = np.full(12, -1)
        for i, g in enumerate(range(6 * e, 6 * e + 12)):
            pos = np.searchsorted(self.free, g)
            if pos < len(self.free) and self.free[pos] == g:
                out[i] = pos
        return out

    def expand(self, q: np.ndarray) -> np.ndarray:
        """Full-length (6 x nodes) vector from a free-DOF vector (zeros at constraints)."""
        full = np.zeros(6 * (self.cfg.shaft.n_elements + 1) if q.ndim == 1 else (6 * (self.cfg.shaft.n_elements + 1),) + q.shape[1:], dtype=q.dtype)
        full[self.free] = q
        return full

    def damping_matrix(self, speed_rad_s: float) -> np.ndarray:
        """C + w Gt at spin speed w."""
        return self.C + speed_rad_s * self.Gt


def _constrained(cfg: RotorConfig) -> set[int]:
    last = cfg.shaft.n_elements
    flexible = cfg.bearings.model == "flexible"
    fixed = set() if flexible else {dof(0, V), dof(0, W), dof(last, V), dof(last, W)}
    for comp, where in ((U, cfg.bearings.axial), (TX, cfg.bearings.torsional)):
        if flexible and comp == U:
            continue                      # held by the thrust spring k_xx (_bearing_terms)
        if where in ("drive", "both"):
            fixed.add(dof(0, comp))
        if where == "both":
            fixed.add(dof(last, comp))
    return fixed


def _bearing_terms(cfg: RotorConfig) -> list[tuple[int, float, float]]:
    """(global DOF, stiffness, damping) the flexible bearings add (config.Bearings): k_yy, c_yy on v and
    k_zz, c_zz on w of both end nodes, k_xx on u where bearings.axial holds it. Empty when rigid."""
    b = cfg.bearings
    if b.model != "flexible":
        return []
    last = cfg.shaft.n_elements
    out = []
    for node in (0, last):
        out += [(dof(node, V), b.k_yy_n_m, b.c_yy_n_s_m), (dof(node, W), b.k_zz_n_m, b.c_zz_n_s_m)]
    for node in ((0, last) if b.axial == "both" else (0,) if b.axial == "drive" else ()):
        out.append((dof(node, U), b.k_xx_n_m, 0.0))
    return out


def assemble(cfg: RotorConfig) -> RotorSystem:
    """Assemble M, K, Gt, C and the gravity load of the configured rotor."""
    sh, dk = cfg.shaft, cfg.disc
    ne = sh.n_elements
    L = sh.length_m / ne
    sec = section(sh.diameter_m, sh.youngs_modulus_pa, sh.poisson_ratio, sh.density_kg_m3, sh.kappa)
    Me, Ke, Ge = element_matrices(sec, L)
    nd = 6 * (ne + 1)
    M = np.zeros((nd, nd))
    K = np.zeros((nd, nd))
    Gt = np.zeros((nd, nd))
    for e in range(ne):
        s = slice(6 * e, 6 * e + 12)
        M[s, s] += Me
        K[s, s] += Ke
        Gt[s, s] += Ge
    Md, Gd = disc_matrices(dk.mass_kg, dk.diametral_inertia_kg_m2, dk.polar_inertia_kg_m2)
    s = slice(6 * dk.node, 6 * dk.node + 6)
    M[s, s] += Md
    Gt[s, s] += Gd

    F = np.zeros(nd)
    g = cfg.gravity.g_m_s2
    if cfg.gravity.model in ("disc", "full"):
        F[dof(dk.node, V)] -= dk.mass_kg * g
    if cfg.gravity.model == "full":
        q = -sec.rho * sec.A * g          # distributed load along y (N/m)
        for e in range(ne):               # consistent load of a uniform load (exact for Nelson's element)
            F[dof(e, V)] += q * L / 2
            F[dof(e, TZ)] += q * L * L / 12
            F[dof(e + 1, V)] += q * L / 2
            F[dof(e + 1, TZ)] -= q * L * L / 12

    fixed = _constrained(cfg)
    free = np.array([i for i in range(nd) if i not in fixed])
    ix = np.ix_(free, free)
    Mf, Kf, Gf = M[ix], K[ix], Gt[ix]
    bearings = _bearing_terms(cfg)
    if not bearings:
        return RotorSystem(cfg=cfg, M=Mf, K=Kf, Gt=Gf, C=damping_matrix(cfg, Mf, Kf, free), F_gravity=F[free],
                           free=free, K_element=Ke, element_length=L)
    # flexible bearings: springs and dampers on the end nodes' DOFs. The structural damping (Rayleigh)
    # is the shaft's, from its own K; modal damping takes the modes of the supported rotor; the
    # bearings' dampers add to either (on v, w, u only: no two motion families are coupled)
    Kb = np.zeros(nd)
    Cb = np.zeros(nd)
    for g, k, c in bearings:
        Kb[g] += k
        Cb[g] += c
    Ksup = Kf + np.diag(Kb[free])
    C = damping_matrix(cfg, Mf, Ksup if cfg.damping.form == "modal" else Kf, free) + np.diag(Cb[free])
    return RotorSystem(cfg=cfg, M=Mf, K=Ksup, Gt=Gf, C=C, F_gravity=F[free], free=free, K_element=Ke,
                       element_length=L)


def damping_matrix(cfg: RotorConfig, M: np.ndarray, K: np.ndarray, free: np.ndarray) -> np.ndarray:
    """Structural damping C on the free DOFs (config.Damping), ``free``: their global indices.

    The torsional DOFs (theta_x) share no term of M or K with the others, so each family gets
    its own ratio: zeta_t = ``torsional_ratio`` on theta_x, zeta = ``ratio`` on the rest.
    Rayleigh: C = a M + b K on each family, (a, b) = Damping.coefficients(zeta). Modal: per
    motion family (lateral v, w, thy, thz; torsional thx; axial u, which M and K do not
    couple), with its undamped modes K phi = w^2 M phi normalised to Phi^T M Phi = I,
    C = M Phi diag(2 zeta w_i) Phi^T M, so Phi^T C Phi = diag(2 zeta w_i): every mode has its
    family's ratio (rigid-body modes, w = 0, get none). Computed family by family, C couples
    no two families, so the reduced model keeps its per-block modes (modal_blocks).
    """
    d = cfg.damping
    comp = free % 6
    tors = comp == TX
    if d.form == "rayleigh":
        a, b = d.coefficients(d.ratio)
        at, bt = d.coefficients(d.torsional_ratio)
        C = a * M + b * K
        C[tors] = at * M[tors] + bt * K[tors]      # rows of theta_x: only theta_x columns are nonzero
        return C
    from scipy.linalg import eigh
    C = np.zeros_like(M)
    for fam, zeta in ((tors, d.torsional_ratio), (comp == U, d.ratio), ((comp != TX) & (comp != U), d.ratio)):
        idx = np.nonzero(fam)[0]
        if len(idx) == 0:
            continue
        ix = np.ix_(idx, idx)
        lam, phi = eigh(K[ix], M[ix])
        mp = M[ix] @ phi
        Cb = (mp * (2.0 * zeta * np.sqrt(np.clip(lam, 0.0, None)))) @ mp.T
        C[ix] = 0.5 * (Cb + Cb.T)
    return C
