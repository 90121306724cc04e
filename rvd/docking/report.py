"""Human-facing output of a docking run: summary, JSON, figure."""

from __future__ import annotations

import json

import numpy as np

from rvd.approach.report import _jsonable, figure_text, quiet_matplotlib
from rvd.outputs import printable


def json_text(result) -> str:
    """The pinned JSON of :meth:`rvd.docking.simulate.SimulationResult.to_json` as text."""
    return json.dumps(_jsonable(result.to_json()), indent=1, allow_nan=False) + "\n"


def summary(result) -> str:
    """A few lines: status and reason, contact conditions against the envelope, delta-v."""
    sc = result.scenario
    c = sc.capture
    lines = [f"{sc.name}: {result.status} ({result.reason})"]
    k = result.contact
    if k.get("time_s") is not None:
        rows = (
            ("contact time", k["time_s"], "s", None),
            ("closing speed", k["closing_speed_m_s"], "m/s",
             f"({c.min_closing_speed_m_s:g}, {c.max_closing_speed_m_s:g}]"),
            ("lateral offset", k["lateral_offset_m"], "m", f"<= {c.max_lateral_offset_m:g}"),
            ("lateral speed", k["lateral_speed_m_s"], "m/s", f"<= {c.max_lateral_speed_m_s:g}"),
            ("misalignment", k["angular_misalignment_deg"], "deg",
             f"<= {c.max_misalignment_deg:g}"),
            ("relative rate", k["relative_rate_deg_s"], "deg/s",
             f"<= {c.max_relative_rate_deg_s:g}"),
        )
        for label, value, unit, limit in rows:
            lim = f"   envelope {limit} {unit}" if limit else ""
            lines.append(f"  {label:<15} {value:10.4f} {unit:<6}{lim}")
    lines.append(f"  delta-v         {result.delta_v_m_s:10.4f} m/s  (sum of impulses / mass)")
    lines.append(f"  simulated       {result.t_s[-1]:10.1f} s    in {result.wall_time_s:.2f} s "
                 "wall time")
    return "\n".join(printable(line) for line in lines)


def plot(result, path, fmt: str | None = None) -> None:
    """Four panels: port-to-port range and lateral offset; closing, lateral and relative
    rates; attitude error angle; thruster firings (on-time per control period). User text
    (names) is made safe for matplotlib (no mathtext, no missing glyphs, no warnings)."""
    with quiet_matplotlib():
        _plot(result, path, fmt)


def _plot(result, path, fmt):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = result.t_s
    fig, axes = plt.subplots(4, 1, figsize=(8, 10), sharex=True)
    ax = axes[0]
    ax.plot(t, result.port_position_m[:, 0], label="axial (target port x)")
    ax.plot(t, result.lateral_offset_m, label="lateral offset")
    ax.set_ylabel("m")
    ax.set_title(figure_text(f"{result.scenario.name}: {result.status}", 80))
    ax.legend(loc="upper right")
    ax.grid(True, alpha=0.3)
    ax = axes[1]
    ax.plot(t, result.closing_speed_m_s, label="closing speed [m/s]")
    lateral_speed = np.hypot(result.port_velocity_m_s[:, 1], result.port_velocity_m_s[:, 2])
    ax.plot(t, lateral_speed, label="lateral speed [m/s]")
    ax.plot(t, result.relative_rate_deg_s, label="relative rate [deg/s]")
    ax.axhline(result.scenario.capture.max_closing_speed_m_s, color="k", ls=":", lw=0.8)
    ax.legend(loc="upper right")
    ax.grid(True, alpha=0.3)
    ax = axes[2]
    ax.plot(t, result.attitude_error_deg)
    ax.axhline(result.scenario.capture.max_misalignment_deg, color="k", ls=":", lw=0.8)
    ax.set_ylabel("attitude error [deg]")
    ax.grid(True, alpha=0.3)
    ax = axes[3]
    on = result.on_time_s
    names = [th.name for th in result.scenario.chaser.vehicle.thrusters]
    period = 1.0 / result.scenario.guidance.control_rate_hz
    for k in range(on.shape[1]):
        firing = on[:, k] > 0
        starts = result.period_t_s[firing]
        ax.broken_barh(list(zip(starts, on[firing, k], strict=True)), (k - 0.4, 0.8),
                       color="C3")
    ax.set_yticks(range(len(names)))
    ax.set_yticklabels([figure_text(n, 24) for n in names], fontsize=6)
    ax.set_ylabel(f"firings ({period:g} s periods)")
    ax.set_xlabel("t [s]")
    if result.contact.get("time_s") is not None:
        for a in axes:
            a.axvline(result.contact["time_s"], color="C2", lw=0.8)
    fig.tight_layout()
    fig.savefig(path, format=fmt or "png", dpi=110)
    plt.close(fig)
