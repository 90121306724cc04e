r"""Frames and transformations of the rigid rocket (Cornelisse, Schoyer & Wakker, §4.1).

Frames (tokens of :mod:`rvd.frames`' grammar):

* ``eci``: inertial geocentric equatorial :math:`XYZ` (X to the vernal equinox, Z along the
  spin axis, north), Cornelisse Eq. (4.1-1);
* ``ecef``: rotating geocentric :math:`X_GY_GZ_G` (X_G in the Greenwich meridian, Z_G = Z),
  Eq. (4.1-2);
* ``ned``: vehicle-centred horizontal :math:`X_HY_HZ_H` (north, east, down; origin at the
  centre of mass), Eq. (4.1-3);
* ``body``: vehicle frame :math:`xyz` (x along the symmetry axis, forward; y, z principal
  axes), Eq. (4.1-4).

The book's :math:`\mathbf E_a = A\,\mathbf E_b` acts on unit vectors; with column vectors of
components it reads :math:`x^{(a)} = A\,x^{(b)}` (rigid_rocket.md §0), so the book's matrices are
the ``C_<to>_from_<from>`` of the code: :math:`A_G` = ``C_ecef_from_eci``, :math:`A_{HG}` =
``C_ned_from_ecef``, :math:`A_{VH}` = ``C_body_from_ned``, :math:`A_V` = ``C_body_from_eci``.

Euler angles (yaw :math:`\psi`, pitch :math:`\theta`, bank :math:`\phi`, 3-2-1) are singular at
:math:`\theta = \pm 90^\circ`: :func:`euler_angles_from_dcm` returns ``cos(pitch)`` with them and
the numeric :func:`euler_angles` flags the singular samples (yaw and bank reported as NaN there),
so the singularity is reported, never hidden.

Source: cornelisse_rigid_rocket_eom_ch4 Eqs. (4.1-5)-(4.1-18), (4.3-10)-(4.3-12) as in
../shared/equations/rigid_rocket.md §3, §6.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from rvd import frames

__all__ = [
    "C_body_from_ned", "C_ecef_from_eci", "C_ned_from_ecef", "C_ned_from_eci",
    "EULER_SINGULAR_COS", "euler_angles", "euler_angles_from_dcm", "greenwich_hour_angle",
    "latitude_longitude", "orthogonality_error", "orthogonality_residual",
]

#: |cos(pitch)| below which yaw and bank are reported as undefined (pitch within ~0.06 deg of
#: +-90 deg): there A_VH depends on bank -+ yaw only (rigid_rocket.md §3c).
EULER_SINGULAR_COS = 1e-3


def greenwich_hour_angle(t, omega_earth, t0=0.0, h_g0=0.0):
    r"""Greenwich hour angle of the vernal equinox. Cornelisse Eq. (4.1-5) (with an epoch
    angle :math:`H_{G0}`, rigid_rocket.md §3a implementation note).

    .. math:: H_G = H_{G0} + \omega_e\,(t - t_0)
    """
    return h_g0 + omega_earth * (t - t0)


def C_ecef_from_eci(h_g):
    r""":math:`A_G = R_3(H_G)`. Cornelisse Eqs. (4.1-6), (4.1-7)."""
    return frames.rot3(h_g)


def C_ned_from_ecef(latitude, longitude):
    r""":math:`A_{HG} = R_2(-\pi/2 - \Phi)\,R_3(\Lambda)`, rows north, east, down in ECEF
    components. Cornelisse Eqs. (4.1-8), (4.1-9).

    .. math::
        A_{HG}=\begin{bmatrix}
        -\sin\Phi\cos\Lambda & -\sin\Phi\sin\Lambda & \cos\Phi\\
        -\sin\Lambda & \cos\Lambda & 0\\
        -\cos\Phi\cos\Lambda & -\cos\Phi\sin\Lambda & -\sin\Phi\end{bmatrix}
    """
    return frames.rot2(-np.pi / 2 - latitude) @ frames.rot3(longitude)


def C_ned_from_eci(r_eci):
    r""":math:`A_H = A_{HG}A_G = A_{HG}(\Phi, \Lambda + H_G)` of the CM position ``r_eci``
    (rigid_rocket.md §7 step 1): the geocentric latitude and the *inertial* longitude
    :math:`\operatorname{atan2}(Y, X)` of the position fix the horizontal frame, no clock needed."""
    rho = ca.sqrt(r_eci[0] ** 2 + r_eci[1] ** 2)
    latitude = ca.atan2(r_eci[2], rho)
    lon_inertial = ca.atan2(r_eci[1], r_eci[0])
    return C_ned_from_ecef(latitude, lon_inertial)


def C_body_from_ned(yaw, pitch, bank):
    r""":math:`A_{VH} = R_1(\phi)R_2(\theta)R_3(\psi)`. Cornelisse Eqs. (4.1-10), (4.1-11).

    .. math::
        A_{VH}=\begin{bmatrix}
        c\theta c\psi & c\theta s\psi & -s\theta\\
        -c\phi s\psi+s\phi s\theta c\psi & c\phi c\psi+s\phi s\theta s\psi & s\phi c\theta\\
        s\phi s\psi+c\phi s\theta c\psi & -s\phi c\psi+c\phi s\theta s\psi & c\phi c\theta
        \end{bmatrix}
    """
    return frames.dcm_from_euler321(yaw, pitch, bank)


def euler_angles_from_dcm(C_body_from_ned):
    r"""``(yaw, pitch, bank, cos_pitch)`` of :math:`A_{VH}` (rigid_rocket.md §3c inverse):
    :math:`\psi = \operatorname{atan2}(a_{12}, a_{11})`, :math:`\theta = -\arcsin a_{13}`,
    :math:`\phi = \operatorname{atan2}(a_{23}, a_{33})`. ``cos_pitch`` :math:`=\sqrt{a_{11}^2 +
    a_{12}^2}` tells how far the attitude is from the singularity (yaw and bank are not defined
    when it is 0)."""
    angles = frames.euler321_from_dcm(C_body_from_ned)
    cos_pitch = ca.sqrt(C_body_from_ned[0, 0] ** 2 + C_body_from_ned[0, 1] ** 2)
    return ca.vertcat(angles, cos_pitch)


def euler_angles(C_body_from_ned: np.ndarray) -> tuple[float, float, float, bool]:
    """Numeric ``(yaw, pitch, bank, singular)`` [rad] of a 3x3 ``C_body_from_ned``; at the
    singularity (``|cos pitch| < EULER_SINGULAR_COS``) yaw and bank are NaN and ``singular`` is
    True."""
    C = np.asarray(C_body_from_ned, float)
    cos_pitch = float(np.hypot(C[0, 0], C[0, 1]))
    pitch = float(-np.arcsin(np.clip(C[0, 2], -1.0, 1.0)))
    if cos_pitch < EULER_SINGULAR_COS:
        return float("nan"), pitch, float("nan"), True
    return (float(np.arctan2(C[0, 1], C[0, 0])), pitch, float(np.arctan2(C[1, 2], C[2, 2])),
            False)


def latitude_longitude(r_ecef):
    r"""``(R_cm, latitude, longitude)`` of an Earth-fixed position. Cornelisse Eq. (4.3-12)
    (the longitude part reconstructed, rigid_rocket.md §6):

    .. math::
        R_{cm} = |r|,\quad \Phi = \arcsin(Z_G / R_{cm}),\quad
        \Lambda = \operatorname{atan2}(Y_G, X_G)
    """
    radius = ca.norm_2(r_ecef)
    latitude = ca.asin(r_ecef[2] / radius)
    longitude = ca.atan2(r_ecef[1], r_ecef[0])
    return ca.vertcat(radius, latitude, longitude)


def orthogonality_residual(C):
    r"""The six independent entries (upper triangle) of :math:`A_VA_V^T - U`. Cornelisse
    Eq. (4.1-17): zero for an exact direction-cosine matrix."""
    B = C @ C.T - ca.DM.eye(3)
    return ca.vertcat(B[0, 0], B[0, 1], B[0, 2], B[1, 1], B[1, 2], B[2, 2])


def orthogonality_error(C):
    r""":math:`\varepsilon = \max_{ij}|(A_VA_V^T - U)_{ij}|`, the integration-accuracy monitor
    of Cornelisse Eq. (4.1-17) (rigid_rocket.md §8): necessary, not sufficient (it cannot see an
    error along the rotation manifold)."""
    res = orthogonality_residual(C)
    out = ca.fabs(res[0])
    for i in range(1, 6):
        out = ca.fmax(out, ca.fabs(res[i]))
    return out
