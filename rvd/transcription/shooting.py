r"""Multiple shooting with explicit Runge-Kutta one-step maps (RK4, Runge-Kutta-Gill).

Interval ``k`` is integrated from the node state :math:`x_k` in :math:`n_s` equal sub-steps of
length :math:`h_s = h / n_s`; each sub-step from :math:`x` at time :math:`t` is

.. math::

    Y_i = x + h_s \sum_{j<i} a_{ij}\, K_j,\qquad
    K_i = f\big(Y_i,\ u(t + c_i h_s),\ p\big),\qquad
    x^+ = x + h_s \sum_i b_i K_i,

with the Butcher coefficients of :data:`rvd.integrators.TABLEAUS` and the control evaluated at
the stage times (constant for ``"zoh"``, linear for ``"linear"``). The end state
:math:`\Phi_k` is tied to :math:`x_{k+1}` by the continuity (gap-closing) rows
:math:`x_{k+1} - \Phi_k = 0`, divided by ``x_scale``. A running cost is integrated by the same
tableau, :math:`\int l \approx \sum h_s b_i\, l(Y_i, u_i)` (the RK solution of the quadrature
state :math:`q' = l`).

Source: Bock & Plitt, *A multiple shooting algorithm for direct solution of optimal control
problems*, IFAC 1984; tableaus and RK-Gill: henderson_1992_nasa_cr185676 Appendix A (Gill
1951, ../shared/equations/henderson.md §8), via :func:`rvd.integrators.rk_stages`.
Deviation: the stage controls follow the control parametrisation instead of being held over
the step, and the stage states are kept for the quadrature.
"""

from __future__ import annotations

from rvd.errors import InputError
from rvd.integrators import TABLEAUS, rk_stages
from rvd.transcription.collocation import Interval
from rvd.transcription.grid import TranscriptionGrid
from rvd.transcription.trajectory import PathPoint, QuadratureNode

__all__ = ["INTEGRATORS", "multiple_shooting_interval"]

INTEGRATORS = ("rk4", "rkg")


def multiple_shooting_interval(
    grid: TranscriptionGrid, k: int, integrator: str = "rk4", n_substeps: int = 1
) -> Interval:
    """Shoot interval ``k`` with ``n_substeps`` steps of ``integrator`` ("rk4" or "rkg")."""
    if integrator not in INTEGRATORS:
        raise InputError(f"integrator must be one of {INTEGRATORS}, got {integrator!r}")
    if isinstance(n_substeps, bool) or int(n_substeps) != n_substeps or n_substeps < 1:
        raise InputError(f"n_substeps must be a positive integer, got {n_substeps!r}")
    tableau = TABLEAUS[integrator]
    n_s = int(n_substeps)
    h_s = grid.h(k) / n_s
    x = grid.X[k]
    interior: list[PathPoint] = []
    quad: list[QuadratureNode] = []
    for step in range(n_s):
        if step > 0:
            tau = step / n_s
            interior.append(PathPoint(k, grid.time(k, tau), x, grid.control(k, tau)))

        def control(c, step=step):
            return grid.control(k, (step + c) / n_s)

        def xdot(y, u, c, step=step):
            return grid.xdot(y, u, grid.time(k, (step + c) / n_s))

        x, stages = rk_stages(xdot, x, control, h_s, tableau)
        for st in stages:
            if st.b != 0.0:
                quad.append(QuadratureNode(k, grid.time(k, (step + st.c) / n_s), h_s * st.b,
                                           st.state, st.control))
    return Interval(x, x, interior, quad)
