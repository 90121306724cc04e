"""Human-facing output of a solved approach: summary table, JSON file, figure.

Files are written atomically through :mod:`rvd.outputs` (a command writing several files at
once gives the paths of an :class:`rvd.outputs.OutputSet`'s temporaries, which these
functions then fill in directly)."""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import json
import math
import warnings
from pathlib import Path

import numpy as np

from rvd.approach.solve import ApproachResult
from rvd.errors import InputError
from rvd.outputs import FIGURE_FORMATS, atomic_write, figure_format, printable


def _jsonable(obj):
    """``obj`` with non-finite floats as null, numpy values as plain lists and numbers, and
    dataclass values (a trajectory kept in ``verification``) as dicts of their fields."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return _jsonable({f.name: getattr(obj, f.name) for f in dataclasses.fields(obj)})
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return _jsonable(obj.item())
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_jsonable(v) for v in obj]
    return obj


def result_json_text(result: ApproachResult) -> str:
    """The pinned JSON of a result (:meth:`ApproachResult.to_json`) as text; NaN/inf as null."""
    return json.dumps(_jsonable(result.to_json()), indent=1, allow_nan=False) + "\n"


def write_json(result: ApproachResult, path) -> None:
    """:func:`result_json_text` written atomically to ``path``."""
    text = result_json_text(result)
    atomic_write(path, lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))


# --------------------------------------------------------------------------------------------
# The figure
# --------------------------------------------------------------------------------------------

#: out-of-plane motion below this fraction of the range: the figure has no x-y panel
OUT_OF_PLANE_FRACTION = 1e-3
#: time ticks along the path: about this many per trajectory
TIME_TICKS = 8
#: the description in the title is cut to this many characters
TITLE_DESCRIPTION_CHARS = 80

_AXIS_LABEL = {0: "x, V-bar [m]", 1: "y, -orbit normal [m]", 2: "z, R-bar (toward Earth) [m]"}


def verified_of(result: ApproachResult):
    """The verified (truth-model) trajectory of ``result`` as ``(t_s, r_ct_lvlh)``, or None:
    ``result.verified_trajectory`` if the result carries one, else a trajectory kept in
    ``result.verification``."""
    traj = getattr(result, "verified_trajectory", None)
    if traj is None:
        for value in (getattr(result, "verification", None) or {}).values():
            if hasattr(value, "t_s") and (hasattr(value, "r_ct_lvlh") or hasattr(value, "x")):
                traj = value
                break
    return _verified_pair(traj)


def _verified_pair(traj):
    """(t, r) arrays from a pair, a DenseTrajectory-like object or a dict; None stays None."""
    if traj is None:
        return None
    if isinstance(traj, dict):
        t = traj.get("t_s")
        r = next((traj[k] for k in ("r_ct_lvlh", "position_m", "r_ct_lvlh_m") if k in traj),
                 None)
    elif isinstance(traj, tuple | list) and len(traj) == 2:
        t, r = traj
    else:
        t = getattr(traj, "t_s", None)
        r = getattr(traj, "r_ct_lvlh", None)
        if r is None and getattr(traj, "x", None) is not None:
            r = np.asarray(traj.x)[:, :3]
    if t is None or r is None:
        raise ValueError("verified trajectory: expected (t_s, r_ct_lvlh) arrays")
    t = np.asarray(t, float).ravel()
    r = np.asarray(r, float)
    if r.ndim != 2 or r.shape[0] != t.size or r.shape[1] < 3:
        raise ValueError(f"verified trajectory: t has {t.size} points, r has shape {r.shape}; "
                         "expected r of shape (n, 3)")
    return t, r[:, :3]


def has_out_of_plane_motion(r: np.ndarray, *more: np.ndarray | None) -> bool:
    """Some |y| (cross-track, LVLH) above :data:`OUT_OF_PLANE_FRACTION` of the range."""
    pts = np.vstack([np.asarray(a, float)[:, :3] for a in (r, *more) if a is not None])
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if pts.size == 0:
        return False
    scale = float(np.max(np.linalg.norm(pts, axis=1)))
    return scale > 0 and float(np.max(np.abs(pts[:, 1]))) > OUT_OF_PLANE_FRACTION * scale


@functools.lru_cache(maxsize=1)
def _font_charmap() -> frozenset[int]:
    from matplotlib import font_manager, ft2font

    path = font_manager.findfont(font_manager.FontProperties())
    return frozenset(ft2font.FT2Font(path).get_charmap())


def figure_text(text: str, limit: int | None = None) -> str:
    """``text`` safe for a matplotlib title: control characters escaped, characters the
    default font has no glyph for as ``?``, ``$`` not read as mathtext, cut to ``limit``
    characters with ``...``."""
    text = printable(text)
    if limit is not None and len(text) > limit:
        text = text[:max(limit - 3, 1)].rstrip() + "..."
    try:
        charmap = _font_charmap()
    except Exception:  # noqa: BLE001 - no font information: keep ASCII only
        charmap = frozenset(range(32, 127))
    text = "".join(ch if ord(ch) in charmap else "?" for ch in text)
    return text.replace("$", r"\$")


def figure_title(problem) -> str:
    """The figure title: the name, and the description cut to
    :data:`TITLE_DESCRIPTION_CHARS` characters."""
    name = figure_text(problem.name, 60)
    if not problem.description:
        return name
    desc = " ".join(str(problem.description).split())  # one line
    return f"{name}: {figure_text(desc, TITLE_DESCRIPTION_CHARS)}"


def draw_constraints(ax, problem, i: int, j: int, *, reach: float | None = None) -> np.ndarray:
    """Draw the constraint outlines of ``problem`` on ``ax`` in the plane of LVLH axes
    ``i``, ``j`` (0 = x, 1 = y, 2 = z): keep-out zones (their extent along the two axes),
    approach cones (edges drawn ``reach`` metres from the apex; default: twice the current
    axis extent), plume range. Returns the extreme points of what was drawn, (k, 2), for
    axis limits that show every shape whole."""
    from matplotlib.patches import Ellipse

    extremes: list[tuple[float, float]] = []

    def box(cx: float, cy: float, ax_i: float, ax_j: float) -> None:
        extremes.extend([(cx - ax_i, cy - ax_j), (cx + ax_i, cy + ax_j)])

    for c in problem.constraints:
        prm = c.params
        if c.kind in ("keep-out-sphere", "keep-out-ellipsoid"):
            ctr = prm["center_m"]
            semi = ((prm["radius_m"],) * 3 if c.kind == "keep-out-sphere"
                    else prm["semi_axes_m"])
            ax.add_patch(Ellipse((ctr[i], ctr[j]), 2 * semi[i], 2 * semi[j], fill=True,
                                 alpha=0.15, color="tab:red", label=figure_text(c.label),
                                 zorder=1))
            box(ctr[i], ctr[j], semi[i], semi[j])
        elif c.kind == "approach-cone":
            apex, axis = np.asarray(prm["apex_m"], float), np.asarray(prm["axis"], float)
            e = np.array([axis[i], axis[j]])
            if np.linalg.norm(e) < 1e-9:
                continue
            e = e / np.linalg.norm(e)
            alpha = prm["half_angle_rad"]
            length = reach if reach is not None else 2.0 * max(
                1.0, float(np.max(np.abs(ax.get_xlim() + ax.get_ylim()))))
            extremes.append((apex[i], apex[j]))
            for sgn in (1, -1):
                rot = np.array([[math.cos(sgn * alpha), -math.sin(sgn * alpha)],
                                [math.sin(sgn * alpha), math.cos(sgn * alpha)]])
                d = rot @ e * length
                ax.plot([apex[i], apex[i] + d[0]], [apex[j], apex[j] + d[1]], "--",
                        color="tab:green", lw=1, zorder=1,
                        label=figure_text(c.label) if sgn == 1 else None)
                extremes.append((apex[i] + d[0], apex[j] + d[1]))
        elif c.kind == "plume-impingement":
            ctr = prm["point_m"]
            ax.add_patch(Ellipse((ctr[i], ctr[j]), 2 * prm["range_m"], 2 * prm["range_m"],
                                 fill=False, ls=":", color="tab:orange",
                                 label=figure_text(c.label), zorder=1))
            box(ctr[i], ctr[j], prm["range_m"], prm["range_m"])
    return np.asarray(extremes, float).reshape(-1, 2)


def _time_ticks(ax, t: np.ndarray, r: np.ndarray, i: int, j: int) -> None:
    """A dot every ~N/TIME_TICKS nodes along the path, labelled with its time in minutes."""
    n = t.size - 1
    if n < 2:
        return
    step = max(1, round(n / TIME_TICKS))
    idx = np.arange(step, n - step // 2, step)
    if idx.size == 0:
        return
    ax.plot(r[idx, i], r[idx, j], ".", color="0.25", ms=5, zorder=4, label="time ticks [min]")
    for k in idx:
        ax.annotate(f"{(t[k] - t[0]) / 60:.3g}", (r[k, i], r[k, j]), xytext=(4, 4),
                    textcoords="offset points", fontsize=7, color="0.25", zorder=4)


def _trajectory_panel(ax, result: ApproachResult, i: int, j: int, verified, *,
                      equal: bool, legend: bool) -> None:
    p = result.problem
    t, r = result.t_s, result.position_m
    ax.plot(r[:, i], r[:, j], "-", color="tab:blue", lw=1.5, label="planned", zorder=3)
    pts = [r[:, [i, j]]]
    if verified is not None:
        vr = verified[1]
        ax.plot(vr[:, i], vr[:, j], "--", color="tab:orange", lw=1.2, zorder=3,
                label="verified (truth model)")
        pts.append(vr[:, [i, j]])
    _time_ticks(ax, t, r, i, j)
    ax.plot(r[0, i], r[0, j], "o", color="tab:blue", ms=7, zorder=5, label="start")
    ax.plot(0.0, 0.0, "*", color="tab:red", ms=10, zorder=5, label="target")
    # the hold point (the final state) is drawn over the target, hollow, and named
    end = r[-1, [i, j]]
    ax.plot(*end, "s", mfc="none", mec="k", mew=1.8, ms=12, zorder=6,
            label="hold point (final state)")
    tiny = 1e-9 * max(1.0, float(np.nanmax(np.abs(r))))  # round-off, not a position
    shown = [0.0 if abs(c) < tiny else c for c in end]
    ax.annotate(f"hold point ({shown[0]:.4g}, {shown[1]:.4g}) m", end, xytext=(-12, 16),
                textcoords="offset points", ha="right", fontsize=8, zorder=6,
                arrowprops=dict(arrowstyle="-", color="k", lw=0.8))
    for wp in p.waypoints:
        w = np.asarray(wp.position_m, float)
        ax.plot(w[i], w[j], "D", color="tab:purple", ms=7, zorder=6)
        ax.annotate(f"waypoint, t = {wp.time_s / 60:.3g} min", (w[i], w[j]), xytext=(6, -12),
                    textcoords="offset points", fontsize=7, color="tab:purple")
        pts.append(w[[i, j]].reshape(1, 2))
    pts.append(np.zeros((1, 2)))
    reach = 1.1 * max(1.0, float(np.nanmax(np.linalg.norm(np.vstack(pts), axis=1))))
    pts.append(draw_constraints(ax, p, i, j, reach=reach))
    allpts = np.vstack(pts)
    allpts = allpts[np.all(np.isfinite(allpts), axis=1)]
    # limits from everything drawn (trajectories, targets, whole constraint shapes): the
    # data limits, then autoscaled, so that an equal aspect widens them and never cuts
    lo, hi = allpts.min(axis=0), allpts.max(axis=0)
    flat = 1e-3 * max(float(np.max(hi - lo)), 1.0)  # a straight-line path: still some height
    ax.update_datalim(np.vstack([allpts, [lo - flat, hi + flat]]))
    ax.margins(0.05)
    if equal:
        ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()
    if j == 2:  # z toward the Earth centre: R-bar drawn downward
        ax.invert_yaxis()
    ax.set_xlabel(_AXIS_LABEL[i])
    ax.set_ylabel(_AXIS_LABEL[j])
    ax.grid(True, alpha=0.3)
    if legend:
        ax.legend(fontsize=7, loc="best" if allpts.shape[0] < 5000 else "upper left")


def result_figure(result: ApproachResult, *, verified=None):
    """The figure of a result (a :class:`matplotlib.figure.Figure`, no pyplot state).

    Top: the trajectory in the V-bar/R-bar plane (equal aspect, R-bar down), and beside it
    the V-bar/cross-track plane only if there is out-of-plane motion
    (:func:`has_out_of_plane_motion`); the planned path with time ticks, the ``verified``
    ``(t_s, r_ct_lvlh)`` truth trajectory dashed if given, the hold point drawn over the
    target and named, waypoints, every constraint shape whole. Bottom: the commanded
    acceleration, and the closing speed against range with any closing-speed limit."""
    from matplotlib.figure import Figure

    p = result.problem
    r, v, t = result.position_m, result.velocity_m_s, result.t_s
    verified = _verified_pair(verified)
    out_of_plane = has_out_of_plane_motion(r, None if verified is None else verified[1])
    fig = Figure(figsize=(12, 9))
    gs = fig.add_gridspec(2, 2, height_ratios=(1.15, 1))
    if out_of_plane:
        ax_in, ax_out = fig.add_subplot(gs[0, 0]), fig.add_subplot(gs[0, 1])
    else:
        ax_in, ax_out = fig.add_subplot(gs[0, :]), None
    ax_in.set_label("in-plane")
    _trajectory_panel(ax_in, result, 0, 2, verified, equal=True, legend=True)
    ax_in.set_title("in plane (LVLH x-z); time ticks in minutes", fontsize=10)
    if ax_out is not None:
        ax_out.set_label("out-of-plane")
        _trajectory_panel(ax_out, result, 0, 1, verified, equal=False, legend=False)
        ax_out.set_title("out of plane (LVLH x-y)", fontsize=10)

    ax = fig.add_subplot(gs[1, 0], label="thrust")
    a = result.accel_m_s2
    for k, name in enumerate(("a_x", "a_y", "a_z")):
        if result.control_interpolation == "zoh":
            ax.step(t, np.r_[a[:, k], a[-1, k]], where="post", label=name)
        else:
            ax.plot(t, a[:, k], label=name)
    ax.axhline(p.max_accel_m_s2, color="k", ls=":", lw=1)
    ax.axhline(-p.max_accel_m_s2, color="k", ls=":", lw=1)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("commanded acceleration [m/s^2]")
    ax.set_title(f"thrust: delta-v {result.delta_v_m_s:.4f} m/s", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")

    ax = fig.add_subplot(gs[1, 1], label="closing-speed")
    rng = np.linalg.norm(r, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        v_close = -np.sum(r * v, axis=1) / rng
    ax.plot(rng, v_close, "-", color="tab:blue", label="closing speed")
    for c in p.constraints:
        if c.kind == "closing-speed":
            rr = np.linspace(0, max(float(np.nanmax(rng)), 1.0), 50)
            ax.plot(rr, c.params["slope_1_s"] * rr + c.params["offset_m_s"], "--",
                    color="tab:red", label=f"limit {figure_text(c.label)}")
    ax.set_xlabel("range [m]")
    ax.set_ylabel("closing speed [m/s]")
    ax.set_title("closing speed against range", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    fig.suptitle(figure_title(p), fontsize=11)
    fig.tight_layout()
    return fig


@contextlib.contextmanager
def quiet_matplotlib():
    """No missing-glyph, layout or other matplotlib warnings on stderr, whether they come as
    :mod:`warnings` or as log records (the ``matplotlib`` logger, below ERROR)."""
    import logging

    logger = logging.getLogger("matplotlib")
    level = logger.level
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=r".*missing from (current )?font",
                                category=UserWarning)
        warnings.filterwarnings("ignore", module=r"matplotlib(\..*)?", category=UserWarning)
        logger.setLevel(logging.ERROR)
        try:
            yield
        finally:
            logger.setLevel(level)


def plot_result(result: ApproachResult, path, *, fmt: str | None = None,
                verified=None) -> None:
    """:func:`result_figure` written atomically to ``path`` (:func:`rvd.outputs.atomic_write`)
    as ``fmt`` (``"png"``, ``"pdf"``, ``"svg"``; default: from the extension of ``path``,
    any other refused with :class:`~rvd.errors.InputError`). ``verified``: the truth-model
    trajectory ``(t_s, r_ct_lvlh)`` to overlay (e.g. :func:`verified_of` of the result)."""
    fmt = fmt or figure_format(path, "figure")
    if fmt not in FIGURE_FORMATS.values():
        raise InputError(f"figure format {fmt!r} is not one of {sorted(FIGURE_FORMATS.values())}")
    with quiet_matplotlib():
        fig = result_figure(result, verified=verified)
        atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=110, format=fmt))
