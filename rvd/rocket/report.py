"""What ``rvd simulate`` writes for a rocket run: the JSON record, a summary, a figure.

JSON keys (pinned: ``t_s``, ``altitude_m``, ``speed_m_s``, ``mass_kg``,
``flight_path_angle_deg`` as lists, ``orthogonality_error_max`` a number): ``status``,
``reason``, ``scenario``, ``vehicle``, ``model``, ``integrator``, the series of
:func:`rvd.rocket.simulate._series` (``yaw_deg`` and ``bank_deg`` are ``null`` where the pitch
is within the Euler-angle singularity, flagged by ``attitude_singular``), ``final`` (the last
sample's values) and ``attitude_singular_samples``.

``speed_m_s`` and ``flight_path_angle_deg`` are of the Earth-relative velocity, in the local
horizontal frame (the launch one on a flat Earth); at zero speed (on the pad) the flight-path
angle is reported as the pitch angle, the direction the rocket leaves in.
"""

from __future__ import annotations

import json
import math

import numpy as np

from rvd.rocket.simulate import RocketRun

__all__ = ["json_text", "plot", "summary"]


def _clean(values) -> list:
    out = []
    for v in np.asarray(values).ravel().tolist():
        if isinstance(v, float) and not math.isfinite(v):
            out.append(None)
        else:
            out.append(v)
    return out


def as_dict(run: RocketRun) -> dict:
    s = run.scenario
    doc = {
        "status": run.status, "reason": run.reason, "scenario": s.path,
        "vehicle": s.vehicle.name, "vehicle_source": s.vehicle.source,
        "model": "rocket_rigid" + ("_uniform" if s.earth == "flat" else ""),
        "integrator": {"method": "rk4", "step_s": s.step_s},
        "environment": {"earth": s.earth, "gravity": s.gravity if s.earth == "round"
                        else "homogeneous", "rotation": s.rotation, "atmosphere": s.atmosphere},
        "guidance": s.mode,
        "t_s": run.t.tolist(),
    }
    for key, values in run.series.items():
        if key == "attitude_singular":
            doc[key] = [bool(v) for v in values]
        else:
            doc[key] = _clean(values)
    doc["orthogonality_error_max"] = run.orthogonality_error_max
    doc["attitude_singular_samples"] = int(np.sum(run.series["attitude_singular"]))
    doc["final"] = {k: doc[k][-1] for k in ("t_s", "altitude_m", "speed_m_s", "mass_kg",
                                           "flight_path_angle_deg", "pitch_deg")}
    return doc


def json_text(run: RocketRun) -> str:
    return json.dumps(as_dict(run), indent=1, allow_nan=False) + "\n"


def summary(run: RocketRun) -> str:
    s, S = run.scenario, run.series
    i_max = int(np.argmax(S["altitude_m"]))
    lines = [
        f"rocket {s.vehicle.name} ({s.mode}): {run.status}: {run.reason}",
        f"  end      t = {run.t[-1]:.2f} s  altitude {S['altitude_m'][-1] / 1e3:.3f} km  "
        f"speed {S['speed_m_s'][-1]:.1f} m/s  flight-path angle "
        f"{S['flight_path_angle_deg'][-1]:.2f} deg  mass {S['mass_kg'][-1]:.1f} kg",
        f"  highest  {S['altitude_m'][i_max] / 1e3:.3f} km at t = {run.t[i_max]:.2f} s; "
        f"max speed {np.max(S['speed_m_s']):.1f} m/s",
        f"  orthogonality error max |A_V A_V^T - U| = {run.orthogonality_error_max:.2e} "
        "(Cornelisse 4.1-17)",
    ]
    n_sing = int(np.sum(S["attitude_singular"]))
    if n_sing:
        lines.append(f"  Euler angles: {n_sing} sample(s) at pitch +-90 deg, where yaw and bank "
                     "are undefined (reported as null)")
    return "\n".join(lines)


def plot(run: RocketRun, path, fmt: str = "png") -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    S, t = run.series, run.t
    fig, axes = plt.subplots(5, 1, figsize=(7, 11), sharex=True)
    axes[0].plot(t, S["altitude_m"] / 1e3)
    axes[0].set_ylabel("altitude [km]")
    axes[1].plot(t, S["speed_m_s"])
    axes[1].set_ylabel("speed [m/s]")
    axes[2].plot(t, S["flight_path_angle_deg"])
    axes[2].set_ylabel("flight-path\nangle [deg]")
    for key, label in (("pitch_deg", "pitch"), ("yaw_deg", "yaw"), ("bank_deg", "bank")):
        axes[3].plot(t, S[key], label=label)
    axes[3].set_ylabel("attitude [deg]")
    axes[3].legend(loc="best", fontsize="small")
    axes[4].plot(t, S["mass_kg"])
    axes[4].set_ylabel("mass [kg]")
    axes[4].set_xlabel("t [s]")
    fig.suptitle(f"{run.scenario.vehicle.name}: {run.status}")
    fig.tight_layout()
    fig.savefig(path, format=fmt)
    plt.close(fig)
