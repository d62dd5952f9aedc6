"""Design rules of the analytic sizing: what the targets and options imply before any
formula runs (driven axles, power shares, machine shape, design values with margins, the
ratio-design top speed), and the records the sizing reports (`Infeasibility`,
`ConsumptionFigures`). See docs/sizing.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from hevsize.components.motor import DEFAULT_CONTINUOUS_TO_PEAK_FRAC, load_motor
from hevsize.sizing.components import GENERIC_MACHINE
from hevsize.sizing.targets import DesignTargets
from hevsize.vehicle import Architecture

#: Top speed / speed at which the engine reaches its rated speed in top gear (and an
#: e-axle machine its maximum speed) [-]: 5 % headroom so that power, not the rev limit,
#: sets the design's top speed.
REV_HEADROOM_FRAC: float = 1.05


@dataclass(frozen=True)
class Infeasibility:
    """A target no design can meet, and why.

    Attributes
    ----------
    constraint
        ``"traction"``, ``"mass_spiral"``, ``"mass_not_converged"``,
        ``"machine_speed_limit"``, ``"battery_cannot_fit"`` or ``"component_infeasible"``.
    target
        Target name, or "" for the design as a whole.
    message
        One line for a report.
    limit, unit
        The best achievable figure (minimum time, largest grade...) in SI, or nan.
    """

    constraint: str
    target: str
    message: str
    limit: float = math.nan
    unit: str = ""


@dataclass(frozen=True)
class ConsumptionFigures:
    """Cycle figures from the evaluator at a reference test mass (nan: not needed).

    ``ev_energy_j_per_m``: DC battery energy per distance in EV / charge-depleting
    operation on the EV-range cycle; ``cs_fuel_m3_per_m``: charge-sustaining fuel volume
    per distance on the total-range cycle. `scale` carries them to another mass through
    the cycle's positive wheel energy (`wheel_energy_j_per_m`).
    """

    reference_mass_kg: float
    ev_energy_j_per_m: float = math.nan
    cs_fuel_m3_per_m: float = math.nan
    ev_wheel_j_per_m: float = math.nan
    cs_wheel_j_per_m: float = math.nan


#: How a message names the tyres of the driven axles.
DRIVEN_TYRES = {"front": "front tyres", "rear": "rear tyres", "both": "tyres of both axles"}


def driven_axles(targets: DesignTargets) -> str:
    """Driven axles for the traction limit: ``"front"``, ``"rear"`` or ``"both"``."""
    arch = targets.architecture
    if arch in (Architecture.conventional, Architecture.p2):
        return "front"
    if arch in (Architecture.p4, Architecture.p2_p4):
        return "both"
    rear = rear_power_frac(targets)
    return "rear" if rear >= 1.0 else ("front" if rear <= 0.0 else "both")


def rear_power_frac(targets: DesignTargets) -> float:
    """Share of the e-axle power on the rear axle (option or architecture default)."""
    chosen = targets.options.rear_power_frac
    if chosen is not None:
        return chosen
    return 0.6 if targets.architecture is Architecture.p2_p4 else 1.0


def machine_base_to_max_frac(targets: DesignTargets) -> float:
    """Base / maximum speed of the chosen machine [-]."""
    name = targets.options.machine_map
    if name == GENERIC_MACHINE:
        return targets.options.machine_base_to_max_frac
    motor = load_motor(name)
    return motor.base_speed_rad_per_s / motor.max_speed_rad_per_s


def continuous_to_peak_frac(targets: DesignTargets) -> float:
    """Continuous / peak torque of the chosen machine at its base speed [-]."""
    name = targets.options.machine_map
    if name == GENERIC_MACHINE:
        return DEFAULT_CONTINUOUS_TO_PEAK_FRAC
    motor = load_motor(name)
    speed = motor.base_speed_rad_per_s
    return float(motor.continuous_torque_n_m(speed) / motor.max_torque_n_m(speed))


def design_value(targets: DesignTargets, name: str, value: float) -> float:
    """A target tightened by its required margin (times shorter, the rest larger)."""
    margin = targets.options.margin_frac(name)
    sense = "max" if name in ("acceleration", "passing", "fuel_budget", "energy_budget") else "min"
    return value * (1.0 - margin) if sense == "max" else value * (1.0 + margin)


def ratio_top_speed_m_per_s(targets: DesignTargets) -> float:
    """Speed at which the ratios put the rated engine / maximum machine speed [m/s]."""
    top = targets.top_speed_m_per_s
    speed = (
        design_value(targets, "top_speed", top)
        if top is not None
        else targets.options.design_top_speed_m_per_s
    )
    if targets.ev_top_speed_m_per_s is not None and not targets.architecture.has_engine:
        speed = max(speed, design_value(targets, "ev_top_speed", targets.ev_top_speed_m_per_s))
    return speed * REV_HEADROOM_FRAC
