"""Performance targets and design options of a sizing run (core dataclasses, SI).

`hevsize.spec.targets` turns a targets YAML file into a `DesignTargets`; Python users build
one directly. Every target is optional; the sizing uses those that are given.

Masses: ``glider.mass_kg`` of the `DesignTargets` glider is the **glider without
powertrain** (FASTSim ``glider_kg`` sense). The mass closure adds the sized hardware (times
the component mass multiplier), the fuel and the EPA test load (300 lb) to get the test
mass; the gross mass is the test mass plus `DesignOptions.payload_kg` (docs/sizing.md,
"Masses").
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

from hevsize import units
from hevsize.components.masses import AuxiliaryLoads, MassModels
from hevsize.roadload import Glider
from hevsize.vehicle import Architecture, Traction

#: Names of the targets, in report order, with the sense of each: ``"max"`` (the
#: verified value must not exceed the target: times, consumption) or ``"min"``.
TARGET_SENSES: Mapping[str, str] = MappingProxyType(
    {
        "acceleration": "max",
        "passing": "max",
        "top_speed": "min",
        "ev_top_speed": "min",
        "grade_sustained": "min",
        "grade_peak": "min",
        "start_grade": "min",
        "ev_range": "min",
        "total_range": "min",
        "fuel_budget": "max",
        "energy_budget": "max",
    }
)
#: The `DesignTargets` field that holds each target.
TARGET_FIELDS: Mapping[str, str] = MappingProxyType(
    {
        "acceleration": "acceleration",
        "passing": "passing",
        "top_speed": "top_speed_m_per_s",
        "ev_top_speed": "ev_top_speed_m_per_s",
        "grade_sustained": "grade_sustained",
        "grade_peak": "grade_peak",
        "start_grade": "start_grade_frac",
        "ev_range": "ev_range",
        "total_range": "total_range",
        "fuel_budget": "fuel_budget",
        "energy_budget": "energy_budget",
    }
)
#: Default required margin per target [-]: the sized design must beat each target by this
#: share (the budgets are verified, not sized, so they carry none).
DEFAULT_MARGIN_FRAC: float = 0.02
_ZERO_MARGIN = frozenset({"fuel_budget", "energy_budget"})
#: Cycle name that means the 55 % UDDS / 45 % HWFET combination.
COMBINED_CYCLE = "combined"


@dataclass(frozen=True)
class SpeedTimeTarget:
    """An acceleration (from rest) or passing target: v1 → v2 in at most `time_s`."""

    initial_speed_m_per_s: float
    final_speed_m_per_s: float
    time_s: float
    label: str


@dataclass(frozen=True)
class GradeTarget:
    """Hold `grade_frac` at `speed_m_per_s` for `duration_s` (``inf``: indefinitely).

    ``loaded`` selects the gross mass (else the test mass); ``engine_only`` means the
    engine alone (charge-sustaining) must hold it, where the architecture has an engine
    driving the wheels or a generator.
    """

    grade_frac: float
    speed_m_per_s: float
    duration_s: float = math.inf
    loaded: bool = True
    engine_only: bool = True


@dataclass(frozen=True)
class RangeTarget:
    """A range [m] on a named (shipped) drive cycle, driven repeatedly."""

    range_m: float
    cycle: str


@dataclass(frozen=True)
class BudgetTarget:
    """A consumption budget on a named cycle (or ``"combined"``: 55 % UDDS / 45 % HWFET).

    Attributes
    ----------
    cycle
        Shipped cycle name or `COMBINED_CYCLE`.
    limit
        Fuel [m³/m] for a fuel budget; total energy (fuel LHV + battery DC) [J/m] for an
        energy budget.
    """

    cycle: str
    limit: float


@dataclass(frozen=True)
class DesignOptions:
    """Design choices of a sizing run, each with a documented default (docs/sizing.md).

    Attributes
    ----------
    electric_power_frac
        Share of the peak power that is electric in an engine-driven hybrid [-]; None:
        architecture default (`default_electric_power_frac`).
    rear_power_frac
        Share of the electric (P2+P4) or traction (BEV, series) power on the rear e-axle
        [-]; None: 0.6 for P2+P4, 1.0 (rear drive only) for BEV and series.
    engine_map, machine_map
        Shipped engine map scaled to the rated power; shipped machine map, or
        ``"generic"`` for `MotorMap.from_envelope` (the default).
    machine_max_speed_rad_per_s
        Maximum speed of the e-axle machines [rad/s] (12 000 rpm).
    machine_base_to_max_frac
        Base/maximum speed of a generic machine [-] (1/3, a PM traction machine).
    battery_cell
        Shipped cell id; None: ``li7`` (see `hevsize.sizing.components.battery_cell_id`).
    nominal_voltage_v
        Pack nominal voltage [V].
    soc_min_frac, soc_max_frac
        Usable SOC window; None: 0.10-0.95 (plug-in, BEV) or 0.30-0.80 (hybrid).
    regen_power_frac
        Share of the machines' peak generating power the pack must accept [-].
    n_gears, gear_progression
        Gears of the stepped gearbox; 1.0 geometric, > 1 progressive series.
    top_gear_ratio
        Ratio of the top gear [-] (the final drive carries the rest of the overall ratio).
    min_ratio_spread, max_ratio_spread
        Bounds of first/top overall ratio [-].
    gearbox_efficiency_frac, reduction_efficiency_frac
        Mesh efficiencies of the gearbox path and of an e-axle reduction [-].
    shift_time_s
        Torque interruption per upshift [s].
    min_drive_speed_rad_per_s
        Lowest loaded engine speed above second gear [rad/s]
        (`hevsize.components.transmission.Gearbox.min_drive_speed_rad_per_s`; None: UN
        GTR No. 15's default for the engine).
    design_top_speed_m_per_s
        Top speed used for the ratios when no top-speed target is given [m/s].
    fuel_tank_m3
        Tank capacity when no total-range target sizes it [m³].
    max_battery_energy_j
        Largest pack that fits the vehicle [J] (``inf``: no limit).
    payload_kg
        Gross mass − test mass [kg].
    margins_frac
        Required margin per target name (`TARGET_SENSES`) [-]; missing names take
        `DEFAULT_MARGIN_FRAC` (0 for the budgets).
    mass_models
        Specific-mass models of `hevsize.components.masses`.
    battery_mass_from_cell
        Take the pack mass from the chosen cell (cells x cell mass / the cell-to-pack
        mass fraction, as `BatteryPack.mass_kg`) instead of ``mass_models.battery``; the
        default, so that the mass closure, the vehicle and the report agree on one pack
        mass.
    fuel_name
        Fuel of the engine.
    aux
        Auxiliary loads.
    strategy
        Energy management of the cycle evaluations (``"ecms"`` or ``"rule_based"``).
    min_engine_on_s, min_engine_off_s
        Minimum engine on- and off-times of that strategy [s] (None: its own).
        ECMS's are 0 and 0, the rule-based strategy's 5 and 3 (`hevsize.evaluator.dwell`).
    min_gear_s
        Minimum time in gear after a shift [s], ECMS only (None: 0, none).
    refine_max_passes
        Passes of the refinement over the component sizes.
    """

    electric_power_frac: float | None = None
    rear_power_frac: float | None = None
    engine_map: str = "si95"
    machine_map: str = "generic"
    machine_max_speed_rad_per_s: float = 12000.0 * units.RPM_TO_RAD_PER_S
    machine_base_to_max_frac: float = 1.0 / 3.0
    battery_cell: str | None = None
    nominal_voltage_v: float = 350.0
    soc_min_frac: float | None = None
    soc_max_frac: float | None = None
    regen_power_frac: float = 0.25
    n_gears: int = 6
    gear_progression: float = 1.0
    top_gear_ratio: float = 0.75
    min_ratio_spread: float = 4.0
    max_ratio_spread: float = 8.0
    gearbox_efficiency_frac: float = 0.97
    reduction_efficiency_frac: float = 0.97
    shift_time_s: float = 0.3
    min_drive_speed_rad_per_s: float | None = None
    design_top_speed_m_per_s: float = 180.0 * units.KPH_TO_M_PER_S
    fuel_tank_m3: float = 45.0 * units.L_TO_M3
    max_battery_energy_j: float = math.inf
    payload_kg: float = 350.0
    margins_frac: Mapping[str, float] = field(default_factory=dict)
    mass_models: MassModels = field(default_factory=MassModels)
    battery_mass_from_cell: bool = True
    fuel_name: str = "gasoline_e10"
    aux: AuxiliaryLoads = field(default_factory=AuxiliaryLoads)
    strategy: str = "ecms"
    min_engine_on_s: float | None = None
    min_engine_off_s: float | None = None
    min_gear_s: float | None = None
    refine_max_passes: int = 3

    def margin_frac(self, target: str) -> float:
        """Required margin of a target [-]."""
        default = 0.0 if target in _ZERO_MARGIN else DEFAULT_MARGIN_FRAC
        return float(self.margins_frac.get(target, default))


#: Default electric share of the peak power per engine-driven hybrid (plug-in, hybrid)
#: [-]: mild-to-full hybrids carry 15-30 % electric, plug-ins 30-45 % (ranges of the
#: hybridisation factor in Guzzella & Sciarretta, Vehicle Propulsion Systems, sec. 5.1).
_ELECTRIC_FRAC: Mapping[tuple[Architecture, bool], float] = MappingProxyType(
    {
        (Architecture.p2, False): 0.20,
        (Architecture.p2, True): 0.35,
        (Architecture.p4, False): 0.25,
        (Architecture.p4, True): 0.35,
        (Architecture.p2_p4, False): 0.30,
        (Architecture.p2_p4, True): 0.40,
    }
)


def default_electric_power_frac(architecture: Architecture, plug_in: bool) -> float:
    """Architecture default of `DesignOptions.electric_power_frac` [-] (1 without engine
    on the wheels, 0 for a conventional car)."""
    if architecture is Architecture.conventional:
        return 0.0
    return _ELECTRIC_FRAC.get((architecture, plug_in), 1.0)


@dataclass(frozen=True)
class DesignTargets:
    """Everything a sizing run needs: architecture, glider, traction, targets, options.

    ``glider.mass_kg`` is the glider without powertrain (module docstring); its
    ``gross_mass_kg`` is ignored (gross = test + payload).
    """

    name: str
    architecture: Architecture
    glider: Glider
    plug_in: bool = False
    traction: Traction = field(default_factory=Traction)
    acceleration: SpeedTimeTarget | None = None
    passing: SpeedTimeTarget | None = None
    top_speed_m_per_s: float | None = None
    ev_top_speed_m_per_s: float | None = None
    grade_sustained: GradeTarget | None = None
    grade_peak: GradeTarget | None = None
    start_grade_frac: float | None = None
    ev_range: RangeTarget | None = None
    total_range: RangeTarget | None = None
    fuel_budget: BudgetTarget | None = None
    energy_budget: BudgetTarget | None = None
    options: DesignOptions = field(default_factory=DesignOptions)

    def given(self) -> tuple[str, ...]:
        """Names of the targets that are set, in `TARGET_SENSES` order."""
        return tuple(
            name for name in TARGET_SENSES if getattr(self, TARGET_FIELDS[name]) is not None
        )

    @property
    def is_plug_in_or_bev(self) -> bool:
        """Whether the pack is charged from the grid."""
        return self.plug_in or self.architecture is Architecture.bev
