"""Exact unit-conversion constants: the only place engineering units meet SI.

hevsize computes in SI throughout (m, s, kg, N, W, J, rad/s, fractions). Engineering
units (km/h, mph, kW, kWh, Wh/km, rpm, %, L/100 km, lbf) appear only in YAML input and in
reports, and are converted through the constants below, each exact by definition unless its
comment says otherwise.

References
----------
.. [1] BIPM, *The International System of Units (SI)*, 9th ed., 2019.
.. [2] NIST Special Publication 811, *Guide for the Use of the International System of
   Units*, 2008 ed., Appendix B (exact definitions of the international foot, pound,
   US gallon; standard gravity).
"""

from __future__ import annotations

import math

# --- speed -------------------------------------------------------------------------------
#: 1 km/h in m/s (exact: 1000 m / 3600 s).
KPH_TO_M_PER_S: float = 1000.0 / 3600.0
#: 1 international mile in m (exact, NIST SP 811 B.8).
MILE_TO_M: float = 1609.344
#: 1 mph in m/s (exact: 1609.344 m / 3600 s = 0.44704).
MPH_TO_M_PER_S: float = MILE_TO_M / 3600.0

# --- rotation ----------------------------------------------------------------------------
#: 1 rpm in rad/s (exact: 2 pi rad / 60 s).
RPM_TO_RAD_PER_S: float = 2.0 * math.pi / 60.0

# --- power and energy --------------------------------------------------------------------
#: 1 kW in W.
KW_TO_W: float = 1000.0
#: 1 Wh in J (exact: 3600 J).
WH_TO_J: float = 3600.0
#: 1 kWh in J (exact: 3.6 MJ).
KWH_TO_J: float = 3.6e6
#: 1 km in m.
KM_TO_M: float = 1000.0

# --- force, mass, gravity ----------------------------------------------------------------
#: Standard acceleration of gravity [m/s^2] (exact by definition, 3rd CGPM 1901; NIST SP 811).
STANDARD_GRAVITY_M_PER_S2: float = 9.80665
#: 1 pound (avoirdupois) in kg (exact, NIST SP 811 B.8).
LB_TO_KG: float = 0.45359237
#: 1 pound-force in N (exact: 0.45359237 kg x 9.80665 m/s^2).
LBF_TO_N: float = LB_TO_KG * STANDARD_GRAVITY_M_PER_S2

# --- volume ------------------------------------------------------------------------------
#: 1 L in m^3.
L_TO_M3: float = 1.0e-3
#: 1 US liquid gallon in L (exact: 231 in^3, NIST SP 811 B.8).
GALLON_US_TO_L: float = 3.785411784

# --- dimensionless -----------------------------------------------------------------------
#: 1 % as a fraction.
PERCENT_TO_FRAC: float = 0.01

# --- thermodynamic reference state -------------------------------------------------------
#: Specific gas constant of dry air [J/(kg K)]: R* / M with R* = 8.31432 J/(mol K) and
#: M = 28.96442 g/mol (ISO 2533:1975 Standard Atmosphere, as ICAO Doc 7488). The U.S.
#: Standard Atmosphere 1976 (NOAA-S/T 76-1562) takes the same R* with M0 = 28.9644 g/mol,
#: 287.0531: 7e-7 apart, far below any road-load effect.
R_DRY_AIR_J_PER_KG_K: float = 287.05287
#: 0 degC in K (exact).
CELSIUS_ZERO_K: float = 273.15
#: Standard sea-level pressure [Pa] (exact, U.S. Standard Atmosphere 1976).
STANDARD_PRESSURE_PA: float = 101325.0
#: Standard sea-level air density [kg/m^3] at 15 degC (U.S. Standard Atmosphere 1976).
STANDARD_AIR_DENSITY_KG_PER_M3: float = 1.225


def kph_to_m_per_s(speed_kph: float) -> float:
    """Convert a speed from km/h to m/s."""
    return speed_kph * KPH_TO_M_PER_S


def m_per_s_to_kph(speed_m_per_s: float) -> float:
    """Convert a speed from m/s to km/h."""
    return speed_m_per_s / KPH_TO_M_PER_S


def j_per_m_to_wh_per_km(energy_j_per_m: float) -> float:
    """Convert a specific energy from J/m to Wh/km (1 J/m = 1000/3600 Wh/km)."""
    return energy_j_per_m * KM_TO_M / WH_TO_J
