"""Human-facing output of a solved approach: summary table, JSON file, figure."""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np

from rvd.approach.solve import ApproachResult
from rvd.errors import InputError


def summary_table(result: ApproachResult) -> str:
    """A short fixed-width summary of a result (the ``rvd solve`` console output)."""
    p = result.problem
    rows = [
        ("problem", f"{p.name} ({p.model}, {p.horizon.method}"
                    + (f" d={p.horizon.degree}" if p.horizon.method == "radau" else "")
                    + f", N={p.horizon.intervals}, {result.control_interpolation})"),
        ("status", f"{result.status} ({result.solver}: {result.return_status})"),
    ]
    if result.method_reason and result.method_reason != "method and solver as given":
        rows.append(("chosen", f"{p.horizon.method} + {result.solver}: {result.method_reason}"))
    rows += [
        ("objective", f"{p.objective_kind} = {result.objective:.6g}"),
        ("delta-v", f"{result.delta_v_m_s:.6f} m/s ({p.thrust_limit} limit)"),
        ("duration", f"{result.duration_s:.1f} s"),
        ("burn time", f"{result.burn_time_s:.1f} s"),
        ("peak accel", f"{result.peak_accel_m_s2:.4g} m/s^2 (limit {p.max_accel_m_s2:g})"),
    ]
    v = result.verification
    if v:
        ok = "ok" if v["within_tolerance"] else "EXCEEDS TOLERANCE"
        rows.append(("verified miss", f"{v['terminal_position_miss_m']:.4g} m, "
                                      f"{v['terminal_velocity_miss_m_s']:.4g} m/s ({ok}: tol "
                                      f"{v['position_tolerance_m']:g} m, "
                                      f"{v['velocity_tolerance_m_s']:g} m/s)"))
    for label, m in result.margins.items():
        state = "ok" if m["satisfied"] else "VIOLATED"
        text = f"{m['min_margin']:.4g} {m['unit']} at t = {m['at_time_s']:.1f} s"
        if "dense_min_margin" in m:
            text = (f"nodes {text}; between nodes {m['dense_min_margin']:.4g} {m['unit']} at "
                    f"t = {m['dense_at_time_s']:.1f} s")
        rows.append((f"margin {label}", f"{text} ({state})"))
    rows += [
        ("max violation", f"{result.max_constraint_violation:.3g}"),
        ("iterations", f"{result.iterations}"),
        ("solve time", f"{result.solve_time_s * 1e3:.1f} ms (build {result.build_time_s:.2f} s)"),
    ]
    width = max(len(k) for k, _ in rows)
    return "\n".join(f"{k:<{width}}  {v}" for k, v in rows)


def _atomic_write(path: Path, write) -> None:
    """Write through a temporary file in the same folder, then rename: never a half file."""
    path = Path(path)
    if path.parent and not path.parent.exists():
        raise InputError(f"output folder {str(path.parent)!r} does not exist")
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent or ".")
    os.close(fd)
    try:
        write(tmp)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_json(result: ApproachResult, path) -> None:
    data = result.to_json()

    def clean(obj):
        if isinstance(obj, float) and not math.isfinite(obj):
            return None
        if isinstance(obj, dict):
            return {k: clean(v) for k, v in obj.items()}
        if isinstance(obj, list):
            return [clean(v) for v in obj]
        return obj

    def write(tmp):
        with open(tmp, "w", encoding="utf-8") as fh:
            json.dump(clean(data), fh, indent=1)
            fh.write("\n")

    _atomic_write(Path(path), write)


def draw_constraints(ax, problem, i: int, j: int) -> None:
    """Draw the constraint outlines of ``problem`` on ``ax`` in the plane of LVLH axes
    ``i``, ``j`` (0 = x, 1 = y, 2 = z) through the origin: keep-out zones, cones, plume range."""
    from matplotlib.patches import Ellipse

    for c in problem.constraints:
        prm = c.params
        if c.kind == "keep-out-sphere":
            ctr = prm["center_m"]
            ax.add_patch(Ellipse((ctr[i], ctr[j]), 2 * prm["radius_m"], 2 * prm["radius_m"],
                                 fill=True, alpha=0.15, color="tab:red", label=c.label))
        elif c.kind == "keep-out-ellipsoid":
            ctr, ax_len = prm["center_m"], prm["semi_axes_m"]
            ax.add_patch(Ellipse((ctr[i], ctr[j]), 2 * ax_len[i], 2 * ax_len[j], fill=True,
                                 alpha=0.15, color="tab:red", label=c.label))
        elif c.kind == "approach-cone":
            apex, axis = np.asarray(prm["apex_m"]), np.asarray(prm["axis"])
            e = np.array([axis[i], axis[j]])
            if np.linalg.norm(e) < 1e-9:
                continue
            e = e / np.linalg.norm(e)
            alpha = prm["half_angle_rad"]
            length = 2.0 * max(1.0, float(np.max(np.abs(ax.get_xlim() + ax.get_ylim()))))
            for sgn in (1, -1):
                rot = np.array([[math.cos(sgn * alpha), -math.sin(sgn * alpha)],
                                [math.sin(sgn * alpha), math.cos(sgn * alpha)]])
                d = rot @ e * length
                ax.plot([apex[i], apex[i] + d[0]], [apex[j], apex[j] + d[1]], "--",
                        color="tab:green", lw=1, label=c.label if sgn == 1 else None)
        elif c.kind == "plume-impingement":
            ctr = prm["point_m"]
            ax.add_patch(Ellipse((ctr[i], ctr[j]), 2 * prm["range_m"], 2 * prm["range_m"],
                                 fill=False, ls=":", color="tab:orange", label=c.label))


def plot_result(result: ApproachResult, path) -> None:
    """Trajectory in the V-bar/R-bar plane and out of plane with the constraints drawn, the
    thrust history, closing speed against range; written atomically to ``path`` (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    p = result.problem
    r, v, t = result.position_m, result.velocity_m_s, result.t_s
    fig, axes = plt.subplots(2, 2, figsize=(12, 9))
    ax = axes[0, 0]
    ax.plot(r[:, 0], r[:, 2], "-", color="tab:blue", lw=1.5, label="trajectory")
    ax.plot(*r[0, [0, 2]], "o", color="tab:blue", label="start")
    ax.plot(*r[-1, [0, 2]], "s", color="k", label="end")
    ax.plot(0, 0, "*", color="tab:red", ms=12, label="target")
    for wp in p.waypoints:
        ax.plot(wp.position_m[0], wp.position_m[2], "D", color="tab:purple", ms=6)
    ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()
    draw_constraints(ax, p, 0, 2)
    ax.invert_yaxis()  # z toward the Earth centre: R-bar drawn downward
    ax.set_xlabel("x, V-bar [m]")
    ax.set_ylabel("z, R-bar (toward Earth) [m]")
    ax.set_title("in plane (LVLH)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="best")

    ax = axes[0, 1]
    ax.plot(r[:, 0], r[:, 1], "-", color="tab:blue", lw=1.5)
    ax.plot(0, 0, "*", color="tab:red", ms=12)
    ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()
    draw_constraints(ax, p, 0, 1)
    ax.set_xlabel("x, V-bar [m]")
    ax.set_ylabel("y, -orbit normal [m]")
    ax.set_title("out of plane")
    ax.grid(True, alpha=0.3)

    ax = axes[1, 0]
    a = result.accel_m_s2
    for i, name in enumerate(("a_x", "a_y", "a_z")):
        if result.control_interpolation == "zoh":
            ax.step(t, np.r_[a[:, i], a[-1, i]], where="post", label=name)
        else:
            ax.plot(t, a[:, i], label=name)
    ax.axhline(p.max_accel_m_s2, color="k", ls=":", lw=1)
    ax.axhline(-p.max_accel_m_s2, color="k", ls=":", lw=1)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("commanded acceleration [m/s^2]")
    ax.set_title(f"thrust: delta-v {result.delta_v_m_s:.4f} m/s")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)

    ax = axes[1, 1]
    rng = np.linalg.norm(r, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        v_close = -np.sum(r * v, axis=1) / rng
    ax.plot(rng, v_close, "-", color="tab:blue", label="closing speed")
    for c in p.constraints:
        if c.kind == "closing-speed":
            rr = np.linspace(0, max(rng.max(), 1.0), 50)
            ax.plot(rr, c.params["slope_1_s"] * rr + c.params["offset_m_s"], "--",
                    color="tab:red", label=f"limit {c.label}")
    ax.set_xlabel("range [m]")
    ax.set_ylabel("closing speed [m/s]")
    ax.set_title("closing speed against range")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.suptitle(f"{p.name}: {p.description}" if p.description else p.name, fontsize=11)
    fig.tight_layout()

    def write(tmp):
        fig.savefig(tmp, dpi=110, format="png")

    try:
        _atomic_write(Path(path), write)
    finally:
        plt.close(fig)
