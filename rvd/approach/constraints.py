r"""Approach-corridor constraints as pure CasADi functions of the relative state.

Each ``*_margin`` returns a scalar expression that is **>= 0 where the constraint holds**, in
physical units (m, or m/s for the closing speed), so that the same function gives the NLP row
and the margin report. Positions are chaser relative to target in LVLH
(x along V-bar, y = -orbit normal, z toward the Earth centre), ``r_ct_lvlh`` [m], velocities
``v_ct_lvlh`` [m/s] (rate in LVLH).

Norms that may vanish use :math:`\|d\|_\epsilon = \sqrt{d\cdot d + \epsilon^2}` with a length
``eps`` far below any tolerance (the caller passes 1e-6 of the problem's range scale). Since
:math:`\|d\|_\epsilon \ge \|d\|`, each smoothed form is a slightly *tighter* constraint than
the exact one: a point that satisfies it satisfies the exact constraint.

Source: not in the seeds (Henderson 1992 gives the dynamics, not corridor constraints). The
forms are the standard ones of the rendezvous-guidance literature, e.g. Fehse, *Automated
Rendezvous and Docking of Spacecraft* (2003) §5 (approach cones, keep-out zones, closing-speed
profiles, plume impingement).
"""

from __future__ import annotations

import casadi as ca


def _norm_eps(d, eps):
    return ca.sqrt(ca.dot(d, d) + eps * eps)


def approach_cone_margin(r_ct_lvlh, apex, axis, half_angle, eps):
    r"""Inside the cone of half angle :math:`\alpha` about unit ``axis`` from ``apex`` [m].

    .. math:: m = (r-a)\cdot\hat e - \cos\alpha\,\|r-a\|_\epsilon \ \ge 0
    """
    d = r_ct_lvlh - apex
    return ca.dot(d, axis) - ca.cos(half_angle) * _norm_eps(d, eps)


def keep_out_sphere_margin(r_ct_lvlh, center, radius, eps):
    r"""Outside the sphere of ``radius`` about ``center`` [m]:
    :math:`m = \|r-c\|_\epsilon - R \ge 0` (exact to :math:`\epsilon^2/2R`)."""
    return _norm_eps(r_ct_lvlh - center, eps) - radius


def keep_out_ellipsoid_margin(r_ct_lvlh, center, semi_axes, eps):
    r"""Outside the axis-aligned (LVLH) ellipsoid with ``semi_axes`` about ``center``.

    .. math:: m = a_{min}\Big(\sqrt{\textstyle\sum_i ((r_i-c_i)/a_i)^2 + \epsilon^2} - 1\Big)
              \ \ge 0

    scaled by the smallest semi-axis so that the margin is roughly in metres (exact along the
    shortest axis).
    """
    d = r_ct_lvlh - center
    q = ca.vertcat(d[0] / semi_axes[0], d[1] / semi_axes[1], d[2] / semi_axes[2])
    a_min = min(float(a) for a in semi_axes)
    return a_min * (ca.sqrt(ca.dot(q, q) + (eps / a_min) ** 2) - 1)


def closing_speed(r_ct_lvlh, v_ct_lvlh, point, eps):
    r"""Closing speed toward ``point`` [m/s]: :math:`v_c = -\frac{d}{dt}\|r-p\|
    = -\frac{(r-p)\cdot v}{\|r-p\|}`."""
    d = r_ct_lvlh - point
    return -ca.dot(d, v_ct_lvlh) / _norm_eps(d, eps)


def closing_speed_margin(r_ct_lvlh, v_ct_lvlh, point, slope, offset, eps):
    r"""Closing speed bounded by range: :math:`m = k\,\|r-p\| + v_0 - v_c \ge 0` [m/s]."""
    d = r_ct_lvlh - point
    return slope * _norm_eps(d, eps) + offset - closing_speed(r_ct_lvlh, v_ct_lvlh, point, eps)


def plume_margin(r_ct_lvlh, a_cmd_lvlh, point, half_angle, eps_r, eps_a):
    r"""Exhaust (:math:`-a`) pointing away from the direction to ``point`` by more than
    :math:`\alpha`, as an acceleration [m/s^2]:

    .. math::
        m = \cos\alpha\,\|a\|_{\epsilon_a} - \frac{a\cdot(r-p)}{\|r-p\|_{\epsilon_r}} \ \ge 0

    (the exhaust direction :math:`-\hat a` makes an angle above :math:`\alpha` with the
    direction to the target :math:`-\widehat{(r-p)}`). Zero thrust satisfies it.
    """
    d = r_ct_lvlh - point
    return ca.cos(half_angle) * _norm_eps(a_cmd_lvlh, eps_a) - ca.dot(a_cmd_lvlh, d) / _norm_eps(
        d, eps_r)
