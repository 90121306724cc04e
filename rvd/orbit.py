"""Keplerian elements of the target (reference) orbit -> ECI state.

Not in the seeds (Henderson starts from a given geodesic state); standard two-body relations,
e.g. Vallado, *Fundamentals of Astrodynamics and Applications* (2013), Algorithm 10 (COE2RV).
"""

from __future__ import annotations

import math

import numpy as np

from rvd import frames


def state_from_elements(a: float, e: float, inclination: float, raan: float,
                        arg_perigee: float, true_anomaly: float, mu: float) -> np.ndarray:
    r"""ECI position and velocity (6,) from classical elements (angles in rad).

    .. math::
        p = a(1-e^2),\quad r_{pf} = \frac{p}{1+e\cos\nu}(\cos\nu, \sin\nu, 0),\quad
        v_{pf} = \sqrt{\mu/p}\,(-\sin\nu,\ e+\cos\nu,\ 0),

        x_{eci} = \big(R_3(\Omega)^T R_1(i)^T R_3(\omega)^T\big)\, x_{pf}
    """
    p = a * (1.0 - e * e)
    cnu, snu = math.cos(true_anomaly), math.sin(true_anomaly)
    r_pf = p / (1.0 + e * cnu) * np.array([cnu, snu, 0.0])
    v_pf = math.sqrt(mu / p) * np.array([-snu, e + cnu, 0.0])
    C_eci_from_pf = (np.asarray(frames.rot3(arg_perigee)) @ np.asarray(frames.rot1(inclination))
                     @ np.asarray(frames.rot3(raan))).T
    return np.concatenate([C_eci_from_pf @ r_pf, C_eci_from_pf @ v_pf])


def mean_motion(a: float, mu: float) -> float:
    """n = sqrt(mu / a^3) [rad/s]."""
    return math.sqrt(mu / a**3)
