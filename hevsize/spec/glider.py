"""The glider section of a specification file and its conversion to `roadload.Glider`.

Engineering units (km/h, %, kPa) are accepted here, named in the field, and converted to SI
once, through `hevsize.units`, when the core dataclass is built.
"""

from __future__ import annotations

import math
from typing import Any, Self

from pydantic import Field, model_validator

from hevsize import coastdown, roadload, units
from hevsize.spec.common import (
    MAX_VEHICLE_MASS_KG,
    MIN_TYRE_RADIUS_M,
    MIN_VEHICLE_MASS_KG,
    StrictModel,
)

#: Equivalent-mass factor of wheels and tyres when none is given [-] (Gillespie 1992, ch. 2:
#: mass factor 1 + 0.04 + 0.0025 N^2, of which 0.04 is the wheels).
DEFAULT_WHEEL_MASS_FACTOR = 1.04

#: Highest speed up to which a coast-down or US target road load must stay positive
#: [km/h]: above the top speed of the cars and light trucks the tool sizes. A fit may
#: have a small negative F1 or B, but must not make the road push the vehicle.
ROAD_LOAD_CHECK_SPEED_KPH = 250.0


class GliderSpec(StrictModel):
    """The glider: everything of the vehicle that is not powertrain.

    Road load is given in exactly one of three forms: physical coefficients
    (``cd``, ``frontal_area_m2``, ``crr``), SI coast-down coefficients (``f0_n``,
    ``f1_n_per_m_per_s``, ``f2_n_per_m2_per_s2``), or US target coefficients (``a_lbf``,
    ``b_lbf_per_mph``, ``c_lbf_per_mph2``).
    """

    mass_kg: float = Field(
        ge=MIN_VEHICLE_MASS_KG,
        le=MAX_VEHICLE_MASS_KG,
        description="Test mass [kg] (curb mass plus test load).",
    )
    gross_mass_kg: float | None = Field(
        default=None,
        ge=MIN_VEHICLE_MASS_KG,
        le=MAX_VEHICLE_MASS_KG,
        description="Gross vehicle mass [kg] for grade checks.",
    )
    tyre_radius_m: float = Field(
        ge=MIN_TYRE_RADIUS_M, le=1.0, description="Tyre dynamic rolling radius [m]."
    )

    cd: float | None = Field(default=None, gt=0, lt=2, description="Drag coefficient [-].")
    frontal_area_m2: float | None = Field(default=None, gt=0, le=15, description="[m^2].")
    crr: float | None = Field(default=None, ge=0, lt=0.1, description="Rolling coeff. [-].")

    f0_n: float | None = Field(default=None, ge=0, description="Coast-down F0 [N].")
    f1_n_per_m_per_s: float | None = Field(default=None, description="Coast-down F1 [N/(m/s)].")
    f2_n_per_m2_per_s2: float | None = Field(
        default=None, gt=0, description="Coast-down F2 [N/(m/s)^2]."
    )
    a_lbf: float | None = Field(default=None, ge=0, description="US target A [lbf].")
    b_lbf_per_mph: float | None = Field(default=None, description="US target B [lbf/mph].")
    c_lbf_per_mph2: float | None = Field(default=None, gt=0, description="US target C [lbf/mph^2].")

    air_density_kg_per_m3: float | None = Field(default=None, gt=0.5, lt=1.6)
    ambient_temperature_c: float | None = Field(default=None, gt=-60, lt=60)
    ambient_pressure_kpa: float | None = Field(default=None, gt=50, lt=110)

    rotating_mass_factor: float | None = Field(
        default=None,
        ge=1.0,
        lt=2.0,
        description="Equivalent-mass factor of the wheels and tyres m_e/m [-]; default 1.04.",
    )
    wheel_inertia_kg_m2: float | None = Field(
        default=None, ge=0, description="Sum of the inertias of all wheels and tyres [kg m^2]."
    )
    driveline_inertia_kg_m2: float | None = Field(
        default=None, ge=0, description="Driveline inertia upstream of a ratio [kg m^2]."
    )
    driveline_ratio: float | None = Field(
        default=None, gt=0, description="Ratio between driveline inertia and wheels [-]."
    )

    grade_pct: float | None = Field(
        default=None,
        gt=-50,
        lt=100,
        description="Constant road grade [%]; omit to use the cycle's.",
    )
    head_wind_kph: float = Field(default=0.0, gt=-100, lt=100, description="Head wind [km/h].")

    @model_validator(mode="after")
    def _one_road_load_form(self) -> Self:
        forms = {
            "physical (cd, frontal_area_m2, crr)": (self.cd, self.frontal_area_m2, self.crr),
            "coast-down (f0_n, f1_n_per_m_per_s, f2_n_per_m2_per_s2)": (
                self.f0_n,
                self.f1_n_per_m_per_s,
                self.f2_n_per_m2_per_s2,
            ),
            "US target (a_lbf, b_lbf_per_mph, c_lbf_per_mph2)": (
                self.a_lbf,
                self.b_lbf_per_mph,
                self.c_lbf_per_mph2,
            ),
        }
        given = [name for name, values in forms.items() if any(v is not None for v in values)]
        if len(given) != 1:
            raise ValueError(
                "give the road load in exactly one form: "
                + "; or ".join(forms)
                + (f" (found {len(given)}: {', '.join(given)})" if given else "")
            )
        missing = [
            field
            for field, value in zip(_form_fields(given[0]), forms[given[0]], strict=True)
            if value is None and field not in _OPTIONAL_ROAD_LOAD_FIELDS
        ]
        if missing:
            raise ValueError(f"road load form {given[0]} is missing {', '.join(missing)}")
        problem = self.road_load_problem(ROAD_LOAD_CHECK_SPEED_KPH)
        if problem:
            raise ValueError(problem)
        if self.air_density_kg_per_m3 is not None and self.ambient_temperature_c is not None:
            raise ValueError("give air_density_kg_per_m3 or ambient conditions, not both")
        if (self.ambient_temperature_c is None) != (self.ambient_pressure_kpa is None):
            raise ValueError("ambient_temperature_c and ambient_pressure_kpa go together")
        if self.rotating_mass_factor is not None and self.wheel_inertia_kg_m2 is not None:
            raise ValueError("give rotating_mass_factor or wheel_inertia_kg_m2, not both")
        if self.gross_mass_kg is not None and self.gross_mass_kg < self.mass_kg:
            raise ValueError("gross_mass_kg must not be below mass_kg")
        return self

    def road_load_problem(self, max_speed_kph: float, limit_source: str = "") -> str | None:
        """Why a coast-down or US target road load is not positive up to `max_speed_kph`
        [km/h] (a field named `limit_source`, if any), naming the first speed where it
        fails; None when it is positive."""
        coefficients = self.coastdown_coefficients()
        if coefficients is None:
            return None  # the physical form's terms are each non-negative
        speed = _first_nonpositive_speed_m_per_s(*coefficients, units.kph_to_m_per_s(max_speed_kph))
        if speed is None:
            return None
        form, linear = (
            ("F0 + F1 v + F2 v^2", "f1_n_per_m_per_s")
            if self.f0_n is not None
            else ("A + B v + C v^2", "b_lbf_per_mph")
        )
        return (
            f"road load {form} is not positive at {units.m_per_s_to_kph(speed):.1f} km/h: "
            f"it must stay > 0 from 0 to {max_speed_kph:g} km/h"
            + (f" ({limit_source})" if limit_source else "")
            + f"; check {linear}"
        )

    def coastdown_coefficients(self) -> tuple[float, float, float] | None:
        """SI ``(F0 [N], F1 [N/(m/s)], F2 [N/(m/s)^2])`` of a coast-down or US target road
        load; None for the physical form."""
        if self.f0_n is not None and self.f2_n_per_m2_per_s2 is not None:
            return self.f0_n, self.f1_n_per_m_per_s or 0.0, self.f2_n_per_m2_per_s2
        if self.a_lbf is not None and self.c_lbf_per_mph2 is not None:
            return coastdown.coastdown_from_us_abc(
                self.a_lbf, self.b_lbf_per_mph or 0.0, self.c_lbf_per_mph2
            )
        return None

    def air_density(self) -> float:
        """Air density [kg/m^3]: given, from ambient conditions, or the standard value."""
        if self.air_density_kg_per_m3 is not None:
            return self.air_density_kg_per_m3
        if self.ambient_temperature_c is not None and self.ambient_pressure_kpa is not None:
            return roadload.air_density_kg_per_m3(
                self.ambient_temperature_c, self.ambient_pressure_kpa * 1000.0
            )
        return units.STANDARD_AIR_DENSITY_KG_PER_M3

    def rotating_mass(self) -> float:
        """Equivalent translational mass of the wheels and tyres [kg].

        Default, when the file gives neither a factor nor inertias: 4 % of the mass, the
        wheel term of Gillespie's mass factor ``1 + 0.04 + 0.0025 N^2`` (T. D. Gillespie,
        *Fundamentals of Vehicle Dynamics*, SAE 1992, ch. 2, "Acceleration performance").
        The engine and driveline term ``0.0025 N^2`` depends on the gear; the forward
        performance model adds the powertrain inertias through each ratio itself.
        """
        if self.rotating_mass_factor is not None:
            return roadload.rotating_mass_from_factor(self.mass_kg, self.rotating_mass_factor)
        if self.wheel_inertia_kg_m2 is not None:
            return roadload.rotating_mass_from_inertias(
                self.wheel_inertia_kg_m2,
                self.tyre_radius_m,
                self.driveline_inertia_kg_m2 or 0.0,
                self.driveline_ratio or 1.0,
            )
        return roadload.rotating_mass_from_factor(self.mass_kg, DEFAULT_WHEEL_MASS_FACTOR)

    def to_glider(self) -> roadload.Glider:
        """Build the core `Glider` in SI units."""
        rho = self.air_density()
        common: dict[str, Any] = {
            "mass_kg": self.mass_kg,
            "gross_mass_kg": self.gross_mass_kg or self.mass_kg,
            "tyre_radius_m": self.tyre_radius_m,
            "air_density_kg_per_m3": rho,
            "rotating_mass_kg": self.rotating_mass(),
            "head_wind_m_per_s": units.kph_to_m_per_s(self.head_wind_kph),
            "grade_frac": None
            if self.grade_pct is None
            else self.grade_pct * units.PERCENT_TO_FRAC,
        }
        if self.cd is not None and self.frontal_area_m2 is not None and self.crr is not None:
            return roadload.Glider(
                cd=self.cd, frontal_area_m2=self.frontal_area_m2, crr=self.crr, **common
            )
        coefficients = self.coastdown_coefficients()
        assert coefficients is not None  # validated: exactly one road-load form
        f0, f1, f2 = coefficients
        return roadload.Glider.from_coastdown(
            f0_n=f0, f1_n_per_m_per_s=f1, f2_n_per_m2_per_s2=f2, **common
        )


def _first_nonpositive_speed_m_per_s(
    f0_n: float, f1_n_per_m_per_s: float, f2_n_per_m2_per_s2: float, max_speed_m_per_s: float
) -> float | None:
    """Lowest speed in (0, max] at which ``F0 + F1 v + F2 v^2 <= 0`` [m/s], else None.

    With ``F0 >= 0`` and ``F2 > 0`` the parabola can only reach zero at a positive speed
    when ``F1 < 0``; it then does at its smaller root ``(-F1 - sqrt(F1^2 - 4 F0 F2)) /
    (2 F2)`` if the discriminant is not negative.
    """
    discriminant = f1_n_per_m_per_s**2 - 4.0 * f0_n * f2_n_per_m2_per_s2
    if f1_n_per_m_per_s >= 0 or discriminant < 0:
        return None
    root = (-f1_n_per_m_per_s - math.sqrt(discriminant)) / (2.0 * f2_n_per_m2_per_s2)
    return None if root > max_speed_m_per_s else root


_OPTIONAL_ROAD_LOAD_FIELDS = frozenset({"f1_n_per_m_per_s", "b_lbf_per_mph"})


def _form_fields(form: str) -> list[str]:
    """The field names listed in a road-load form's label."""
    return [name.strip() for name in form.split("(")[1].rstrip(")").split(",")]


class GliderFile(StrictModel):
    """A file that describes a glider only (enough for ``hevsize roadload``)."""

    name: str = Field(min_length=1)
    description: str | None = None
    glider: GliderSpec
