r"""Approach-corridor constraints: one typed class per kind, each a pure CasADi margin.

Each ``*_margin`` function returns a scalar expression that is **>= 0 where the constraint
holds**, in physical units (m, m/s or m/s^2), so that the same function gives the NLP row,
the margin report and the dense check between nodes. Positions are chaser relative to target
in LVLH (x along V-bar, y = -orbit normal, z toward the Earth centre), ``r_ct_lvlh`` [m],
velocities ``v_ct_lvlh`` [m/s] (rate in LVLH), the applied specific force ``a_cmd_lvlh``
[m/s^2].

Norms that may vanish use :math:`\|d\|_\epsilon = \sqrt{d\cdot d + \epsilon^2}` with a length
``eps`` far below any tolerance (the OCP passes 1e-6 of the problem's range scale; reports pass
0). Since :math:`\|d\|_\epsilon \ge \|d\|`, each smoothed form is a slightly *tighter*
constraint than the exact one: a point that satisfies it satisfies the exact constraint.

The classes (:class:`ApproachCone`, :class:`KeepOutSphere`, :class:`KeepOutEllipsoid`,
:class:`ClosingSpeed`, :class:`PlumeImpingement`) carry their geometry as *parameters*: the
OCP declares one NLP parameter per geometry field, so that a built solver is re-solved with a
new corridor without being rebuilt. :meth:`PathConstraint.margin` takes the quantities it needs
by name (``r_ct_lvlh``, ``v_ct_lvlh``, ``a_cmd_lvlh``, asked of the model by the OCP) and the
geometry values (numbers or symbols) by field name.

Source: not in the seeds (Henderson 1992 gives the dynamics, not corridor constraints). The
forms are the standard ones of the rendezvous-guidance literature, e.g. Fehse, *Automated
Rendezvous and Docking of Spacecraft* (2003) §5 (approach cones, keep-out zones, closing-speed
profiles, plume impingement).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any, ClassVar

import casadi as ca
import numpy as np

__all__ = [
    "CONSTRAINT_TYPES",
    "ApproachCone",
    "ClosingSpeed",
    "KeepOutEllipsoid",
    "KeepOutSphere",
    "PathConstraint",
    "PlumeImpingement",
    "approach_cone_margin",
    "closing_speed",
    "closing_speed_margin",
    "keep_out_ellipsoid_margin",
    "keep_out_sphere_margin",
    "plume_margin",
]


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
    a_min = ca.mmin(ca.vertcat(semi_axes[0], semi_axes[1], semi_axes[2]))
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


# --------------------------------------------------------------------------------------------
# Typed constraint objects
# --------------------------------------------------------------------------------------------

#: Where a path constraint is enforced: ``"nodes"`` (the transcription's points only) or
#: ``"dense"`` (also between them: the margin is tightened until the check on the verified
#: trajectory, at ``dense_points`` per interval, holds).
ENFORCE = ("nodes", "dense")


@dataclass(frozen=True)
class PathConstraint:
    """A constraint that holds along the path, inside ``[from_time_s, to_time_s]``.

    Subclasses declare ``kind`` (the file's ``kind``), ``unit`` of the margin, ``scale_kind``
    (``"range"``, ``"velocity"`` or ``"accel"``: the OCP scale that makes its row O(1)),
    ``needs`` (the model quantities :meth:`margin` takes) and ``geometry`` (the fields that
    become NLP parameters).
    """

    index: int
    from_time_s: float = 0.0
    to_time_s: float = math.inf
    enforce: str = "nodes"

    kind: ClassVar[str] = ""
    unit: ClassVar[str] = "m"
    scale_kind: ClassVar[str] = "range"
    needs: ClassVar[tuple[str, ...]] = ("r_ct_lvlh",)
    geometry: ClassVar[tuple[str, ...]] = ()
    #: enforced only where the trajectory is inside ``range_m`` (rows added as it gets there)
    range_gated: ClassVar[bool] = False

    @property
    def label(self) -> str:
        return f"{self.kind} (constraint[{self.index}])"

    @property
    def params(self) -> dict[str, Any]:
        """Every field by name (geometry, window, ...), as the problem file gave it in SI."""
        return {f.name: getattr(self, f.name) for f in fields(self) if f.name != "index"}

    @property
    def state_only(self) -> bool:
        """Depends on the state alone (so a boundary state can be checked against it)."""
        return "a_cmd_lvlh" not in self.needs

    def geometry_values(self) -> dict[str, np.ndarray]:
        """Numeric value of each geometry field (the NLP parameters' values)."""
        return {g: np.atleast_1d(np.asarray(getattr(self, g), float)) for g in self.geometry}

    def in_window(self, t: float, horizon: float, tol: float = 1e-9) -> bool:
        tol = tol * horizon
        return self.from_time_s - tol <= t <= self.to_time_s + tol

    def margin(self, q: Mapping[str, Any], g: Mapping[str, Any] | None = None,
               eps: float = 0.0, eps_a: float = 0.0):
        """Margin (>= 0 where it holds) at the point whose quantities are ``q`` (by name),
        with geometry ``g`` (by field name; default: this object's own numbers)."""
        g = self._geometry(g)
        return self._margin(q, g, eps, eps_a)

    def margin_function(self, eps: float = 0.0, eps_a: float = 0.0) -> ca.Function:
        """``rvd_<kind>_margin(r_ct_lvlh, v_ct_lvlh, a_cmd_lvlh) -> margin`` with this
        object's geometry (for numeric checks, e.g. ``.map`` over a dense trajectory)."""
        q = {name: ca.SX.sym(name, 3) for name in ("r_ct_lvlh", "v_ct_lvlh", "a_cmd_lvlh")}
        m = self.margin(q, None, eps, eps_a)
        return ca.Function(f"rvd_{self.kind.replace('-', '_')}_margin", list(q.values()), [m],
                           list(q), ["margin"])

    def _geometry(self, g):
        if g is None:
            return {k: ca.DM(v) for k, v in self.geometry_values().items()}
        return g

    def _margin(self, q, g, eps, eps_a):  # pragma: no cover - abstract
        raise NotImplementedError


@dataclass(frozen=True)
class ApproachCone(PathConstraint):
    """Inside the cone about unit ``axis`` from ``apex_m`` with ``half_angle_rad``."""

    apex_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    axis: tuple[float, float, float] = (-1.0, 0.0, 0.0)
    half_angle_rad: float = math.radians(10.0)

    kind: ClassVar[str] = "approach-cone"
    geometry: ClassVar[tuple[str, ...]] = ("apex_m", "axis", "half_angle_rad")

    def _margin(self, q, g, eps, eps_a):
        return approach_cone_margin(q["r_ct_lvlh"], g["apex_m"], g["axis"],
                                    g["half_angle_rad"], eps)

    def cone(self, q, g, tightening=0.0):
        r"""The constraint as a second-order cone :math:`\|v\| \le t`:
        :math:`\|r - a\| \le ((r - a)\cdot\hat e - \delta) / \cos\alpha` (convex for
        :math:`\alpha < 90^\circ`; ``tightening`` :math:`\delta \ge 0` moves it inward)."""
        d = q["r_ct_lvlh"] - g["apex_m"]
        return (ca.dot(d, g["axis"]) - tightening) / ca.cos(g["half_angle_rad"]), d


@dataclass(frozen=True)
class KeepOutSphere(PathConstraint):
    """Outside the sphere of ``radius_m`` about ``center_m``."""

    center_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    radius_m: float = 1.0

    kind: ClassVar[str] = "keep-out-sphere"
    geometry: ClassVar[tuple[str, ...]] = ("center_m", "radius_m")

    def _margin(self, q, g, eps, eps_a):
        return keep_out_sphere_margin(q["r_ct_lvlh"], g["center_m"], g["radius_m"], eps)

    def semi_axes(self) -> np.ndarray:
        return np.full(3, self.radius_m)


@dataclass(frozen=True)
class KeepOutEllipsoid(PathConstraint):
    """Outside the LVLH-axis-aligned ellipsoid with ``semi_axes_m`` about ``center_m``."""

    center_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    semi_axes_m: tuple[float, float, float] = (1.0, 1.0, 1.0)

    kind: ClassVar[str] = "keep-out-ellipsoid"
    geometry: ClassVar[tuple[str, ...]] = ("center_m", "semi_axes_m")

    def _margin(self, q, g, eps, eps_a):
        return keep_out_ellipsoid_margin(q["r_ct_lvlh"], g["center_m"], g["semi_axes_m"], eps)

    def semi_axes(self) -> np.ndarray:
        return np.asarray(self.semi_axes_m, float)


@dataclass(frozen=True)
class ClosingSpeed(PathConstraint):
    """Closing speed toward ``point_m`` at most ``slope_1_s * range + offset_m_s``."""

    slope_1_s: float = 0.0
    offset_m_s: float = 0.0
    point_m: tuple[float, float, float] = (0.0, 0.0, 0.0)

    kind: ClassVar[str] = "closing-speed"
    unit: ClassVar[str] = "m/s"
    scale_kind: ClassVar[str] = "velocity"
    needs: ClassVar[tuple[str, ...]] = ("r_ct_lvlh", "v_ct_lvlh")
    geometry: ClassVar[tuple[str, ...]] = ("slope_1_s", "offset_m_s", "point_m")

    def _margin(self, q, g, eps, eps_a):
        return closing_speed_margin(q["r_ct_lvlh"], q["v_ct_lvlh"], g["point_m"],
                                    g["slope_1_s"], g["offset_m_s"], eps)


@dataclass(frozen=True)
class PlumeImpingement(PathConstraint):
    """Within ``range_m`` of ``point_m``: no exhaust aimed within ``half_angle_rad`` of it."""

    range_m: float = 1.0
    half_angle_rad: float = math.radians(45.0)
    point_m: tuple[float, float, float] = (0.0, 0.0, 0.0)

    kind: ClassVar[str] = "plume-impingement"
    unit: ClassVar[str] = "m/s^2"
    scale_kind: ClassVar[str] = "accel"
    needs: ClassVar[tuple[str, ...]] = ("r_ct_lvlh", "a_cmd_lvlh")
    geometry: ClassVar[tuple[str, ...]] = ("half_angle_rad", "point_m")
    range_gated: ClassVar[bool] = True

    def _margin(self, q, g, eps, eps_a):
        return plume_margin(q["r_ct_lvlh"], q["a_cmd_lvlh"], g["point_m"], g["half_angle_rad"],
                            eps, eps_a)

    def inside(self, r_ct_lvlh: np.ndarray, factor: float = 1.0) -> np.ndarray:
        """Which positions (rows of an (n, 3) array) are within ``factor * range_m``."""
        d = np.atleast_2d(r_ct_lvlh) - np.asarray(self.point_m)
        return np.linalg.norm(d, axis=1) <= factor * self.range_m


#: kind -> class (the problem file's ``[[constraint]] kind``)
CONSTRAINT_TYPES: dict[str, type[PathConstraint]] = {
    cls.kind: cls for cls in (ApproachCone, KeepOutSphere, KeepOutEllipsoid, ClosingSpeed,
                              PlumeImpingement)
}
