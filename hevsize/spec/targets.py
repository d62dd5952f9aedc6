"""The targets file (``hevsize size TARGETS.yaml``): validation and conversion to
`hevsize.sizing.targets.DesignTargets`.

Engineering units live here only (km/h, %, km, kW, kWh, L/100 km, Wh/km, rpm) and are
converted once through `hevsize.units`. The ``glider`` section is the foundation's
`GliderSpec` (``mass_kg`` is the glider **without powertrain**; ``gross_mass_kg`` is not
allowed: gross = test mass + ``design.payload_kg``) plus the traction fields. The
``aux`` section is the vehicle file's `AuxSpec`.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Literal, Self

from pydantic import Field, field_validator, model_validator

from hevsize import units
from hevsize.components import maps
from hevsize.components.masses import (
    BatteryMassModel,
    EngineMassModel,
    GearboxMassModel,
    MachineMassModel,
    MassModels,
)
from hevsize.cycles import shipped_cycle_names
from hevsize.sizing import targets as core
from hevsize.spec.common import StrictModel, did_you_mean, load_file
from hevsize.spec.glider import ROAD_LOAD_CHECK_SPEED_KPH, GliderSpec
from hevsize.spec.vehicle import (
    MAX_NOMINAL_VOLTAGE_V,
    MIN_NOMINAL_VOLTAGE_V,
    AuxSpec,
    EnergyManagementSpec,
    VehicleFile,
    shipped_map,
)
from hevsize.vehicle import FUEL_FAMILIES, Architecture, Traction

#: Architecture names of a targets file → (architecture, plug-in).
ARCHITECTURES: dict[str, tuple[Architecture, bool]] = {
    "conventional": (Architecture.conventional, False),
    "bev": (Architecture.bev, False),
    "p2": (Architecture.p2, False),
    "p2_phev": (Architecture.p2, True),
    "p4": (Architecture.p4, False),
    "p4_phev": (Architecture.p4, True),
    "p2_p4": (Architecture.p2_p4, False),
    "p2_p4_phev": (Architecture.p2_p4, True),
    "series": (Architecture.series, False),
    "series_phev": (Architecture.series, True),
}
#: What `load_targets_file` says of a vehicle file.
IS_A_VEHICLE_FILE = "this is a vehicle file; use `hevsize evaluate`, `performance` or `design`"

ArchitectureName = Literal[
    "conventional",
    "bev",
    "p2",
    "p2_phev",
    "p4",
    "p4_phev",
    "p2_p4",
    "p2_p4_phev",
    "series",
    "series_phev",
]


def _check_cycle(name: str, combined: bool = False) -> str:
    valid = shipped_cycle_names() + ([core.COMBINED_CYCLE] if combined else [])
    if name not in valid:
        raise ValueError(f"unknown cycle {name!r}; valid: {', '.join(valid)}")
    return name


class TargetGliderSpec(GliderSpec):
    """The glider without powertrain, with what the traction limits need."""

    wheelbase_m: float = Field(default=2.7, gt=0.5, lt=10, description="[m].")
    cg_height_m: float = Field(default=0.55, gt=0.1, lt=3, description="[m].")
    front_axle_load_pct: float = Field(default=58.0, gt=0, lt=100, description="Static [%].")
    tyre_road_friction: float = Field(default=0.9, gt=0, le=2, description="mu [-].")

    @model_validator(mode="after")
    def _no_gross_mass(self) -> Self:
        if self.gross_mass_kg is not None:
            raise ValueError(
                "gross_mass_kg is not used in a targets file: gross mass = test mass + "
                "design.payload_kg"
            )
        return self

    def traction(self) -> Traction:
        """The core `Traction`."""
        return Traction(
            wheelbase_m=self.wheelbase_m,
            cg_height_m=self.cg_height_m,
            front_axle_load_frac=self.front_axle_load_pct * units.PERCENT_TO_FRAC,
            tyre_road_friction=self.tyre_road_friction,
        )


class GradeSpec(StrictModel):
    """A gradeability target."""

    percent: float = Field(gt=0, lt=100, description="Grade [%].")
    speed_kph: float = Field(gt=0, lt=300, description="Speed [km/h].")
    duration_s: float | None = Field(default=None, gt=0, description="[s]; omit: indefinite.")
    mass: Literal["test", "gross"] = "gross"
    engine_only: bool = Field(default=True, description="Engine alone (charge-sustaining).")

    def build(self, sustained: bool) -> core.GradeTarget:
        """The core target."""
        return core.GradeTarget(
            grade_frac=self.percent * units.PERCENT_TO_FRAC,
            speed_m_per_s=units.kph_to_m_per_s(self.speed_kph),
            duration_s=math.inf if self.duration_s is None else self.duration_s,
            loaded=self.mass == "gross",
            engine_only=self.engine_only if sustained else False,
        )


class RangeSpec(StrictModel):
    """A range on a named cycle."""

    km: float = Field(gt=0, lt=5000)
    cycle: str = "udds"
    soc_window_pct: tuple[float, float] | None = Field(
        default=None, strict=False, description="Usable SOC window [%] (low, high)."
    )  # lax: YAML gives a list; the items stay strict

    @model_validator(mode="after")
    def _valid(self) -> Self:
        _check_cycle(self.cycle)
        if self.soc_window_pct is not None:
            low, high = self.soc_window_pct
            if not 0 <= low < high <= 100:
                raise ValueError("soc_window_pct must be (low, high) with 0 <= low < high <= 100")
        return self

    def build(self) -> core.RangeTarget:
        """The core target."""
        return core.RangeTarget(self.km * units.KM_TO_M, self.cycle)


class FuelBudgetSpec(StrictModel):
    """Fuel budget on a cycle (or ``combined``: 55 % UDDS / 45 % HWFET)."""

    l_per_100km: float = Field(gt=0, lt=100)
    cycle: str = core.COMBINED_CYCLE

    @model_validator(mode="after")
    def _valid(self) -> Self:
        _check_cycle(self.cycle, combined=True)
        return self

    def build(self) -> core.BudgetTarget:
        """The core target (m³/m)."""
        per_m = self.l_per_100km * units.L_TO_M3 / (100.0 * units.KM_TO_M)
        return core.BudgetTarget(self.cycle, per_m)


class EnergyBudgetSpec(StrictModel):
    """Energy budget (fuel LHV + battery DC) on a cycle or ``combined``."""

    wh_per_km: float = Field(gt=0, lt=5000)
    cycle: str = core.COMBINED_CYCLE

    @model_validator(mode="after")
    def _valid(self) -> Self:
        _check_cycle(self.cycle, combined=True)
        return self

    def build(self) -> core.BudgetTarget:
        """The core target (J/m)."""
        return core.BudgetTarget(self.cycle, self.wh_per_km * units.WH_TO_J / units.KM_TO_M)


class TargetsSpec(StrictModel):
    """The performance targets; every one is optional."""

    accel_0_100_kph_s: float | None = Field(default=None, gt=0, lt=60)
    accel_0_97_kph_s: float | None = Field(default=None, gt=0, lt=60)
    accel_0_60_mph_s: float | None = Field(default=None, gt=0, lt=60)
    passing_80_120_kph_s: float | None = Field(default=None, gt=0, lt=60)
    top_speed_kph: float | None = Field(default=None, gt=20, lt=500)
    ev_top_speed_kph: float | None = Field(default=None, gt=10, lt=500)
    grade_sustained: GradeSpec | None = None
    grade_peak: GradeSpec | None = None
    start_grade_percent: float | None = Field(default=None, gt=0, lt=100)
    ev_range: RangeSpec | None = None
    total_range: RangeSpec | None = None
    fuel_budget: FuelBudgetSpec | None = None
    energy_budget: EnergyBudgetSpec | None = None

    @model_validator(mode="after")
    def _at_least_one(self) -> Self:
        if all(getattr(self, name) is None for name in type(self).model_fields):
            raise ValueError("give at least one target")
        return self

    @model_validator(mode="after")
    def _one_acceleration(self) -> Self:
        given = [
            x
            for x in (self.accel_0_100_kph_s, self.accel_0_97_kph_s, self.accel_0_60_mph_s)
            if x is not None
        ]
        if len(given) > 1:
            raise ValueError(
                "give at most one of accel_0_100_kph_s, accel_0_97_kph_s, accel_0_60_mph_s"
            )
        return self

    def acceleration(self) -> core.SpeedTimeTarget | None:
        """The acceleration target, whichever speed it is given at."""
        for value, speed, label in (
            (self.accel_0_100_kph_s, 100.0 * units.KPH_TO_M_PER_S, "0-100 km/h"),
            (self.accel_0_97_kph_s, 97.0 * units.KPH_TO_M_PER_S, "0-97 km/h"),
            (self.accel_0_60_mph_s, 60.0 * units.MPH_TO_M_PER_S, "0-60 mph"),
        ):
            if value is not None:
                return core.SpeedTimeTarget(0.0, speed, value, label)
        return None


class SpecificMassSpec(StrictModel):
    """Component specific masses (defaults: FASTSim, `hevsize.components.masses`).

    The battery pack's mass comes from its cells (cell mass / cell-to-pack fraction) unless
    ``battery_base_kg`` or ``battery_kg_per_kwh`` is given, which selects the FASTSim-style
    pack model instead.
    """

    engine_base_kg: float = Field(default=61.0, ge=0)
    engine_kw_per_kg: float = Field(default=2.13, gt=0)
    machine_base_kg: float = Field(default=21.6, ge=0)
    machine_kg_per_kw: float = Field(default=0.833, gt=0)
    battery_base_kg: float | None = Field(default=None, ge=0, description="[kg]; default 75.")
    battery_kg_per_kwh: float | None = Field(
        default=None, gt=0, description="[kg/kWh]; default 8 (FASTSim)."
    )
    gearbox_kg: float = Field(default=114.0, ge=0)
    component_mass_multiplier: float = Field(default=1.4, ge=1, lt=3)

    def build(self) -> MassModels:
        """The core `MassModels`."""
        return MassModels(
            engine=EngineMassModel(self.engine_base_kg, self.engine_kw_per_kg * units.KW_TO_W),
            machine=MachineMassModel(self.machine_base_kg, self.machine_kg_per_kw / units.KW_TO_W),
            battery=BatteryMassModel(
                75.0 if self.battery_base_kg is None else self.battery_base_kg,
                (8.0 if self.battery_kg_per_kwh is None else self.battery_kg_per_kwh)
                / units.KWH_TO_J,
            ),
            gearbox=GearboxMassModel(self.gearbox_kg),
            component_mass_multiplier=self.component_mass_multiplier,
        )


class DesignSpec(EnergyManagementSpec):
    """Design options with defaults (docs/sizing.md, 'Options'); the energy management
    (``strategy``, ``min_engine_on_s``, ``min_engine_off_s``, ``min_gear_s``) as in a
    vehicle file."""

    electric_power_pct: float | None = Field(default=None, ge=0, le=100)
    rear_machine_pct: float | None = Field(default=None, ge=0, le=100)
    engine_map: str = "si95"
    machine_map: str = "generic"
    machine_max_speed_rpm: float = Field(default=12000.0, gt=1000, lt=40000)
    battery_cell: str | None = None
    nominal_voltage_v: float = Field(
        default=350.0, gt=MIN_NOMINAL_VOLTAGE_V, lt=MAX_NOMINAL_VOLTAGE_V
    )
    soc_window_pct: tuple[float, float] | None = Field(default=None, strict=False)  # a list
    n_gears: int = Field(default=6, ge=1, le=12)
    gear_progression: float = Field(default=1.0, ge=1.0, lt=1.5)
    top_gear_ratio: float = Field(default=0.75, gt=0.3, lt=2)
    fuel_tank_l: float = Field(default=45.0, gt=0, lt=1000)
    max_battery_kwh: float | None = Field(default=None, gt=0)
    payload_kg: float = Field(default=350.0, ge=0, lt=20000)
    shift_time_s: float = Field(default=0.3, ge=0, lt=3)
    min_drive_speed_rpm: float | None = Field(
        default=None,
        ge=0,
        lt=5000,
        description="Lowest loaded engine speed above 2nd gear [rpm]; default: UN GTR 15.",
    )
    margins_pct: dict[str, float] = Field(default_factory=dict)
    specific_masses: SpecificMassSpec = Field(default_factory=SpecificMassSpec)
    fuel: Literal["gasoline_e0", "gasoline_e10", "e85", "diesel_ulsd", "b20"] | None = Field(
        default=None,
        description="Fuel burned; default E10 (US pump gasoline) for a gasoline engine map, "
        "the map's own test fuel for another (a diesel map burns diesel).",
    )

    def fuel_name(self) -> str:
        """The fuel burned: as given, else E10 for a gasoline map, else the map's fuel."""
        if self.fuel is not None:
            return self.fuel
        map_fuel = _map_fuel(self.engine_map)
        return "gasoline_e10" if map_fuel in FUEL_FAMILIES["spark_ignition"] else map_fuel

    @field_validator("engine_map")
    @classmethod
    def _engine_map(cls, value: str) -> str:
        return shipped_map(value, "engine")

    @field_validator("machine_map")
    @classmethod
    def _machine_map(cls, value: str) -> str:
        return value if value == "generic" else shipped_map(value, "motor", also="generic")

    @field_validator("battery_cell")
    @classmethod
    def _battery_cell(cls, value: str | None) -> str | None:
        return None if value is None else shipped_map(value, "battery_cell")

    @model_validator(mode="after")
    def _valid(self) -> Self:
        unknown = sorted(set(self.margins_pct) - set(core.TARGET_SENSES))
        if unknown:  # before the values: a misspelt name's value means nothing
            raise ValueError(
                f"margins_pct: unknown target {', '.join(unknown)}"
                + did_you_mean(unknown[0], core.TARGET_SENSES)
                + "; valid: "
                + ", ".join(core.TARGET_SENSES)
            )
        bad = sorted(name for name, pct in self.margins_pct.items() if not 0.0 <= pct < 100.0)
        if bad:
            raise ValueError(f"margins_pct: {', '.join(bad)} must be >= 0 and < 100")
        if self.soc_window_pct is not None and not (
            0 <= self.soc_window_pct[0] < self.soc_window_pct[1] <= 100
        ):
            raise ValueError("soc_window_pct must be (low, high) with 0 <= low < high <= 100")
        map_fuel = _map_fuel(self.engine_map)
        if self.fuel is not None and not any(
            {map_fuel, self.fuel} <= names for names in FUEL_FAMILIES.values()
        ):
            raise ValueError(
                f"fuel {self.fuel!r} does not suit engine_map {self.engine_map!r} "
                f"(measured on {map_fuel})"
            )
        return self


def _map_fuel(engine_map: str) -> str:
    """The fuel a shipped engine map was measured on."""
    return str(maps.map_info(engine_map, kind="engine").metadata["fuel"])


class TargetsFile(StrictModel):
    """A targets file: architecture, glider, targets and design options."""

    name: str = Field(min_length=1)
    description: str | None = None
    architecture: ArchitectureName
    glider: TargetGliderSpec
    targets: TargetsSpec
    design: DesignSpec = Field(default_factory=DesignSpec)
    aux: AuxSpec = Field(default_factory=AuxSpec)

    @model_validator(mode="after")
    def _road_load_to_top_speed(self) -> Self:
        top_speed_kph = self.targets.top_speed_kph
        if top_speed_kph is not None and top_speed_kph > ROAD_LOAD_CHECK_SPEED_KPH:
            problem = self.glider.road_load_problem(top_speed_kph, "targets.top_speed_kph")
            if problem:
                raise ValueError(f"glider: {problem}")
        return self

    @model_validator(mode="after")
    def _targets_fit_the_architecture(self) -> Self:
        arch, _ = ARCHITECTURES[self.architecture]
        t = self.targets
        if arch is Architecture.bev:
            given = [n for n in ("fuel_budget", "total_range") if getattr(t, n) is not None]
            if given:
                raise ValueError(
                    f"targets.{given[0]}: a BEV burns no fuel; use ev_range and energy_budget"
                )
        if arch is Architecture.conventional:
            given = [n for n in ("ev_range", "ev_top_speed_kph", "grade_peak") if getattr(t, n)]
            if given:
                raise ValueError(
                    f"targets.{given[0]}: a conventional vehicle has no traction battery"
                )
        d = self.design
        parallel = (Architecture.p2, Architecture.p4, Architecture.p2_p4)
        if arch in parallel and d.electric_power_pct == 0:
            # (A machine of no power: the sizing found no component to fit and quoted an
            # internal name, "needs a 'p2_motor' section", as an infeasible verdict.)
            raise ValueError(
                f"design.electric_power_pct: a {self.architecture} hybrid needs electric "
                "power; give a share above 0 (or a conventional architecture)"
            )
        if arch is Architecture.p2_p4 and d.rear_machine_pct in (0, 100):
            raise ValueError(
                "design.rear_machine_pct: a P2 + P4 hybrid has a machine on each axle; give a "
                "share between 0 and 100 (or architecture p2, or p4, for one machine)"
            )
        if t.total_range is not None and t.total_range.soc_window_pct is not None:
            raise ValueError(
                "targets.total_range.soc_window_pct: the usable window belongs to ev_range "
                "or design.soc_window_pct"
            )
        return self

    def to_design_targets(self) -> core.DesignTargets:
        """The core `DesignTargets` (SI)."""
        arch, plug_in = ARCHITECTURES[self.architecture]
        t = self.targets
        kph = units.kph_to_m_per_s
        return core.DesignTargets(
            name=self.name,
            architecture=arch,
            plug_in=plug_in,
            glider=self.glider.to_glider(),
            traction=self.glider.traction(),
            acceleration=t.acceleration(),
            passing=(
                None
                if t.passing_80_120_kph_s is None
                else core.SpeedTimeTarget(
                    kph(80.0), kph(120.0), t.passing_80_120_kph_s, "80-120 km/h"
                )
            ),
            top_speed_m_per_s=None if t.top_speed_kph is None else kph(t.top_speed_kph),
            ev_top_speed_m_per_s=None if t.ev_top_speed_kph is None else kph(t.ev_top_speed_kph),
            grade_sustained=None if t.grade_sustained is None else t.grade_sustained.build(True),
            grade_peak=None if t.grade_peak is None else t.grade_peak.build(False),
            start_grade_frac=(
                None
                if t.start_grade_percent is None
                else t.start_grade_percent * units.PERCENT_TO_FRAC
            ),
            ev_range=None if t.ev_range is None else t.ev_range.build(),
            total_range=None if t.total_range is None else t.total_range.build(),
            fuel_budget=None if t.fuel_budget is None else t.fuel_budget.build(),
            energy_budget=None if t.energy_budget is None else t.energy_budget.build(),
            options=self._options(),
        )

    def _options(self) -> core.DesignOptions:
        d = self.design
        window = d.soc_window_pct
        if self.targets.ev_range is not None and self.targets.ev_range.soc_window_pct:
            window = self.targets.ev_range.soc_window_pct
        pct = units.PERCENT_TO_FRAC
        return core.DesignOptions(
            electric_power_frac=None
            if d.electric_power_pct is None
            else d.electric_power_pct * pct,
            rear_power_frac=None if d.rear_machine_pct is None else d.rear_machine_pct * pct,
            engine_map=d.engine_map,
            machine_map=d.machine_map,
            machine_max_speed_rad_per_s=d.machine_max_speed_rpm * units.RPM_TO_RAD_PER_S,
            battery_cell=d.battery_cell,
            nominal_voltage_v=d.nominal_voltage_v,
            soc_min_frac=None if window is None else window[0] * pct,
            soc_max_frac=None if window is None else window[1] * pct,
            n_gears=d.n_gears,
            gear_progression=d.gear_progression,
            top_gear_ratio=d.top_gear_ratio,
            shift_time_s=d.shift_time_s,
            min_drive_speed_rad_per_s=(
                None
                if d.min_drive_speed_rpm is None
                else d.min_drive_speed_rpm * units.RPM_TO_RAD_PER_S
            ),
            fuel_tank_m3=d.fuel_tank_l * units.L_TO_M3,
            max_battery_energy_j=(
                math.inf if d.max_battery_kwh is None else d.max_battery_kwh * units.KWH_TO_J
            ),
            payload_kg=d.payload_kg,
            margins_frac={k: v * pct for k, v in d.margins_pct.items()},
            mass_models=d.specific_masses.build(),
            battery_mass_from_cell=(
                d.specific_masses.battery_base_kg is None
                and d.specific_masses.battery_kg_per_kwh is None
            ),
            fuel_name=d.fuel_name(),
            aux=self.aux.build(),
            strategy=d.strategy,
            min_engine_on_s=d.min_engine_on_s,
            min_engine_off_s=d.min_engine_off_s,
            min_gear_s=d.min_gear_s,
        )


def load_targets_file(path: str | Path) -> TargetsFile:
    """Read and validate a targets file; problems are `InputError` lines (a vehicle file,
    recognised by its sections, in one line)."""
    return load_file(TargetsFile, path, mistaken=(VehicleFile, IS_A_VEHICLE_FILE))
