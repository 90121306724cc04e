"""The figure of ``rvd solve --plot`` (:func:`rvd.approach.report.result_figure`), checked
against facts independent of the plotting code: synthetic trajectories (no solver) whose
out-of-plane motion, extent and times are known, and constraint shapes whose extreme points
follow from their parameters."""

from __future__ import annotations

import dataclasses
import logging
import math
import warnings
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from rvd.approach.constraints import (
    ApproachCone,
    KeepOutEllipsoid,
    KeepOutSphere,
    PlumeImpingement,
)
from rvd.approach.report import (
    TITLE_DESCRIPTION_CHARS,
    figure_title,
    plot_result,
    result_figure,
)
from rvd.config import load_problem

ROOT = Path(__file__).resolve().parent.parent
VBAR = ROOT / "ocp" / "vbar_approach.toml"
N = 100


def synthetic(y_amplitude: float = 0.0, constraints=(), description=None, name=None):
    """A result-like object: a quarter ellipse from (-1000, 0, 0) to the hold point
    (-20, 0, 0) in 2700 s with a cross-track bulge ``y_amplitude * sin(pi s)``."""
    problem = load_problem(VBAR)
    changes = {"constraints": tuple(constraints)}
    if description is not None:
        changes["description"] = description
    if name is not None:
        changes["name"] = name
    problem = dataclasses.replace(problem, **changes)
    t = np.linspace(0.0, 2700.0, N + 1)
    s = t / t[-1]
    r = np.column_stack([-1000.0 + 980.0 * s, y_amplitude * np.sin(np.pi * s),
                         150.0 * np.sin(np.pi * s)])
    v = np.gradient(r, t, axis=0)
    return SimpleNamespace(problem=problem, t_s=t, position_m=r, velocity_m_s=v,
                           accel_m_s2=np.zeros((N, 3)), control_interpolation="zoh",
                           delta_v_m_s=0.0)


def drawn(fig):
    fig.draw_without_rendering()  # applies the aspect and the layout, as savefig does
    return {ax.get_label(): ax for ax in fig.axes}


def limits(ax):
    (x0, x1), (y0, y1) = sorted(ax.get_xlim()), sorted(ax.get_ylim())
    return x0, x1, y0, y1


def inside(ax, points) -> bool:
    x0, x1, y0, y1 = limits(ax)
    p = np.atleast_2d(points)
    return bool(np.all((p[:, 0] >= x0) & (p[:, 0] <= x1) & (p[:, 1] >= y0) & (p[:, 1] <= y1)))


# --------------------------------------------------------------------------------------------
# Layout
# --------------------------------------------------------------------------------------------


def test_planar_problem_has_no_out_of_plane_panel():
    # |y| of 0.5 m over a 1000 m range is below 1e-3 of it: planar, one trajectory panel
    axes = drawn(result_figure(synthetic(y_amplitude=0.5)))
    assert sorted(axes) == ["closing-speed", "in-plane", "thrust"]


def test_out_of_plane_motion_gets_its_panel():
    # 5 m over 1000 m: above 1e-3 of the range
    axes = drawn(result_figure(synthetic(y_amplitude=5.0)))
    assert sorted(axes) == ["closing-speed", "in-plane", "out-of-plane", "thrust"]
    line = next(ln for ln in axes["out-of-plane"].get_lines() if ln.get_label() == "planned")
    assert np.max(np.abs(line.get_ydata())) == pytest.approx(5.0, rel=1e-3)


def test_in_plane_panel_has_equal_aspect_with_r_bar_down():
    axes = drawn(result_figure(synthetic()))
    ax = axes["in-plane"]
    assert ax.get_aspect() == 1.0
    # independent of matplotlib's aspect bookkeeping: metres per pixel equal on both axes
    x0, x1, y0, y1 = limits(ax)
    box = ax.get_window_extent()
    assert (x1 - x0) / box.width == pytest.approx((y1 - y0) / box.height, rel=1e-3)
    assert ax.yaxis_inverted()  # z toward the Earth drawn downward


# --------------------------------------------------------------------------------------------
# Constraint shapes whole, trajectory whole
# --------------------------------------------------------------------------------------------


def test_limits_contain_every_constraint_shape_and_the_trajectory():
    # shapes reaching well beyond the trajectory (x in [-1000, -20], z in [0, 150]):
    # a sphere below it, an ellipsoid tall in z, the plume range, a cone about -x
    sphere = KeepOutSphere(index=0, center_m=(-500.0, 0.0, 600.0), radius_m=250.0)
    ellipsoid = KeepOutEllipsoid(index=1, center_m=(0.0, 0.0, 0.0),
                                 semi_axes_m=(60.0, 60.0, 900.0))
    plume = PlumeImpingement(index=2, range_m=400.0, point_m=(0.0, 0.0, 0.0))
    cone = ApproachCone(index=3, apex_m=(0.0, 0.0, 0.0), axis=(-1.0, 0.0, 0.0),
                        half_angle_rad=math.radians(30.0))
    res = synthetic(y_amplitude=50.0, constraints=(sphere, ellipsoid, plume, cone))
    axes = drawn(result_figure(res))
    r = res.position_m
    for label, (i, j) in (("in-plane", (0, 2)), ("out-of-plane", (0, 1))):
        ax = axes[label]
        assert inside(ax, r[:, [i, j]]), label
        extremes = []
        for ctr, semi in ((sphere.center_m, (250.0,) * 3), (ellipsoid.center_m,
                                                          ellipsoid.semi_axes_m),
                          (plume.point_m, (400.0,) * 3)):
            extremes += [(ctr[i] - semi[i], ctr[j] - semi[j]), (ctr[i] + semi[i],
                                                                ctr[j] + semi[j])]
        assert inside(ax, extremes), (label, limits(ax))
        # the cone's edges reach out to the trajectory's distance from the apex
        edges = [ln for ln in ax.get_lines() if ln.get_linestyle() == "--"
                 and ln.get_color() == "tab:green"]
        assert len(edges) == 2
        reach = np.max(np.linalg.norm(r[:, [i, j]], axis=1))
        for ln in edges:
            ends = np.column_stack([ln.get_xdata(), ln.get_ydata()])
            assert np.max(np.linalg.norm(ends, axis=1)) >= reach
            assert inside(ax, ends)
            # at 30 deg from -x
            d = ends[1] - ends[0]
            assert math.degrees(math.atan2(abs(d[1]), -d[0])) == pytest.approx(30.0)
    # discriminate: the trajectory alone would have cut the sphere and the ellipsoid
    assert not (r[:, 2].max() >= 850.0 or r[:, 2].min() <= -900.0)


def test_hold_point_is_drawn_over_the_target_and_named():
    axes = drawn(result_figure(synthetic()))
    ax = axes["in-plane"]
    lines = {ln.get_label(): ln for ln in ax.get_lines()}
    hold, target = lines["hold point (final state)"], lines["target"]
    # r(t_f) of synthetic(): (-20, 0, 150 sin(pi)), z = 1.8e-14 m
    assert hold.get_xdata()[0] == -20.0 and abs(hold.get_ydata()[0]) < 1e-12
    assert hold.get_zorder() > target.get_zorder()
    assert hold.get_markerfacecolor() == "none"  # hollow: the target stays visible inside
    assert hold.get_markersize() > target.get_markersize()
    texts = [t.get_text() for t in ax.texts]
    assert any(t.startswith("hold point (-20, 0) m") for t in texts)


def test_time_ticks_in_minutes_along_the_path():
    res = synthetic()
    ax = drawn(result_figure(res))["in-plane"]
    ticks = next(ln for ln in ax.get_lines() if ln.get_label() == "time ticks [min]")
    xy = np.column_stack([ticks.get_xdata(), ticks.get_ydata()])
    assert 6 <= len(xy) <= 9  # about N/8 nodes apart
    # each tick sits on a node of the path, labelled with that node's time in minutes
    labels = {t.get_text() for t in ax.texts}
    for p in xy:
        k = int(np.argmin(np.linalg.norm(res.position_m[:, [0, 2]] - p, axis=1)))
        assert np.allclose(res.position_m[k, [0, 2]], p)
        assert f"{res.t_s[k] / 60:.3g}" in labels


def test_verified_trajectory_is_overlaid_dashed():
    res = synthetic()
    t_dense = np.linspace(0.0, 2700.0, 1001)
    r_dense = np.column_stack([np.interp(t_dense, res.t_s, res.position_m[:, k])
                               for k in range(3)]) + np.array([3.0, 0.0, -4.0])
    ax = drawn(result_figure(res, verified=(t_dense, r_dense)))["in-plane"]
    line = next(ln for ln in ax.get_lines() if ln.get_label().startswith("verified"))
    assert line.get_linestyle() == "--"
    assert np.allclose(line.get_xdata(), r_dense[:, 0]) and np.allclose(line.get_ydata(),
                                                                         r_dense[:, 2])
    assert not any(ln.get_label().startswith("verified")
                   for ln in drawn(result_figure(res)).get("in-plane").get_lines())
    with pytest.raises(ValueError, match="shape"):
        result_figure(res, verified=(t_dense, r_dense[:10]))


# --------------------------------------------------------------------------------------------
# Titles, glyphs, warnings
# --------------------------------------------------------------------------------------------


def test_long_description_is_cut_in_the_title():
    res = synthetic(description="a very long description " * 400)
    fig = result_figure(res)
    title = fig._suptitle.get_text()
    assert title.startswith("vbar_approach: a very long description")
    assert title.endswith("...")
    assert len(title) <= len("vbar_approach: ") + TITLE_DESCRIPTION_CHARS
    assert "\n" not in figure_title(synthetic(description="two\nlines").problem)


EXOTIC = "caf\u00e9 \u2192 \u76ee\u6a19 \U0001f680 $x$ \x1b[31m"  # glyphs DejaVu lacks


def test_missing_glyphs_give_no_warning(tmp_path, capfd, caplog):
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    # discriminate: the raw text does warn when matplotlib draws it (as text: a warning;
    # as mathtext, between $ signs: a log record)
    with warnings.catch_warnings(record=True) as raw:
        warnings.simplefilter("always")
        for text in (EXOTIC.replace("$", ""), "$\u76ee$"):
            fig = Figure()
            fig.suptitle(text)
            fig.savefig(tmp_path / "raw.png")
    assert any("missing from" in str(w.message) for w in raw)
    assert any("does not have a glyph" in r.getMessage() for r in caplog.records)
    caplog.clear()
    (tmp_path / "raw.png").unlink()

    res = synthetic(name="approach " + EXOTIC, description=EXOTIC * 3)
    with caplog.at_level(logging.WARNING), warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for suffix in ("png", "pdf", "svg"):
            plot_result(res, tmp_path / f"fig.{suffix}")
    assert [str(w.message) for w in caught] == []
    assert [r.getMessage() for r in caplog.records] == []
    assert capfd.readouterr().err == ""
    title = figure_title(res.problem)
    assert "caf\u00e9 \u2192" in title and "\\x1b[31m" in title and r"\$x\$" in title


def test_plot_result_writes_the_format_of_the_extension(tmp_path):
    res = synthetic()
    for suffix, magic in (("png", b"\x89PNG"), ("pdf", b"%PDF"), ("svg", b"<?xml")):
        plot_result(res, tmp_path / f"f.{suffix}")
        assert (tmp_path / f"f.{suffix}").read_bytes().startswith(magic)
    plot_result(res, tmp_path / "f.data", fmt="pdf")  # an explicit format wins
    assert (tmp_path / "f.data").read_bytes().startswith(b"%PDF")
    from rvd.errors import InputError

    with pytest.raises(InputError, match=".png, .pdf, .svg"):
        plot_result(res, tmp_path / "f.jpg")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.data", "f.pdf", "f.png",
                                                          "f.svg"]
