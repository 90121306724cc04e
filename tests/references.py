"""Independent textbook truths shared by several test files (not rvd code)."""

import numpy as np


def cw_stm_closed_form(n, t):
    """Textbook Hill/CW transition matrix (Vallado 2013, Eq. 6-66 form) in the radial-out /
    along-track / cross-track frame, mapped into Henderson's LVLH (x = along-track,
    y = -orbit normal, z = -radial). An independent derivation: not built from rvd's
    equations."""
    s, c = np.sin(n * t), np.cos(n * t)
    # state order (R, S, W, Rdot, Sdot, Wdot)
    phi = np.zeros((6, 6))
    phi[0, :] = [4 - 3 * c, 0, 0, s / n, 2 * (1 - c) / n, 0]
    phi[1, :] = [6 * (s - n * t), 1, 0, -2 * (1 - c) / n, (4 * s - 3 * n * t) / n, 0]
    phi[2, :] = [0, 0, c, 0, 0, s / n]
    phi[3, :] = [3 * n * s, 0, 0, c, 2 * s, 0]
    phi[4, :] = [-6 * n * (1 - c), 0, 0, -2 * s, 4 * c - 3, 0]
    phi[5, :] = [0, 0, -n * s, 0, 0, c]
    M3 = np.array([[0, 0, -1], [1, 0, 0], [0, -1, 0]], float)  # (R, S, W) = M3 (x, y, z)
    M = np.kron(np.eye(2), M3)
    return M.T @ phi @ M
