"""Physical constants, each with its source. SI units throughout.

Gravity-field constants that belong to one model (GM, reference radius, coefficients) live in
``models/gravity/*.toml`` and are read through :mod:`rvd.gravity`; the values here are the
defaults for the closed-form point-mass and J2 fields and for unit conversions.
"""

#: Earth gravitational parameter GM [m^3/s^2]. Source: EGM96 (Lemoine et al. 1998,
#: NASA/TP-1998-206861), the value shipped with its coefficients; also WGS-84.
MU_EARTH = 3.986004418e14

#: Earth equatorial (reference) radius [m]. Source: EGM96 reference radius a = 6378136.3 m.
R_EARTH = 6378136.3

#: Earth second zonal harmonic J2 [-], positive in the convention of
#: henderson_1992_nasa_cr185676 Eq. (B.8). Source: EGM96, J2 = -sqrt(5) * Cbar_20
#: = 1.0826266836e-3. Deviation: the seed prints "-1.0826271e-2", wrong in sign and magnitude
#: (../shared/equations/henderson.md, Correction in Appendix B).
J2_EARTH = 1.0826266836e-3

#: Earth rotation rate [rad/s]. Source: IERS Conventions (2010), nominal mean angular velocity
#: 7.292115e-5 rad/s (also WGS-84).
OMEGA_EARTH = 7.292115e-5

#: Standard gravity g0 [m/s^2]. Source: CGPM 1901 (exact by definition).
G0 = 9.80665

#: International nautical mile [m] (exact by definition).
NAUTICAL_MILE = 1852.0
