"""Gravitational acceleration and its partials: point mass, J2, spherical harmonics.

Every field is written once as a CasADi expression of the Earth-fixed position ``r_ecef``; the
gravity-gradient matrix :math:`P_x = \\partial G/\\partial X` comes from ``ca.jacobian``, never
by hand. Henderson's hand-derived partials (Appendix C) are what the tests check it against.

* point mass, Source: henderson_1992_nasa_cr185676 Eq. (B.1);
* J2, Source: henderson_1992_nasa_cr185676 Eqs. (B.6)-(B.8). Deviation: the seed prints
  :math:`J_2 = -1.0826271\\times10^{-2}`; in the form (B.8) it must be
  :math:`+1.08263\\times10^{-3}` (../shared/equations/henderson.md, Appendix B correction);
* spherical harmonics of any degree and order with fully normalized coefficients: the
  potential by the normalized Cunningham (Montenbruck & Gill 2000, §3.2.4) recursion of the
  Cartesian functions :math:`\\bar V_{nm}, \\bar W_{nm}`, which involve no latitude and so have no
  singularity at the poles; the acceleration is the automatic gradient of that potential.
  (Not in the seed: Henderson's 4x4 field of (C.13)-(C.16) is named but not written out.)

:func:`px_lvlh` gives :math:`\\bar P_x = a_o^T P_x a_o`, Henderson's similarity transform
(2.13)-(2.14).

Files: ``models/gravity/*.toml`` (keys ``name, source, gm_m3_s2, radius_m, normalization =
"fully-normalized", max_degree, coefficients = [[n, m, Cbar, Sbar], ...]``, optional
``flattening``) or an ICGEM ``.gfc`` file.
"""

from __future__ import annotations

import importlib.resources
import math
import os
from pathlib import Path

import casadi as ca
import numpy as np

from rvd import frames
from rvd.datafile import read_toml
from rvd.errors import InputError
from rvd.validation import vector

#: Field names that :func:`load_field` knows besides a file path.
FIELD_NAMES = ("point_mass", "j2", "egm96")

#: WGS-84 flattening, used only to tell a sub-surface position (Source: NIMA TR8350.2, 2000).
WGS84_FLATTENING = 1 / 298.257223563


def models_dir() -> Path:
    """The ``models/`` data folder (TOML: gravity coefficients, vehicles, ...).

    In this order: ``$RVD_MODELS_DIR`` if set; the copy shipped inside the installed package
    (``rvd/_models``, mapped from the repository's top-level ``models/`` by pyproject.toml);
    else, in a source checkout or an editable install, the top-level ``models/`` beside the
    ``rvd`` package.
    """
    env = os.environ.get("RVD_MODELS_DIR")
    if env:
        return Path(env)
    packaged = importlib.resources.files("rvd") / "_models"
    if isinstance(packaged, Path) and packaged.is_dir():  # a wheel installs unzipped
        return packaged
    return Path(__file__).resolve().parent.parent / "models"


# --------------------------------------------------------------------------------------------
# Equation sets (pure CasADi functions)
# --------------------------------------------------------------------------------------------


def point_mass_acceleration(r, mu):
    r"""Point-mass gravity. Source: henderson_1992_nasa_cr185676 Eq. (B.1).

    .. math:: G(r) = -\mu\, R^{-3}\, r,\qquad R = |r|
    """
    r = ca.vertcat(r[0], r[1], r[2])
    return -mu * r / ca.norm_2(r) ** 3


def j2_acceleration(r, mu, j2, radius):
    r"""Point mass plus the J2 zonal term, in planet-fixed (or inertial, the field is
    axisymmetric) axes with z along the spin axis.

    Source: henderson_1992_nasa_cr185676 Eqs. (B.6)-(B.8). Deviation: ``j2`` is positive
    (+1.0826e-3 for Earth), not the seed's printed -1.0826271e-2.

    .. math::
        G = -\mu R^{-3}(I+\Phi)\,r,\quad
        \phi_x=\phi_y=\tfrac32 J_2\Big(\frac{R_E}{R}\Big)^2\Big(1-5\frac{z^2}{R^2}\Big),\quad
        \phi_z=\tfrac32 J_2\Big(\frac{R_E}{R}\Big)^2\Big(3-5\frac{z^2}{R^2}\Big)
    """
    r = ca.vertcat(r[0], r[1], r[2])
    rr = ca.sumsqr(r)
    big_r = ca.sqrt(rr)
    c = 1.5 * j2 * radius**2 / rr
    zz = r[2] ** 2 / rr
    phi_xy = c * (1 - 5 * zz)
    phi_z = c * (3 - 5 * zz)
    return -mu / big_r**3 * ca.vertcat((1 + phi_xy) * r[0], (1 + phi_xy) * r[1], (1 + phi_z) * r[2])


def j2_potential(r, mu, j2, radius):
    r"""Potential of the point-mass + J2 field (sign: :math:`G = +\nabla U`).

    .. math:: U = \frac{\mu}{R}\Big[1 - J_2\Big(\frac{R_E}{R}\Big)^2\,\frac{3z^2/R^2-1}{2}\Big]
    """
    r = ca.vertcat(r[0], r[1], r[2])
    rr = ca.sumsqr(r)
    big_r = ca.sqrt(rr)
    return mu / big_r * (1 - j2 * radius**2 / rr * (1.5 * r[2] ** 2 / rr - 0.5))


def _sectoral_factor(m: int) -> float:
    """sqrt((2m+1)/(2m)), times sqrt(2) for m = 1 (the delta_m0 of the normalization)."""
    f = math.sqrt((2 * m + 1) / (2 * m))
    return f * math.sqrt(2.0) if m == 1 else f


def _recursion_factors(n: int, m: int) -> tuple[float, float]:
    """a_nm, b_nm of the normalized vertical recursion (b = 0 when n - 2 < m)."""
    a = math.sqrt((4 * n * n - 1) / (n * n - m * m))
    if n - 2 < m:
        return a, 0.0
    b = math.sqrt((2 * n + 1) * ((n - 1) ** 2 - m * m) / ((2 * n - 3) * (n * n - m * m)))
    return a, b


def spherical_harmonic_potential(r, mu, radius, C, S, degree, order):
    r"""Potential of a fully normalized spherical-harmonic field, planet-fixed axes.

    Source: not in the seeds (Henderson's 4x4 field is named in Appendix C, not written out);
    normalized form of the Cunningham recursion, Montenbruck & Gill, *Satellite Orbits* (2000)
    §3.2.4, Eqs. (3.29)-(3.31), with :math:`\bar V_{nm} = N_{nm}V_{nm}`.

    .. math::
        U = \frac{\mu}{R_E}\sum_{n=0}^{N}\sum_{m=0}^{\min(n,M)}
            \big(\bar C_{nm}\bar V_{nm} + \bar S_{nm}\bar W_{nm}\big),\qquad
        \bar V_{00}=\frac{R_E}{r},\ \bar W_{00}=0,

        \bar V_{mm} = f_m\Big(\frac{xR_E}{r^2}\bar V_{m-1,m-1}
                           -\frac{yR_E}{r^2}\bar W_{m-1,m-1}\Big),
        \quad
        \bar W_{mm} = f_m\Big(\frac{xR_E}{r^2}\bar W_{m-1,m-1}
                           +\frac{yR_E}{r^2}\bar V_{m-1,m-1}\Big),

        \bar V_{nm} = a_{nm}\frac{zR_E}{r^2}\bar V_{n-1,m} - b_{nm}\frac{R_E^2}{r^2}\bar V_{n-2,m}
        \quad(\text{same for }\bar W),

    with :math:`f_m=\sqrt{(2m+1)/(2m)}` (times :math:`\sqrt2` for m = 1),
    :math:`a_{nm}=\sqrt{(4n^2-1)/(n^2-m^2)}`,
    :math:`b_{nm}=\sqrt{(2n+1)((n-1)^2-m^2)/((2n-3)(n^2-m^2))}`. ``C[n][m]``, ``S[n][m]`` are the
    normalized coefficients (``C[0][0] = 1``). Only numeric loops over (n, m): no branching on
    the position, so the expression is SX/MX/DM alike.
    """
    x, y, z = r[0], r[1], r[2]
    rr = x * x + y * y + z * z
    rho = radius / rr
    xr, yr, zr, rho2 = x * rho, y * rho, z * rho, radius * rho
    v_prev_sect, w_prev_sect = radius / ca.sqrt(rr), 0.0
    potential = 0.0
    for m in range(order + 1):
        if m > 0:
            f = _sectoral_factor(m)
            v_prev_sect, w_prev_sect = (
                f * (xr * v_prev_sect - yr * w_prev_sect),
                f * (xr * w_prev_sect + yr * v_prev_sect),
            )
        v_nm1, w_nm1 = v_prev_sect, w_prev_sect  # degree n-1 (starts at n = m)
        v_nm2, w_nm2 = 0.0, 0.0  # degree n-2
        for n in range(m, degree + 1):
            if n > m:
                a, b = _recursion_factors(n, m)
                v_n = a * zr * v_nm1 - b * rho2 * v_nm2
                w_n = a * zr * w_nm1 - b * rho2 * w_nm2
                v_nm2, w_nm2, v_nm1, w_nm1 = v_nm1, w_nm1, v_n, w_n
            c_nm, s_nm = C[n][m], S[n][m]
            if c_nm != 0.0:
                potential = potential + c_nm * v_nm1
            if m > 0 and s_nm != 0.0:
                potential = potential + s_nm * w_nm1
    return mu / radius * potential


# --------------------------------------------------------------------------------------------
# Field objects
# --------------------------------------------------------------------------------------------


class GravityField:
    """A gravity field: constants, CasADi Functions (built once) and checked numpy evaluation.

    Do not construct directly: use :func:`load_field`. Attributes: ``name``, ``kind``
    ("point_mass" | "j2" | "spherical_harmonics"), ``mu`` [m^3/s^2], ``radius`` [m],
    ``degree``, ``order``, ``j2``, ``C``/``S`` (normalized, (degree+1, degree+1)),
    ``flattening`` (for the sub-surface check), ``source``.
    """

    def __init__(self, *, name, kind, mu, radius, degree=0, order=0, j2=0.0, C=None, S=None,
                 flattening=0.0, source=""):
        self.name = name
        self.kind = kind
        self.mu = float(mu)
        self.radius = float(radius)
        self.degree = int(degree)
        self.order = int(order)
        self.j2 = float(j2)
        size = self.degree + 1
        self.C = np.zeros((size, size)) if C is None else np.array(C, dtype=float)
        self.S = np.zeros((size, size)) if S is None else np.array(S, dtype=float)
        self.C[0, 0] = 1.0
        self.flattening = float(flattening)
        self.source = source
        self._functions: dict[str, ca.Function] = {}

    def __repr__(self) -> str:
        return f"GravityField({self.name!r}, kind={self.kind!r}, degree={self.degree}, " \
               f"order={self.order})"

    @property
    def c_name(self) -> str:
        """Identifier used in Function (C symbol) names: ``rvd_gravity_<c_name>_...``."""
        return "".join(ch if ch.isalnum() else "_" for ch in self.name.lower())

    # symbolic ---------------------------------------------------------------------------
    def potential_expr(self, r_ecef):
        """Potential U (G = grad U) at ``r_ecef``, as a CasADi expression [m^2/s^2]."""
        if self.kind == "point_mass":
            return self.mu / ca.norm_2(ca.vertcat(r_ecef[0], r_ecef[1], r_ecef[2]))
        if self.kind == "j2":
            return j2_potential(r_ecef, self.mu, self.j2, self.radius)
        return spherical_harmonic_potential(
            r_ecef, self.mu, self.radius, self.C, self.S, self.degree, self.order
        )

    def _acceleration_sx(self, r_ecef):
        if self.kind == "point_mass":
            return point_mass_acceleration(r_ecef, self.mu)
        if self.kind == "j2":
            return j2_acceleration(r_ecef, self.mu, self.j2, self.radius)
        return ca.gradient(self.potential_expr(r_ecef), r_ecef)

    def _function(self, key: str) -> ca.Function:
        if key not in self._functions:
            r = ca.SX.sym("r_ecef", 3)
            g = self._acceleration_sx(r)
            base = f"rvd_gravity_{self.c_name}"
            if key == "accel":
                fun = ca.Function(f"{base}_accel", [r], [g], ["r_ecef"], ["g_ecef"])
            elif key == "px":
                fun = ca.Function(f"{base}_px", [r], [g, ca.jacobian(g, r)],
                                  ["r_ecef"], ["g_ecef", "px_ecef"])
            elif key == "potential":
                fun = ca.Function(f"{base}_potential", [r], [self.potential_expr(r)],
                                  ["r_ecef"], ["u"])
            elif key == "eci":
                r_eci = ca.SX.sym("r_eci", 3)
                theta = ca.SX.sym("greenwich_angle")
                C_ecef_from_eci = frames.C_ecef_from_eci(theta)
                g_eci = C_ecef_from_eci.T @ self._function("accel")(C_ecef_from_eci @ r_eci)
                fun = ca.Function(f"{base}_accel_eci", [r_eci, theta],
                                  [g_eci, ca.jacobian(g_eci, r_eci), ca.jacobian(g_eci, theta)],
                                  ["r_eci", "greenwich_angle"],
                                  ["g_eci", "px_eci", "dg_dgreenwich_eci"])
            else:  # pragma: no cover - internal keys only
                raise KeyError(key)
            self._functions[key] = fun
        return self._functions[key]

    def acceleration_function(self) -> ca.Function:
        """``rvd_gravity_<name>_accel``: r_ecef [m] -> g_ecef [m/s^2]."""
        return self._function("accel")

    def px_function(self) -> ca.Function:
        """``rvd_gravity_<name>_px``: r_ecef -> (g_ecef, px_ecef = dG/dX [1/s^2])."""
        return self._function("px")

    def potential_function(self) -> ca.Function:
        """``rvd_gravity_<name>_potential``: r_ecef -> U [m^2/s^2]."""
        return self._function("potential")

    def eci_function(self) -> ca.Function:
        """``rvd_gravity_<name>_accel_eci``: (r_eci, greenwich_angle) -> (g_eci, px_eci,
        dg_dgreenwich_eci), with r_ecef = rot3(greenwich_angle) r_eci."""
        return self._function("eci")

    def acceleration_expr(self, r_ecef):
        """G(r_ecef) in ECEF components, for a CasADi expression (SX inlines, MX calls)."""
        return self.acceleration_function()(r_ecef)

    # numeric ----------------------------------------------------------------------------
    def check_position(self, r_ecef, what: str = "r_ecef") -> np.ndarray:
        """``r_ecef`` as a float (3,) array, or ValueError naming what is wrong."""
        try:
            r = np.asarray(r_ecef, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{what} must be a numeric 3-vector in metres: {exc}") from None
        if r.shape != (3,):
            raise ValueError(f"{what} must have shape (3,) (metres), got shape {r.shape}")
        if not np.all(np.isfinite(r)):
            raise ValueError(f"{what} must be finite, got {r.tolist()}")
        a = self.radius
        b = a * (1.0 - self.flattening)
        ellipsoid = (r[0] ** 2 + r[1] ** 2) / a**2 + r[2] ** 2 / b**2
        if ellipsoid < 1.0:
            raise ValueError(
                f"{what} = {r.tolist()} m is below the surface of field {self.name!r} "
                f"(|r| = {np.linalg.norm(r):.1f} m; reference radius {a:.1f} m, flattening "
                f"{self.flattening:.6g}): the gravity model does not hold there"
            )
        return r

    def acceleration(self, r_ecef) -> np.ndarray:
        """Gravitational acceleration [m/s^2], (3,), ECEF, at a numpy (3,) position [m]."""
        r = self.check_position(r_ecef)
        return np.asarray(self.acceleration_function()(r)).reshape(3)

    def px_ecef(self, r_ecef) -> np.ndarray:
        """Gravity-gradient matrix dG/dX [1/s^2], (3, 3), ECEF components."""
        r = self.check_position(r_ecef)
        return np.asarray(self.px_function()(r)[1])

    def potential(self, r_ecef) -> float:
        """Potential U [m^2/s^2] at a numpy (3,) position, G = grad U."""
        r = self.check_position(r_ecef)
        return float(self.potential_function()(r))


def px_lvlh(field: GravityField, r_eci, v_eci, greenwich_angle_rad: float = 0.0) -> np.ndarray:
    r"""Henderson's :math:`\bar P_x`: dG/dX at the reference state, in LVLH, [1/s^2].

    Source: henderson_1992_nasa_cr185676 Eqs. (2.13)-(2.14), similarity transform

    .. math::
        \bar P_x = a_o^T\, C_{ecef\leftarrow eci}^T\, P_x^{ecef}\, C_{ecef\leftarrow eci}\, a_o,
        \qquad r_{ecef} = R_3(\theta_G)\, r_{eci},

    with :math:`a_o` = :func:`rvd.frames.C_eci_from_lvlh` of ``(r_eci, v_eci)`` and
    :math:`P_x^{ecef}` = ``ca.jacobian`` of the field's acceleration (not normalized by
    :math:`\mu/R^3`).
    """
    r = vector(r_eci, 3, "r_eci", broadcast=False)
    v = vector(v_eci, 3, "v_eci", broadcast=False)
    theta = float(greenwich_angle_rad)
    if not math.isfinite(theta):
        raise ValueError(f"greenwich_angle_rad must be finite, got {greenwich_angle_rad!r}")
    if np.linalg.norm(np.cross(r, v)) <= 1e-9 * np.linalg.norm(r) * max(np.linalg.norm(v), 1e-30):
        raise ValueError("r_eci and v_eci are parallel (or v_eci is zero): the LVLH frame "
                         "(orbit normal) is undefined")
    C_ecef = np.asarray(frames.C_ecef_from_eci(theta))
    field.check_position(C_ecef @ r, what="r_eci (as r_ecef)")
    px_eci = np.asarray(field.eci_function()(r, theta)[1])
    a_o = np.asarray(frames.C_eci_from_lvlh(r, v))
    return a_o.T @ px_eci @ a_o


# --------------------------------------------------------------------------------------------
# Loading
# --------------------------------------------------------------------------------------------


def _read_toml_coefficients(path: Path) -> dict:
    data = read_toml(path, "gravity")
    allowed = {"name", "source", "gm_m3_s2", "radius_m", "normalization", "max_degree",
               "coefficients", "flattening", "tide_system"}
    unknown = sorted(set(data) - allowed)
    if unknown:
        raise InputError(f"gravity file {path}: unknown key(s) {unknown}; allowed: "
                         f"{sorted(allowed)}")
    for key in ("gm_m3_s2", "radius_m", "max_degree", "coefficients"):
        if key not in data:
            raise InputError(f"gravity file {path}: missing key {key!r}")
    if data.get("normalization", "fully-normalized") != "fully-normalized":
        raise InputError(f"gravity file {path}: normalization must be 'fully-normalized', got "
                         f"{data['normalization']!r}")
    rows = []
    for i, row in enumerate(data["coefficients"]):
        try:
            if not (isinstance(row, list) and len(row) == 4):
                raise TypeError
            rows.append((int(row[0]), int(row[1]), float(row[2]), float(row[3])))
        except (TypeError, ValueError):
            raise InputError(f"gravity file {path}: coefficients[{i}] must be [n, m, Cbar, Sbar]"
                             ) from None
    try:
        return {
            "name": str(data.get("name", path.stem)),
            "source": str(data.get("source", str(path))),
            "mu": float(data["gm_m3_s2"]),
            "radius": float(data["radius_m"]),
            "max_degree": int(data["max_degree"]),
            "flattening": float(data.get("flattening", 0.0)),
            "rows": rows,
        }
    except (TypeError, ValueError) as exc:
        raise InputError(f"gravity file {path}: gm_m3_s2, radius_m, max_degree and flattening "
                         f"must be numbers: {exc}") from None


def _read_icgem(path: Path) -> dict:
    """ICGEM ``.gfc`` format: header keys between ``begin_of_head`` and ``end_of_head``, then
    ``gfc n m C S [sigmaC sigmaS]`` lines (fully normalized)."""
    header: dict[str, str] = {}
    rows = []
    in_head = True
    try:
        fh = open(path, encoding="utf-8", errors="replace")
    except OSError as exc:
        raise InputError(f"gravity file {path}: cannot read it: {exc.strerror}") from None
    with fh:
        for lineno, line in enumerate(fh, 1):
            parts = line.split()
            if not parts:
                continue
            if in_head:
                if parts[0] == "end_of_head":
                    in_head = False
                elif len(parts) >= 2:
                    header[parts[0]] = parts[1]
                continue
            if parts[0] != "gfc":
                continue
            try:
                n, m = int(parts[1]), int(parts[2])
                c, s = (float(p.replace("D", "e").replace("d", "e")) for p in parts[3:5])
            except (IndexError, ValueError):
                raise InputError(f"gravity file {path}, line {lineno}: bad gfc line") from None
            rows.append((n, m, c, s))
    for key in ("earth_gravity_constant", "radius", "max_degree"):
        if key not in header:
            raise InputError(f"gravity file {path}: ICGEM header lacks {key!r}")
    if header.get("norm", "fully_normalized") != "fully_normalized":
        raise InputError(f"gravity file {path}: norm must be fully_normalized")
    try:
        return {
            "name": header.get("modelname", path.stem),
            "source": f"ICGEM file {path.name}",
            "mu": float(header["earth_gravity_constant"]),
            "radius": float(header["radius"]),
            "max_degree": int(header["max_degree"]),
            "flattening": 0.0,
            "rows": rows,
        }
    except ValueError as exc:
        raise InputError(f"gravity file {path}: bad ICGEM header value: {exc}") from None


def _read_coefficient_file(path: Path) -> dict:
    if path.is_dir():
        raise InputError(f"gravity file {path} is a folder, not a .toml or ICGEM .gfc file")
    if not path.is_file():
        raise InputError(f"gravity file {path} does not exist")
    if path.suffix == ".toml":
        return _read_toml_coefficients(path)
    if path.suffix == ".gfc":
        return _read_icgem(path)
    raise InputError(f"gravity file {path}: unsupported extension {path.suffix!r} "
                     "(use .toml or ICGEM .gfc)")


def _egm96() -> dict:
    return _read_coefficient_file(models_dir() / "gravity" / "egm96.toml")


def load_field(name: str, degree: int | None = None, order: int | None = None) -> GravityField:
    """Load a gravity field.

    ``name``: ``"point_mass"``, ``"j2"`` (GM, radius and J2 = -sqrt(5) Cbar_20 from the
    shipped EGM96 file), ``"egm96"``, or a path to a coefficient file (.toml or ICGEM .gfc).
    ``degree``/``order`` truncate a spherical-harmonic field (defaults: the file's maximum
    degree; order = degree). Raises :class:`rvd.errors.InputError` (a ``ValueError``) naming
    the problem.
    """
    if not isinstance(name, str | os.PathLike):
        raise InputError(f"gravity field name must be a string or path, got {name!r}")
    for label, value in (("degree", degree), ("order", order)):
        if value is not None and (isinstance(value, bool) or not isinstance(value, int)
                                  or value < 0):
            raise InputError(f"{label} must be a non-negative integer, got {value!r}")
    name_str = os.fspath(name)
    if name_str in ("point_mass", "j2"):
        if degree is not None or order is not None:
            raise InputError(f"degree/order apply to spherical-harmonic fields, not {name_str!r}")
        egm = _egm96()
        common = dict(mu=egm["mu"], radius=egm["radius"], flattening=egm["flattening"])
        if name_str == "point_mass":
            return GravityField(name="point_mass", kind="point_mass",
                                source=f"GM of {egm['name']}", **common)
        c20 = next((c for n, m, c, _ in egm["rows"] if (n, m) == (2, 0)), None)
        if c20 is None:
            raise InputError(f"{egm['name']} file holds no Cbar_20: cannot form J2")
        return GravityField(name="j2", kind="j2", degree=2, j2=-math.sqrt(5.0) * c20,
                            source=f"J2 = -sqrt(5) Cbar_20 of {egm['name']}", **common)
    if name_str == "egm96":
        data = _egm96()
    elif os.sep in name_str or name_str.endswith((".toml", ".gfc")) or Path(name_str).exists():
        data = _read_coefficient_file(Path(name_str))
    else:
        raise InputError(f"unknown gravity field {name_str!r}: use one of {list(FIELD_NAMES)} "
                         "or a path to a .toml/.gfc coefficient file")
    max_degree = data["max_degree"]
    degree = max_degree if degree is None else degree
    order = degree if order is None else order
    if degree > max_degree:
        raise InputError(f"degree {degree} is above what {data['name']!r} holds "
                         f"(max_degree {max_degree})")
    if order > degree:
        raise InputError(f"order {order} must not exceed degree {degree}")
    C = np.zeros((degree + 1, degree + 1))
    S = np.zeros((degree + 1, degree + 1))
    C[0, 0] = 1.0
    for n, m, c, s in data["rows"]:
        if m > n or n < 0 or m < 0:
            raise InputError(f"{data['name']}: invalid coefficient index (n={n}, m={m})")
        if n <= degree and m <= order and n >= 1:
            C[n, m] = c
            S[n, m] = s
    label = data["name"] if (degree, order) == (max_degree, max_degree) else \
        f"{data['name']}_{degree}x{order}"
    return GravityField(name=label, kind="spherical_harmonics", mu=data["mu"],
                        radius=data["radius"], degree=degree, order=order, C=C, S=S,
                        flattening=data["flattening"], source=data["source"])
