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


class Ephemeris:
    """The reference (target) orbit, propagated on demand with CVODES and cached.

    ``state(t)`` gives ``(r_tgt_eci, v_tgt_eci, greenwich_angle)`` (7,) at time ``t`` [s],
    integrating from the latest cached time not after ``t`` (requests in increasing time,
    as a transcription makes them, cost one short integration each). The geodesic point
    feels gravity only (Henderson's :math:`A_o = 0`); the Greenwich angle advances at the
    Earth rate.
    """

    def __init__(self, field, x_tgt0_eci, greenwich_angle0: float = 0.0,
                 rtol: float = 1e-12, atol: float = 1e-7):
        from rvd.dynamics.relative_motion import inertial_point_function
        from rvd.integrators import truth_step_function

        self.field = field
        self._f = inertial_point_function(field)
        self._step = truth_step_function(self._f, rtol=rtol, atol=atol)
        self._times = [0.0]
        self._states = [np.r_[np.asarray(x_tgt0_eci, float), greenwich_angle0]]

    def state(self, t: float) -> np.ndarray:
        t = float(t)
        if t < 0:
            raise ValueError(f"ephemeris time must be >= 0, got {t}")
        import bisect

        i = bisect.bisect_right(self._times, t) - 1
        t_i, x_i = self._times[i], self._states[i]
        if t == t_i:
            return x_i.copy()
        x = np.asarray(self._step(x_i, np.zeros(3), np.zeros(0), t - t_i)).ravel()
        self._times.insert(i + 1, t)
        self._states.insert(i + 1, x)
        return x.copy()
