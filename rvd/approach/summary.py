"""The console summary of a solved approach (``rvd solve``) and the warnings that must reach
the user even with ``--quiet``.

:func:`summary_table` is the fixed-width table printed on stdout; more than
:data:`MARGINS_FULL` constraint margins are condensed to the :data:`MARGINS_SHOWN` worst and a
line counting the rest. :func:`warning_lines` gives the lines the command prints on stderr
whatever ``--quiet`` says: a result that is not ``"optimal"`` (e.g. ``"unverified"``: the
plan missed its own verification tolerance), a verified miss above tolerance, a constraint
violated between the nodes, a solve that needed a retry.
"""

from __future__ import annotations

import math

from rvd.approach.solve import ApproachResult

__all__ = ["MARGINS_FULL", "MARGINS_SHOWN", "summary_table", "warning_lines"]

#: up to this many constraint margins are all listed
MARGINS_FULL = 12
#: beyond MARGINS_FULL, the worst this many are listed and the rest counted
MARGINS_SHOWN = 10


def _worst_margin(m: dict) -> float:
    return min(m["min_margin"], m.get("dense_min_margin", math.inf))


def _margin_rows(result: ApproachResult) -> list[tuple[str, str]]:
    items = list(result.margins.items())
    # violated first, then by the smallest margin (nodes or between them)
    items.sort(key=lambda kv: (kv[1]["satisfied"], _worst_margin(kv[1])))
    shown = items if len(items) <= MARGINS_FULL else items[:MARGINS_SHOWN]
    rows = []
    for label, m in shown:
        state = "ok" if m["satisfied"] else "VIOLATED"
        text = f"{m['min_margin']:.4g} {m['unit']} at t = {m['at_time_s']:.1f} s"
        if "dense_min_margin" in m:
            text = (f"nodes {text}; between nodes {m['dense_min_margin']:.4g} {m['unit']} at "
                    f"t = {m['dense_at_time_s']:.1f} s")
        rows.append((f"margin {label}", f"{text} ({state})"))
    rest = items[len(shown):]
    if rest:
        bad = sum(not m["satisfied"] for _, m in rest)
        rows.append((f"margin ({len(rest)} more)",
                     f"{len(rest)} more constraints, "
                     + (f"{bad} VIOLATED" if bad else "all satisfied")
                     + " (the JSON lists every margin)"))
    return rows


def summary_table(result: ApproachResult) -> str:
    """A short fixed-width summary of a result (the ``rvd solve`` console output).

    Margins: true distances [m] for keep-out zones and approach cones, at the nodes and, when
    verified, between them on the flown trajectory; the worst :data:`MARGINS_SHOWN` only when
    there are more than :data:`MARGINS_FULL`. Burn time: the time with thrust above 1e-3 of
    the plan's peak; "at peak": delta-v / peak accel."""
    p = result.problem
    rows = [
        ("problem", f"{p.name} ({p.model}, {p.horizon.method}"
                    + (f" d={p.horizon.degree}" if p.horizon.method == "radau" else "")
                    + f", N={p.horizon.intervals}, {result.control_interpolation})"),
        ("status", f"{result.status} ({result.solver}: {result.return_status})"),
    ]
    if result.status != "optimal":
        rows.append(("why", result.message.splitlines()[0]))
    if result.retries:
        rows.append(("retries", "; ".join(result.retries)))
    if result.method_reason and result.method_reason != "method and solver as given":
        rows.append(("chosen", f"{p.horizon.method} + {result.solver}: {result.method_reason}"))
    measure = "largest axis" if p.thrust_limit == "per-axis" else "norm"
    rows += [
        ("objective", f"{p.objective_kind} = {result.objective:.6g}"),
        ("delta-v", f"{result.delta_v_m_s:.6f} m/s ({p.thrust_limit} limit)"),
        ("duration", f"{result.duration_s:.1f} s"),
        ("burn time", f"{result.burn_time_s:.1f} s with thrust (at peak: "
                      f"{result.equivalent_burn_time_s:.1f} s)"),
        ("peak accel", f"{result.peak_accel_m_s2:.4g} m/s^2 ({measure}; limit "
                       f"{p.max_accel_m_s2:g})"),
    ]
    v = result.verification
    if v:
        if v.get("error"):
            rows.append(("verified miss", f"not computed: {v['error']}"))
        else:
            ok = "ok" if v["within_tolerance"] else "EXCEEDS TOLERANCE"
            rows.append(("verified miss", f"{v['terminal_position_miss_m']:.4g} m, "
                                          f"{v['terminal_velocity_miss_m_s']:.4g} m/s ({ok}: "
                                          f"tol {v['position_tolerance_m']:g} m, "
                                          f"{v['velocity_tolerance_m_s']:g} m/s)"))
    rows += _margin_rows(result)
    scaled = result.max_scaled_violation
    rows += [
        ("max violation", f"{result.max_constraint_violation:.3g} (physical units of its row)"
                          + (f", {scaled:.3g} scaled" if math.isfinite(scaled) else "")),
        ("iterations", f"{result.iterations}"),
        ("solve time", f"{result.solve_time_s * 1e3:.1f} ms (build {result.build_time_s:.2f} s)"),
    ]
    width = max(len(k) for k, _ in rows)
    return "\n".join(f"{k:<{width}}  {v}" for k, v in rows)


def warning_lines(result: ApproachResult) -> list[str]:
    """Lines for stderr that the command prints always (``--quiet`` too); empty for an
    optimal, verified result with every margin satisfied and no retry."""
    out = []
    if result.status != "optimal":
        out.append(f"warning: status {result.status}: {result.message.splitlines()[0]}")
    v = result.verification
    if v and not v["within_tolerance"] and result.status == "optimal":
        out.append("warning: the verified terminal miss exceeds the problem's tolerance "
                   "([verification] position_tolerance_m / velocity_tolerance_m_s)")
    bad = [label for label, m in result.margins.items() if not m["satisfied"]]
    if bad:
        out.append(f"warning: {len(bad)} constraint(s) violated at the nodes or between them "
                   f"on the flown trajectory: {', '.join(bad[:5])}"
                   + (f" and {len(bad) - 5} more" if len(bad) > 5 else ""))
    if result.retries and result.status == "optimal":
        out.append(f"note: {result.message}")
    return out
