"""Physical constants used across qcsnet, SI units, with their sources."""

import math

SPEED_OF_LIGHT_M_S = 299_792_458.0  # exact, SI definition
GM_EARTH_M3_S2 = 3.986004418e14  # WGS-84 / IERS 2010 geocentric gravitational constant
EARTH_RADIUS_M = 6_371_000.0  # IUGG mean radius (also Khatri et al. 2021's R)
EARTH_EQUATORIAL_RADIUS_M = 6_378_137.0  # WGS-84 semi-major axis, reference radius of J2
EARTH_J2 = 1.08262668e-3  # EGM2008 zonal harmonic (unnormalised), IERS 2010
SIDEREAL_DAY_S = 86_164.0905  # mean sidereal day, IERS / Astronomical Almanac
EARTH_ROTATION_RAD_S = 7.2921150e-5  # IERS nominal mean angular velocity of the Earth
SOLAR_DAY_S = 86_400.0  # mean solar day; Khatri et al.'s code rotates Earth once per this
KHATRI_EARTH_ROTATION_RAD_S = 2.0 * math.pi / SOLAR_DAY_S  # the published code's rate, for comparison
WGS84_FLATTENING = 1.0 / 298.257223563  # WGS-84 ellipsoid flattening (NIMA TR8350.2)
GMST_RATE_RAD_S = 2.0 * math.pi * 1.00273790935 / SOLAR_DAY_S  # dGMST/dUT1 (Aoki et al. 1982), TEME passes
GEOID_POTENTIAL_M2_S2 = 62_636_856.0  # W0, IERS Conventions 2010 Table 1.1 (gravity + rotation on the geoid)

# Input ceilings shared by several layers (each checked where the value is used)
MAX_SOURCE_RATE_HZ = 1e10  # pairs/s: 1000x the paper's 1e7; no SPDC source or detector comes close
MAX_SEED = 2**64 - 1  # seeds are NumPy SeedSequence entropy: unsigned 64-bit
MAX_RC_EBITS_S = 1e12  # cut-off rate R_c: above any pair source (the ceiling of every rc input)
