"""Draw the figure of Henderson's LVLH axes (docs/_generated/lvlh_axes.svg; run by the docs
build): the target on a circular orbit about the Earth, x along V-bar (the direction of
motion), z toward the Earth's centre (R-bar), y = z cross x = -orbit normal. The orbit is drawn
counter-clockwise, so the orbit normal h points out of the page and y into it."""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
matplotlib.rcParams["svg.hashsalt"] = "rvd-lvlh"  # reproducible ids in the SVG
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def draw(path: Path) -> None:
    fig, ax = plt.subplots(figsize=(6.4, 5.2))
    ax.set_aspect("equal")
    ax.axis("off")
    earth = plt.Circle((0, 0), 1.0, color="#9ecae1", zorder=1)
    ax.add_patch(earth)
    ax.text(0, 0, "Earth", ha="center", va="center", fontsize=11)
    t = np.linspace(0, 2 * np.pi, 400)
    R = 2.2
    ax.plot(R * np.cos(t), R * np.sin(t), color="0.6", lw=1, ls="--", zorder=0)
    # the target at 45 deg, moving counter-clockwise (orbit normal h out of the page)
    th = np.radians(50)
    p = R * np.array([np.cos(th), np.sin(th)])
    vbar = np.array([-np.sin(th), np.cos(th)])  # along the motion
    rbar = -p / R  # toward the Earth's centre
    ax.plot(*p, "ks", ms=8, zorder=3)
    ax.text(*(p + 0.12 * np.array([1, -1])), "target", fontsize=10, va="top")
    L = 0.9
    style = dict(width=0.012, head_width=0.08, length_includes_head=True, zorder=4)
    ax.arrow(*p, *(L * vbar), color="tab:red", **style)
    ax.text(*(p + (L + 0.12) * vbar), "x (V-bar,\nalong the velocity)", color="tab:red",
            ha="center", va="bottom", fontsize=10)
    ax.arrow(*p, *(L * rbar), color="tab:blue", **style)
    ax.text(*(p + (L + 0.05) * rbar + np.array([0.05, -0.05])), "z (R-bar,\nto the centre)",
            color="tab:blue", ha="left", va="top", fontsize=10)
    # y = -h: into the page (h out of the page for this counter-clockwise orbit)
    ax.plot(*p, marker="x", color="tab:green", ms=16, mew=2, zorder=5)
    circ = plt.Circle(p, 0.09, fill=False, color="tab:green", lw=2, zorder=5)
    ax.add_patch(circ)
    ax.text(*(p + np.array([0.16, 0.1])), "y = -h (into the page)", color="tab:green",
            fontsize=10)
    # orbit direction and the normal
    ax.annotate("", xy=(R * np.cos(2.6), R * np.sin(2.6)),
                xytext=(R * np.cos(2.35), R * np.sin(2.35)),
                arrowprops=dict(arrowstyle="->", color="0.4"))
    ax.text(-2.9, -3.45, "orbit normal h out of the page\n"
            "LVLH rate  omega = (0, -n, 0)\n"
            "CW:  x'' = 2n z',  y'' = -n^2 y,  z'' = 3n^2 z - 2n x'", fontsize=9,
            family="monospace", va="bottom")
    ax.set_xlim(-3.0, 3.0)
    ax.set_ylim(-3.5, 3.3)
    ax.set_title("Henderson's LVLH frame of the target orbit (rvd.frames)", fontsize=11)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, metadata={"Date": None}, bbox_inches="tight")
    plt.close(fig)


if __name__ == "__main__":
    draw(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("lvlh_axes.svg"))
