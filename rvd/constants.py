"""Physical constants, each with its source. SI units throughout.

Gravity-field constants that belong to one model (GM, reference radius, J2 and the other
coefficients) live in ``models/gravity/*.toml`` and are read through :mod:`rvd.gravity`; the
values here are the Earth's radius for problem files that give an altitude, its rotation rate
and unit conversions.
"""

#: Earth equatorial (reference) radius [m]. Source: EGM96 reference radius a = 6378136.3 m.
R_EARTH = 6378136.3

#: Earth rotation rate [rad/s]. Source: IERS Conventions (2010), nominal mean angular velocity
#: 7.292115e-5 rad/s (also WGS-84).
OMEGA_EARTH = 7.292115e-5

#: International nautical mile [m] (exact by definition).
NAUTICAL_MILE = 1852.0
