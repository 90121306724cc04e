r"""The paper's hand-derived linear model, written out explicitly (numpy), to check the
automatic Jacobian against: lovren_pieper_1997_sins_flat_earth Eqs. (41)-(89), as rebuilt in
``../shared/equations/sins_flat_earth.md`` §3-4.

Nothing here calls CasADi or :mod:`rvd.sins.equations`: the reference quantities (specific
force, gravity, coefficients) are evaluated from the aircraft data by the formulas of the
paper, and every matrix entry is one of the printed (or rebuilt) terms.

Valid at a **symmetric steady reference**: :math:`\beta_0 = 0`, :math:`\omega_0 = 0`,
:math:`\dot\alpha_0=\dot\beta_0=0`, wings level (:math:`\phi_{E0} = 0`), any α₀ and flight-path
angle (the dimensional derivatives (71)-(73), (83)-(85) are the partials at such a reference
only, digest R21). There the small-angle items S2 (ψ_x), S3 ((46)), S4 (left side of (44)) and
S8 vanish identically; the items that remain are switchable:

* ``S1``: :math:`C_b^w` of (48) (1, α, β) instead of the exact matrix, in (63)-(65);
* ``S6``: the partials :math:`f^{\omega_{yb}}_{xb}`, :math:`f^{\dot\alpha}_{xb}` that (69)
  omits;
* ``S7``: the α₀ → 0 (stability-axis) forms of (71)-(73) instead of the exact column (R16).

``PAPER`` = S1 and S6 as the paper has them, the exact derivative column (the digest's
recommended reading); ``EXACT`` restores all three; :data:`PAPER_STABILITY_AXIS` also takes the
α₀ → 0 column (what the paper most likely printed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rvd.errors import InputError
from rvd.sins.aircraft import G0, Aircraft

__all__ = ["EXACT", "PAPER", "PAPER_STABILITY_AXIS", "Approximations", "HandModel",
           "hand_model", "reference_quantities"]


@dataclass(frozen=True)
class Approximations:
    """Which small-angle approximations of the paper to make (True = as the paper)."""

    S1: bool = True  # (48) instead of the exact C_b^w
    S6: bool = True  # (69): f_xb independent of omega_yb and alpha-dot
    S7: bool = False  # alpha0 -> 0 forms of (71)-(73)

    def only(self, item: str) -> Approximations:
        """All exact except ``item``."""
        return Approximations(**{k: (k == item) for k in ("S1", "S6", "S7")})


PAPER = Approximations(True, True, False)
PAPER_STABILITY_AXIS = Approximations(True, True, True)
EXACT = Approximations(False, False, False)


@dataclass(frozen=True)
class HandModel:
    """:math:`\\dot z = Az + B\\Delta u + E_g\\varepsilon_g + E_a\\varepsilon_a` and the
    dimensional derivatives used (name -> value)."""

    A: np.ndarray
    B: np.ndarray
    E_g: np.ndarray
    E_a: np.ndarray
    derivatives: dict


def _skew(v):
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def reference_quantities(ac: Aircraft, V, alpha, theta, u, rho, g=G0) -> dict:
    """The reference (desired) values at a symmetric steady reference (β = 0, ω = 0, φ_E = 0):
    coefficients (build-up of the digest §2.8), :math:`Q = \\bar qS/m`, :math:`f^b`, :math:`f^w`
    (exact, item S5), :math:`g^b` (61), :math:`g^w` (58)."""
    a = ac.aero
    nu = V / ac.speed_ref - 1
    de = u[1]
    CD = a["CD0"] + a["CD_alpha"] * alpha + a["CD_V"] * nu + a["CD_de"] * de
    CL = a["CL0"] + a["CL_alpha"] * alpha + a["CL_V"] * nu + a["CL_de"] * de
    CM = a["CM0"] + a["CM_alpha"] * alpha + a["CM_V"] * nu + a["CM_de"] * de
    Q = 0.5 * rho * V**2 * ac.wing_area / ac.mass
    ca_, sa = math.cos(alpha), math.sin(alpha)
    T = ac.max_thrust * u[3]
    # f^b = C_w^b Q [-C_D, 0, -C_L] + [T/m, 0, 0]   (8) with (4), (5) at beta = 0
    fb = np.array([Q * (-CD * ca_ + CL * sa) + T / ac.mass, 0.0, Q * (-CD * sa - CL * ca_)])
    Cexact = np.array([[ca_, 0, sa], [0, 1, 0], [-sa, 0, ca_]])
    gb = g * np.array([-math.sin(theta), 0.0, math.cos(theta)])  # (61) at phi_E = 0
    return {"CD": CD, "CL": CL, "CM": CM, "Q": Q, "fb": fb, "fw": Cexact @ fb, "gb": gb,
            "gw": Cexact @ gb, "C_exact": Cexact}


def hand_model(ac: Aircraft, V: float, alpha: float, theta: float, u, rho: float,
               approx: Approximations = PAPER, g: float = G0, beta: float = 0.0,
               omega=(0.0, 0.0, 0.0), roll: float = 0.0) -> HandModel:
    r"""The paper's linear model (41)-(89) at a symmetric steady reference: speed ``V``,
    angle of attack ``alpha``, pitch ``theta``, controls ``u`` = (δa, δe, δr, δth), density
    ``rho``; the small-angle items of ``approx``.

    Rows, in the coordinates :math:`z = [\Delta V,\Delta\beta,\Delta\alpha,\Delta\omega_b,
    \phi^b]`: (74)-(76) (from (41) with (44), (53), (54), (57), (60), (63)-(65) and (70)),
    (86)-(88) (from (79) with (81)-(85)) and (89), the implicit :math:`\Delta\dot\alpha`,
    :math:`\Delta\dot\beta` terms moved to the left and substituted (R19, R20). The sensor
    errors (R13): :math:`\varepsilon_g` beside :math:`\Delta\omega^b` in (64) and (89),
    :math:`\varepsilon_a` beside :math:`\Delta f^b` in (65); not in (86)-(88)."""
    if abs(beta) > 0 or any(abs(w) > 0 for w in omega) or abs(roll) > 0:
        raise InputError("the hand-derived model (71)-(73), (83)-(85) holds at a symmetric "
                         "steady reference only (beta = 0, omega = 0, wings level; digest R21)")
    a = ac.aero
    m, S, b, c = ac.mass, ac.wing_area, ac.span, ac.chord
    Jx, Jy, Jz, Jxz = ac.Jx, ac.Jy, ac.Jz, ac.Jxz
    ref = reference_quantities(ac, V, alpha, theta, u, rho, g)
    Q, CD, CL, CM = ref["Q"], ref["CD"], ref["CL"], ref["CM"]
    fw, gw, gb = ref["fw"], ref["gw"], ref["gb"]
    qbar = 0.5 * rho * V**2
    hc, hb = c / (2 * V), b / (2 * V)
    if approx.S7:  # alpha0 -> 0 forms of (71)-(73) (Nelson's stability-axis derivatives / m)
        ca_, sa = 1.0, 0.0
    else:
        ca_, sa = math.cos(alpha), math.sin(alpha)
    # C_XV = V dC_X/dV at the reference (file: V_ref dC_X/dV)
    CDV, CLV, CMV = (a[k] * V / ac.speed_ref for k in ("CD_V", "CL_V", "CM_V"))
    # the reference C_D, C_L in both forms (Nelson's C_D0, C_L0 are the reference-flight
    # values, not the alpha = 0 ones)
    CD_r, CL_r = CD, CL
    d = {}
    # (71): f_xb
    d["fxb_V"] = Q / V * (-(2 * CD_r + CDV) * ca_ + (2 * CL_r + CLV) * sa)
    d["fxb_alpha"] = Q * ((CL_r - a["CD_alpha"]) * ca_ + (CD_r + a["CL_alpha"]) * sa)
    d["fxb_de"] = Q * (-a["CD_de"] * ca_ + a["CL_de"] * sa)
    d["fxb_dth"] = ac.max_thrust / m
    d["fxb_q"] = Q * hc * (-a["CD_q"] * ca_ + a["CL_q"] * sa)  # not in (69): item S6
    d["fxb_adot"] = Q * hc * (-a["CD_adot"] * ca_ + a["CL_adot"] * sa)  # not in (69)
    # (72): f_yb
    d["fyb_beta"] = Q * (a["CY_beta"] - CD_r)
    d["fyb_bdot"] = Q * hb * a["CY_bdot"]
    d["fyb_p"] = Q * hb * a["CY_p"]
    d["fyb_r"] = Q * hb * a["CY_r"]
    d["fyb_da"] = Q * a["CY_da"]
    d["fyb_dr"] = Q * a["CY_dr"]
    # (73): f_zb
    d["fzb_V"] = Q / V * (-(2 * CL_r + CLV) * ca_ - (2 * CD_r + CDV) * sa)
    d["fzb_alpha"] = Q * (-(a["CL_alpha"] + CD_r) * ca_ + (CL_r - a["CD_alpha"]) * sa)
    d["fzb_adot"] = -Q * hc * (a["CL_adot"] * ca_ + a["CD_adot"] * sa)
    d["fzb_q"] = -Q * hc * (a["CL_q"] * ca_ + a["CD_q"] * sa)
    d["fzb_de"] = -Q * (a["CL_de"] * ca_ + a["CD_de"] * sa)
    if approx.S6:
        d["fxb_q"] = d["fxb_adot"] = 0.0
    # (83)-(85), moments per unit inertia
    qSb, qSc = qbar * S * b, qbar * S * c
    L = {"beta": qSb / Jx * a["Cl_beta"], "bdot": qSb * hb / Jx * a["Cl_bdot"],
         "p": qSb * hb / Jx * a["Cl_p"], "r": qSb * hb / Jx * a["Cl_r"],
         "da": qSb / Jx * a["Cl_da"], "dr": qSb / Jx * a["Cl_dr"]}
    N = {"beta": qSb / Jz * a["CN_beta"], "bdot": qSb * hb / Jz * a["CN_bdot"],
         "p": qSb * hb / Jz * a["CN_p"], "r": qSb * hb / Jz * a["CN_r"],
         "da": qSb / Jz * a["CN_da"], "dr": qSb / Jz * a["CN_dr"]}
    M = {"V": qSc / (V * Jy) * (2 * CM + CMV), "alpha": qSc / Jy * a["CM_alpha"],
         "adot": qSc * hc / Jy * a["CM_adot"], "q": qSc * hc / Jy * a["CM_q"],
         "de": qSc / Jy * a["CM_de"]}
    d.update({f"L_{k}": v for k, v in L.items()})
    d.update({f"N_{k}": v for k, v in N.items()})
    d.update({f"M_{k}": v for k, v in M.items()})

    # index maps: z = [V, beta, alpha, p, q, r, phix, phiy, phiz]; u = [da, de, dr, dth]
    iV, iB, iA, ip, iq, ir = 0, 1, 2, 3, 4, 5
    # Delta f^b of (70) as rows over (z | u | alpha-dot, beta-dot)
    nz, nu_ = 9, 4
    IAD, IBD = nz + nu_, nz + nu_ + 1

    def row():
        return np.zeros(nz + nu_ + 2)

    dfx, dfy, dfz = row(), row(), row()
    dfx[iV], dfx[iA], dfx[nz + 1], dfx[nz + 3] = (d["fxb_V"], d["fxb_alpha"], d["fxb_de"],
                                                  d["fxb_dth"])
    dfx[iq], dfx[IAD] = d["fxb_q"], d["fxb_adot"]
    dfy[iB], dfy[IBD], dfy[ip], dfy[ir] = d["fyb_beta"], d["fyb_bdot"], d["fyb_p"], d["fyb_r"]
    dfy[nz + 0], dfy[nz + 2] = d["fyb_da"], d["fyb_dr"]
    dfz[iV], dfz[iA], dfz[IAD], dfz[iq], dfz[nz + 1] = (d["fzb_V"], d["fzb_alpha"],
                                                        d["fzb_adot"], d["fzb_q"], d["fzb_de"])
    df = np.vstack([dfx, dfy, dfz])
    # C_b^w: (48) or exact (item S1)
    if approx.S1:
        C = np.array([[1.0, beta, alpha], [-beta, 1.0, 0.0], [-alpha, 0.0, 1.0]])
    else:
        C = ref["C_exact"]
    # omega_1,2,3 of (51) at the reference: zero (omega_0 = 0, alpha-dot_0 = beta-dot_0 = 0)
    w1 = w2 = w3 = 0.0
    # (63): C_b^w G^b phi, as a 3 x 3 matrix on phi
    CGphi = C @ _skew(gb)
    # (64): V^w C_b^w d omega, V^w = [v^w x] (55)
    Vw = _skew([V, 0.0, 0.0])
    VC = Vw @ C
    R = np.zeros((9, nz + nu_ + 2))
    # (74): dV-dot
    R[0, iA] += fw[2] + gw[2]
    R[0, iB] += fw[1] + gw[1]
    R[0, 6:9] += CGphi[0]
    R[0] += C[0] @ df
    # (75): V dbeta-dot
    R[1, iV] += -w3
    R[1, iA] += V * w1
    R[1, iB] += -(fw[0] + gw[0])
    R[1, 6:9] += CGphi[1]
    R[1, 3:6] += VC[1]
    R[1] += C[1] @ df
    R[1] /= V
    # (76): V dalpha-dot
    R[2, iV] += w2
    R[2, iB] += -V * w1
    R[2, iA] += -(fw[0] + gw[0])
    R[2, 6:9] += CGphi[2]
    R[2, 3:6] += VC[2]
    R[2] += C[2] @ df
    R[2] /= V
    # (86)-(88) with (81), (82): omega_0 = 0, so the gyroscopic terms of (79) vanish
    gam = Jx * Jz - Jxz**2
    lat = {"beta": iB, "bdot": IBD, "p": ip, "r": ir, "da": nz + 0, "dr": nz + 2}
    for k, col in lat.items():
        R[3, col] += (Jx * Jz * L[k] + Jxz * Jz * N[k]) / gam
        R[5, col] += (Jxz * Jx * L[k] + Jx * Jz * N[k]) / gam
    for k, col in {"V": iV, "alpha": iA, "adot": IAD, "q": iq, "de": nz + 1}.items():
        R[4, col] += M[k]
    # (89): phi-dot = -Omega phi + d omega (Omega = 0 at the reference)
    R[6:9, 3:6] += np.eye(3)
    R[6:9, 6:9] += -_skew(np.zeros(3))
    # implicit rates: z-dot = R0 [z; u] + R_ad alpha-dot + R_bd beta-dot, alpha-dot = z-dot[2]
    lhs = np.eye(9)
    lhs[:, iA] -= R[:, IAD]
    lhs[:, iB] -= R[:, IBD]
    sol = np.linalg.solve(lhs, R[:, :nz + nu_])
    A, B = sol[:, :nz], sol[:, nz:]
    # sensor errors (R13): (64)/(89) for eps_g, (65) for eps_a; navigation rows only
    E_g = np.zeros((9, 3))
    E_g[1] = VC[1] / V
    E_g[2] = VC[2] / V
    E_g[6:9] = np.eye(3)
    E_a = np.zeros((9, 3))
    E_a[0] = C[0]
    E_a[1] = C[1] / V
    E_a[2] = C[2] / V
    return HandModel(A, B, E_g, E_a, d)
