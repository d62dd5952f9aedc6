"""Component sizes of a design and the `Vehicle` built from them.

`ComponentSizes` is the handful of numbers the sizing decides (powers, pack requirement,
tank, ratios); `build_design` turns them into components (shipped maps scaled, a generic
machine, a pack of shipped cells), the mass breakdown and the `Vehicle` at its test mass.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from hevsize.components.battery import (
    DEFAULT_CELL_TO_PACK_MASS_FRAC,
    BatteryPack,
    CellModel,
    load_cell,
)
from hevsize.components.engine import EngineMap, load_engine
from hevsize.components.fuels import get_fuel
from hevsize.components.masses import (
    BatteryMassModel,
    MassBreakdown,
    MassModels,
    epa_test_mass_kg,
    mass_breakdown,
)
from hevsize.components.motor import MotorMap, load_motor
from hevsize.components.transmission import Gearbox, Reduction
from hevsize.roadload import Glider
from hevsize.sizing.storage import parallel_strings_for_power
from hevsize.sizing.targets import DesignTargets
from hevsize.vehicle import PLUGIN_CS_HEADROOM_FRAC, Architecture, ElectricAxle, Vehicle

#: Name of the generic machine choice (`MotorMap.from_envelope`).
GENERIC_MACHINE = "generic"


@dataclass(frozen=True)
class ComponentSizes:
    """The sized quantities of one design (SI; 0 / empty where a component is absent).

    Attributes
    ----------
    engine_power_w
        Engine rated power [W].
    p2_power_w, front_power_w, rear_power_w, generator_power_w
        Peak mechanical power of each machine [W].
    battery_usable_energy_j
        Usable (window) energy the pack must hold [J].
    battery_power_w, battery_charge_power_w
        Discharge and charge power the pack must give at the middle of its window [W].
    fuel_tank_m3
        Tank capacity [m³].
    gear_ratios, final_drive_ratio
        Stepped gearbox, first to top [-], and final drive [-].
    front_reduction_ratio, rear_reduction_ratio
        E-axle reductions [-] (0: no e-axle).
    """

    engine_power_w: float = 0.0
    p2_power_w: float = 0.0
    front_power_w: float = 0.0
    rear_power_w: float = 0.0
    generator_power_w: float = 0.0
    battery_usable_energy_j: float = 0.0
    battery_power_w: float = 0.0
    battery_charge_power_w: float = 0.0
    fuel_tank_m3: float = 0.0
    gear_ratios: tuple[float, ...] = ()
    final_drive_ratio: float = 1.0
    front_reduction_ratio: float = 0.0
    rear_reduction_ratio: float = 0.0

    @property
    def machine_powers_w(self) -> tuple[float, ...]:
        """Peak powers of the machines that exist [W]."""
        powers = (self.p2_power_w, self.front_power_w, self.rear_power_w, self.generator_power_w)
        return tuple(p for p in powers if p > 0.0)

    @property
    def electric_power_w(self) -> float:
        """Traction machines' total peak power (P2 + e-axles) [W]."""
        return self.p2_power_w + self.front_power_w + self.rear_power_w

    def scaled_electric(self, factor: float) -> ComponentSizes:
        """Traction machines and the pack's power requirement times `factor`."""
        return dataclasses.replace(
            self,
            p2_power_w=self.p2_power_w * factor,
            front_power_w=self.front_power_w * factor,
            rear_power_w=self.rear_power_w * factor,
            battery_power_w=self.battery_power_w * factor,
            battery_charge_power_w=self.battery_charge_power_w * factor,
        )


@dataclass(frozen=True)
class Design:
    """A built design: the vehicle at its test mass and its mass breakdown."""

    sizes: ComponentSizes
    vehicle: Vehicle
    breakdown: MassBreakdown
    test_mass_kg: float
    gross_mass_kg: float


def battery_cell_id(targets: DesignTargets) -> str:
    """Cell of the pack: the option, else ``li7`` for every architecture.

    The shipped ``lgm50`` data allow 1.5C discharge (its continuous rating), so a pack of
    it is sized by the machines' power rather than by the range, which for a sporty target
    feeds a mass spiral (docs/sizing.md, 'Battery'); choose it with ``battery_cell``.
    """
    chosen = targets.options.battery_cell
    return "li7" if chosen is None else chosen


def soc_window(targets: DesignTargets) -> tuple[float, float]:
    """Usable SOC window: the options, else 0.10-0.95 (plug-in, BEV) or 0.30-0.80."""
    grid = targets.is_plug_in_or_bev
    low = targets.options.soc_min_frac
    high = targets.options.soc_max_frac
    return (
        (0.10 if grid else 0.30) if low is None else low,
        (0.95 if grid else 0.80) if high is None else high,
    )


def range_window_frac(targets: DesignTargets) -> float:
    """Share of the usable SOC window an electric range draws [-].

    The range ends where the evaluator's EV-range run ends (`hevsize.sizing.cycles`):
    at the bottom of a BEV's window (all of it), at a plug-in's charge-sustaining SOC
    (`hevsize.vehicle.PLUGIN_CS_HEADROOM_FRAC` of the window above its bottom,
    `Vehicle.cs_soc_frac`: 0.9 of it), at the middle of a charge-sustaining hybrid's
    (half). The pack is sized on the whole window, so a range's energy need is divided
    by this share (a review found the plug-in packs 10 % short of the range they were
    sized for: 46.5 km verified where 51.0 km were predicted).
    """
    if targets.architecture is Architecture.bev:
        return 1.0
    return 1.0 - PLUGIN_CS_HEADROOM_FRAC if targets.plug_in else 0.5


def design_pack(targets: DesignTargets, sizes: ComponentSizes) -> BatteryPack | None:
    """Smallest pack of the chosen cell that holds the usable energy and gives the
    discharge and charge powers at the middle of the window (``n_p`` = the largest of the
    three string counts)."""
    if not _has_battery(targets):
        return None
    cell: CellModel = load_cell(battery_cell_id(targets))
    low, high = soc_window(targets)
    n_series = _series_cells(targets, cell)
    one = BatteryPack(cell, n_series, 1, low, high)
    mid = 0.5 * (low + high)
    strings = (
        max(1, -int(-sizes.battery_usable_energy_j // one.usable_energy_j)),
        parallel_strings_for_power(cell, n_series, sizes.battery_power_w, mid),
        parallel_strings_for_power(
            cell, n_series, sizes.battery_charge_power_w, mid, charging=True
        ),
    )
    return BatteryPack(cell, n_series, max(strings), low, high)


def pack_energy_estimate_j(targets: DesignTargets, sizes: ComponentSizes) -> float:
    """Nominal energy of `design_pack` with a fractional string count [J].

    The mass closure uses it so that its map is continuous (integer strings would make
    the fixed-point iteration hop between two neighbours).
    """
    if not _has_battery(targets):
        return 0.0
    cell: CellModel = load_cell(battery_cell_id(targets))
    low, high = soc_window(targets)
    n_series = _series_cells(targets, cell)
    one = BatteryPack(cell, n_series, 1, low, high)
    mid = 0.5 * (low + high)
    discharge = abs(float(one.max_discharge_power_w(mid)))
    charge = abs(float(one.max_charge_power_w(mid)))
    strings = max(
        1.0,
        sizes.battery_usable_energy_j / one.usable_energy_j,
        sizes.battery_power_w / discharge if discharge > 0 else math.inf,
        sizes.battery_charge_power_w / charge if charge > 0 else math.inf,
    )
    return strings * one.energy_j


def string_usable_energy_j(targets: DesignTargets) -> float:
    """Usable energy of one string of the chosen cell [J]."""
    cell = load_cell(battery_cell_id(targets))
    low, high = soc_window(targets)
    return BatteryPack(cell, _series_cells(targets, cell), 1, low, high).usable_energy_j


def _series_cells(targets: DesignTargets, cell: CellModel) -> int:
    """Cells in series for the nominal voltage (rounded up)."""
    return max(1, math.ceil(targets.options.nominal_voltage_v / cell.nominal_voltage_v - 1e-9))


def _has_battery(targets: DesignTargets) -> bool:
    return targets.architecture is not Architecture.conventional


def _machine(targets: DesignTargets, power_w: float, max_speed_rad_per_s: float) -> MotorMap:
    """The machine of `power_w`, carrying the machine mass model's mass (as the closure)."""
    options = targets.options
    if options.machine_map == GENERIC_MACHINE:
        machine = MotorMap.from_envelope(
            power_w,
            options.machine_base_to_max_frac * max_speed_rad_per_s,
            max_speed_rad_per_s,
            name=f"generic {power_w / 1e3:.4g} kW",
        )
    else:
        machine = load_motor(options.machine_map).scaled(
            power_w, max_speed_rad_per_s=max_speed_rad_per_s
        )
    return dataclasses.replace(machine, mass_kg=float(options.mass_models.machine.mass_kg(power_w)))


def build_engine(targets: DesignTargets, power_w: float) -> EngineMap:
    """The engine map scaled to `power_w` (torque scaled at unchanged speeds), with the
    mass of the engine mass model, so that the vehicle carries the mass the closure used."""
    mass = float(targets.options.mass_models.engine.mass_kg(power_w))
    return load_engine(targets.options.engine_map).scaled(power_w, mass_kg=mass)


def _axle(targets: DesignTargets, power_w: float, ratio: float) -> ElectricAxle | None:
    if power_w <= 0.0:
        return None
    options = targets.options
    return ElectricAxle(
        _machine(targets, power_w, options.machine_max_speed_rad_per_s),
        Reduction(ratio=ratio, efficiency_frac=options.reduction_efficiency_frac),
    )


def mass_models(targets: DesignTargets) -> MassModels:
    """The specific-mass models of the design: the options', with the pack mass taken from
    the chosen cell when `DesignOptions.battery_mass_from_cell` (the default)."""
    models = targets.options.mass_models
    if not (targets.options.battery_mass_from_cell and _has_battery(targets)):
        return models
    cell = load_cell(battery_cell_id(targets))
    from_cell = BatteryMassModel.from_cell(
        cell.energy_j / cell.mass_kg, DEFAULT_CELL_TO_PACK_MASS_FRAC
    )
    return dataclasses.replace(models, battery=from_cell)


def masses(targets: DesignTargets, sizes: ComponentSizes, battery_energy_j: float) -> MassBreakdown:
    """Curb-mass breakdown of the design (`hevsize.components.masses.mass_breakdown`)."""
    return mass_breakdown(
        targets.glider.mass_kg,
        engine_power_w=sizes.engine_power_w,
        machine_powers_w=sizes.machine_powers_w,
        battery_energy_j=battery_energy_j,
        fuel_tank_capacity_m3=sizes.fuel_tank_m3,
        fuel_density_kg_per_m3=get_fuel(targets.options.fuel_name).density_kg_per_m3,
        gearbox_kg=None if targets.architecture.engine_drives_wheels else 0.0,
        models=mass_models(targets),
    )


def glider_at(targets: DesignTargets, test_mass_kg: float) -> Glider:
    """The glider at a test mass, gross mass = test mass + payload."""
    glider = dataclasses.replace(
        targets.glider,
        mass_kg=test_mass_kg,
        gross_mass_kg=test_mass_kg + targets.options.payload_kg,
    )
    return glider


def build_design(targets: DesignTargets, sizes: ComponentSizes, name: str = "") -> Design:
    """Components, mass breakdown (+ EPA test load) and the `Vehicle` of `sizes`.

    Raises ``ValueError`` (or `InputError`) when a component cannot be built.
    """
    arch, options = targets.architecture, targets.options
    pack = design_pack(targets, sizes)
    breakdown = masses(targets, sizes, 0.0 if pack is None else pack.energy_j)
    test_mass = float(epa_test_mass_kg(breakdown.curb_kg))
    engine = build_engine(targets, sizes.engine_power_w) if sizes.engine_power_w > 0 else None
    engine_speed = engine.max_speed_rad_per_s if engine is not None else 0.0
    gearbox = None
    if arch.engine_drives_wheels:
        gearbox = Gearbox(
            gear_ratios=sizes.gear_ratios,
            final_drive_ratio=sizes.final_drive_ratio,
            efficiency_frac=options.gearbox_efficiency_frac,
            shift_time_s=options.shift_time_s,
            mass_kg=breakdown.gearbox_kg,
            min_drive_speed_rad_per_s=options.min_drive_speed_rad_per_s,
        )
    vehicle = Vehicle(
        name=name or targets.name,
        architecture=arch,
        glider=glider_at(targets, test_mass),
        engine=engine,
        gearbox=gearbox,
        p2_motor=_machine(targets, sizes.p2_power_w, engine_speed) if sizes.p2_power_w else None,
        front_axle=_axle(targets, sizes.front_power_w, sizes.front_reduction_ratio),
        rear_axle=_axle(targets, sizes.rear_power_w, sizes.rear_reduction_ratio),
        generator=(
            _machine(targets, sizes.generator_power_w, engine_speed)
            if sizes.generator_power_w
            else None
        ),
        battery=pack,
        aux=options.aux,
        traction=targets.traction,
        plug_in=targets.plug_in,
        fuel_name=options.fuel_name,
    )
    return Design(sizes, vehicle, breakdown, test_mass, test_mass + options.payload_kg)
