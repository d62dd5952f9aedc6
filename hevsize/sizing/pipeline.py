"""`size`: performance targets → verified (and refined) design, as a list of steps.

1. analytic sizing inside the mass closure (`analytic.size_at_mass`, `mass.close_mass`),
   with the EV consumption and CS fuel figures of the evaluator updated on the built
   vehicle until they settle (`cycles`);
2. build the design (`components.build_design`) and verify every target (`verify`);
3. optionally refine the component sizes (`refine`);
4. a verdict: ``met``, ``unmet`` or ``infeasible`` with the binding constraint.

No equations here. Infeasible targets give a verdict, never an exception (bad input —
an unknown map or cycle name — still raises `InputError`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from types import MappingProxyType
from typing import Any

from hevsize.components.masses import EPA_LOADED_VEHICLE_ALLOWANCE_KG
from hevsize.errors import InputError
from hevsize.sizing import cycles as cy
from hevsize.sizing.analytic import size_at_mass
from hevsize.sizing.components import (
    ComponentSizes,
    Design,
    build_design,
    glider_at,
    masses,
    pack_energy_estimate_j,
)
from hevsize.sizing.mass import MassClosure, MassVerdict, close_mass
from hevsize.sizing.refine import RefinementStep, refine
from hevsize.sizing.report import ComponentRow, component_rows, mass_table
from hevsize.sizing.rules import ConsumptionFigures, Infeasibility
from hevsize.sizing.targets import TARGET_FIELDS, DesignTargets
from hevsize.sizing.trace import NullTrace, Trace, TraceEntry
from hevsize.sizing.verify import TargetCheck, verify
from hevsize.units import KWH_TO_J
from hevsize.vehicle import Vehicle

#: Relative change of the cycle figures below which the outer loop stops [-].
FIGURES_RTOL: float = 0.005
_MAX_FIGURE_ROUNDS: int = 5
#: Order in which infeasibilities are reported as *the* binding constraint.
#: Which infeasibility a verdict names first: the tyres' traction limit binds whatever the
#: powertrain (no component can fix it), then the mass spiral, then single components.
_BINDING_ORDER = (
    "traction",
    "mass_spiral",
    "mass_not_converged",
    "component_infeasible",
    "battery_cannot_fit",
    "machine_speed_limit",
)


@dataclass(frozen=True)
class SizingResult:
    """Outcome of `size` (plain floats, SI; see docs/sizing.md for the tables).

    Attributes
    ----------
    name, architecture, plug_in
        The design.
    verdict
        ``"met"`` (every target with its margin), ``"unmet"`` (sized and verified, a target
        missed after refinement) or ``"infeasible"``.
    binding_constraint
        ``"traction"``, ``"mass_spiral"``, ``"mass_not_converged"``,
        ``"machine_speed_limit"``, ``"battery_cannot_fit"``, ``"component_infeasible"``, or
        "" when feasible.
    message
        One line summarising the verdict.
    vehicle
        The sized (refined) vehicle; None when no design exists (mass spiral).
    sizes, analytic_sizes
        Final and analytic `ComponentSizes`.
    components
        Component-spec table rows.
    trace
        The sizing trace, verified figures filled in (on the analytic design).
    checks
        Target checks on the final design.
    analytic_checks
        Target checks on the analytic design (before refinement).
    mass_kg
        Mass breakdown of the final design [kg] (glider, components, curb, test, gross).
    mass_closure
        The closure of the analytic sizing.
    infeasibilities
        Every infeasible target with its constraint and message.
    refinement
        One row per refined lever.
    """

    name: str
    architecture: str
    plug_in: bool
    verdict: str
    binding_constraint: str
    message: str
    vehicle: Vehicle | None
    sizes: ComponentSizes | None
    analytic_sizes: ComponentSizes | None
    components: tuple[ComponentRow, ...]
    trace: tuple[TraceEntry, ...]
    checks: tuple[TargetCheck, ...]
    analytic_checks: tuple[TargetCheck, ...]
    mass_kg: Mapping[str, float]
    mass_closure: MassClosure | None
    infeasibilities: tuple[Infeasibility, ...] = ()
    refinement: tuple[RefinementStep, ...] = field(default_factory=tuple)

    @property
    def met(self) -> bool:
        """Whether every target holds with its margin."""
        return self.verdict == "met"


def _initial_figures(targets: DesignTargets) -> ConsumptionFigures:
    """Rough cycle figures to start the outer loop (replaced by evaluator runs)."""
    mass = targets.glider.mass_kg + EPA_LOADED_VEHICLE_ALLOWANCE_KG + 400.0
    glider = glider_at(targets, mass)
    ev = cs = math.nan
    ev_wheel = cs_wheel = math.nan
    if targets.ev_range is not None:
        ev_wheel = cy.positive_wheel_energy_j_per_m(targets.ev_range.cycle, glider)
        ev = ev_wheel / 0.8
    if targets.total_range is not None and targets.architecture.has_engine:
        cs_wheel = cy.positive_wheel_energy_j_per_m(targets.total_range.cycle, glider)
        cs = cs_wheel / (0.25 * 43e6 * 745.0)
    return ConsumptionFigures(mass, ev, cs, ev_wheel, cs_wheel)


def _measured_figures(targets: DesignTargets, design: Design) -> ConsumptionFigures:
    vehicle, strategy = design.vehicle, cy.energy_management(targets.options)
    ev = cs = ev_wheel = cs_wheel = math.nan
    if targets.ev_range is not None and vehicle.battery is not None:
        ev = cy.ev_energy_j_per_m(vehicle, targets.ev_range.cycle, strategy)
        ev_wheel = cy.positive_wheel_energy_j_per_m(targets.ev_range.cycle, vehicle.glider)
    if targets.total_range is not None and vehicle.engine is not None:
        cs = cy.cs_fuel_m3_per_m(vehicle, targets.total_range.cycle, strategy)
        cs_wheel = cy.positive_wheel_energy_j_per_m(targets.total_range.cycle, vehicle.glider)
    return ConsumptionFigures(design.test_mass_kg, ev, cs, ev_wheel, cs_wheel)


def _settled(old: ConsumptionFigures, new: ConsumptionFigures) -> bool:
    pairs = (
        (old.ev_energy_j_per_m, new.ev_energy_j_per_m),
        (old.cs_fuel_m3_per_m, new.cs_fuel_m3_per_m),
    )
    return all(
        math.isnan(b) or (math.isfinite(a) and abs(b - a) <= FIGURES_RTOL * abs(b))
        for a, b in pairs
    )


def _closure(targets: DesignTargets, figures: ConsumptionFigures) -> MassClosure:
    def component_mass_kg(test_mass_kg: float) -> float:
        sizes, _ = size_at_mass(targets, test_mass_kg, figures, NullTrace())
        energy = pack_energy_estimate_j(targets, sizes)
        return masses(targets, sizes, energy).curb_kg - targets.glider.mass_kg

    return close_mass(targets.glider.mass_kg + EPA_LOADED_VEHICLE_ALLOWANCE_KG, component_mass_kg)


def spiral_drivers(targets: DesignTargets) -> tuple[str, ...]:
    """The targets without any one of which the mass closes (with the first-round
    consumption figures): the ones a mass spiral comes from. (A spiral named no target:
    "mass spiral: 15941 kg" for a 3000 km EV range, a review found.)"""
    figures = _initial_figures(targets)
    drivers = []
    for name in targets.given():
        unset: dict[str, Any] = {TARGET_FIELDS[name]: None}
        others = replace(targets, **unset)
        try:
            closed = _closure(others, figures).converged
        except (ValueError, ArithmeticError):
            continue
        if closed:
            drivers.append(name)
    return tuple(drivers)


@dataclass
class _Analytic:
    closure: MassClosure
    sizes: ComponentSizes | None = None
    design: Design | None = None
    trace: tuple[TraceEntry, ...] = ()
    infeasible: tuple[Infeasibility, ...] = ()


def _analytic(targets: DesignTargets) -> _Analytic:
    """Steps 1-2: closure and evaluator figures until both settle."""
    figures = _initial_figures(targets)
    state = _Analytic(closure=_closure(targets, figures))
    for _ in range(_MAX_FIGURE_ROUNDS):
        state = _Analytic(closure=_closure(targets, figures))
        if not state.closure.converged:
            return state
        trace = Trace()
        sizes, infeasible = size_at_mass(targets, state.closure.mass_kg, figures, trace)
        state.sizes, state.trace, state.infeasible = sizes, tuple(trace.entries), tuple(infeasible)
        state.design = build_design(targets, sizes)
        if targets.ev_range is None and targets.total_range is None:
            break
        measured = _measured_figures(targets, state.design)
        if _settled(figures, measured):
            break
        figures = measured
    return state


def _traction_at_glider_mass(targets: DesignTargets) -> list[Infeasibility]:
    """Traction infeasibilities at the bare glider mass, for a design whose mass spirals.

    The traction limit of a target hardly depends on the mass (the tyres' normal force
    grows with it), so a target the tyres cannot carry stays the binding constraint even
    when the closure never reaches a mass to check it at.
    """
    try:
        _, infeasible = size_at_mass(
            targets, targets.glider.mass_kg, _initial_figures(targets), Trace()
        )
    except (ValueError, ArithmeticError):
        return []
    return [i for i in infeasible if i.constraint == "traction"]


def _fit_problems(targets: DesignTargets, design: Design) -> list[Infeasibility]:
    pack = design.vehicle.battery
    limit = targets.options.max_battery_energy_j
    if pack is None or pack.energy_j <= limit:
        return []
    return [
        Infeasibility(
            "battery_cannot_fit",
            "ev_range" if targets.ev_range else "",
            f"the pack needs {pack.energy_j / KWH_TO_J:.1f} kWh; "
            f"at most {limit / KWH_TO_J:.1f} kWh fits",
            limit,
            "J",
        )
    ]


def _verified_trace(
    trace: tuple[TraceEntry, ...], checks: tuple[TargetCheck, ...]
) -> tuple[TraceEntry, ...]:
    by_target = {c.target: c.verified_value for c in checks}
    return tuple(
        e.with_verified(by_target[e.target])
        if e.target in by_target and math.isfinite(e.predicted)
        else e
        for e in trace
    )


def size(targets: DesignTargets, *, refine: bool = True) -> SizingResult:
    """Size, verify and (optionally) refine a powertrain for `targets`.

    Parameters
    ----------
    targets
        Architecture, glider (without powertrain), traction, targets and options.
    refine
        Adjust the component sizes until each verified target holds with its margin.

    Returns
    -------
    SizingResult
        Verdict, binding constraint, vehicle, component table, trace, checks, masses.
    """
    try:
        state = _analytic(targets)
    except InputError:
        raise
    except (ValueError, ArithmeticError) as error:
        return _no_design(
            targets,
            None,
            (),
            [
                Infeasibility(
                    "component_infeasible", "", f"no component fits these targets: {error}"
                )
            ],
        )
    if state.design is None or state.sizes is None:
        closure = state.closure
        constraint = {
            MassVerdict.mass_spiral: "mass_spiral",
            MassVerdict.not_converged: "mass_not_converged",
        }.get(closure.verdict, "component_infeasible")
        drivers = spiral_drivers(targets) if constraint == "mass_spiral" else ()
        message = closure.message
        if drivers:
            message += f"; it closes without {' or '.join(drivers)}"
        spiral = Infeasibility(constraint, ", ".join(drivers), message, closure.mass_kg, "kg")
        return _no_design(
            targets, closure, state.trace, [*_traction_at_glider_mass(targets), spiral]
        )
    design = state.design
    infeasible = [*state.infeasible, *_fit_problems(targets, design)]
    analytic_checks = verify(design, targets)
    steps: tuple[RefinementStep, ...] = ()
    checks = analytic_checks
    if refine and not infeasible:
        # Ranges that outlast 1.15 x their target are estimated while refining (they meet
        # it whatever the estimate's few per cent); the checks reported are simulated.
        with cy.estimated_ranges():
            design, steps = _refined(targets, design)
        checks = verify(design, targets)
    return _result(targets, state, design, checks, analytic_checks, infeasible, steps)


def _refined(targets: DesignTargets, design: Design) -> tuple[Design, tuple[RefinementStep, ...]]:
    try:
        return refine(targets, design)
    except InputError:
        raise
    except (ValueError, ArithmeticError):
        return design, ()


def _result(
    targets: DesignTargets,
    state: _Analytic,
    design: Design,
    checks: tuple[TargetCheck, ...],
    analytic_checks: tuple[TargetCheck, ...],
    infeasible: list[Infeasibility],
    steps: tuple[RefinementStep, ...],
) -> SizingResult:
    verdict, binding, message = _verdict(checks, infeasible)
    return SizingResult(
        name=targets.name,
        architecture=targets.architecture.value,
        plug_in=targets.plug_in,
        verdict=verdict,
        binding_constraint=binding,
        message=message,
        vehicle=design.vehicle,
        sizes=design.sizes,
        analytic_sizes=state.sizes,
        components=component_rows(targets, design),
        trace=_verified_trace(state.trace, analytic_checks),
        checks=checks,
        analytic_checks=analytic_checks,
        mass_kg=MappingProxyType(mass_table(design)),
        mass_closure=state.closure,
        infeasibilities=tuple(infeasible),
        refinement=steps,
    )


def _verdict(
    checks: tuple[TargetCheck, ...], infeasible: list[Infeasibility]
) -> tuple[str, str, str]:
    if infeasible:
        first = min(infeasible, key=lambda i: _BINDING_ORDER.index(i.constraint))
        return "infeasible", first.constraint, first.message
    missed = [c for c in checks if not c.met]
    if missed:
        names = ", ".join(c.label for c in missed)
        return "unmet", "", f"{len(missed)} of {len(checks)} targets not met: {names}"
    return "met", "", f"all {len(checks)} targets met with their margins"


def _no_design(
    targets: DesignTargets,
    closure: MassClosure | None,
    trace: tuple[TraceEntry, ...],
    infeasible: list[Infeasibility],
) -> SizingResult:
    verdict, binding, message = _verdict((), infeasible)
    return SizingResult(
        name=targets.name,
        architecture=targets.architecture.value,
        plug_in=targets.plug_in,
        verdict=verdict,
        binding_constraint=binding,
        message=message,
        vehicle=None,
        sizes=None,
        analytic_sizes=None,
        components=(),
        trace=trace,
        checks=(),
        analytic_checks=(),
        mass_kg=MappingProxyType({}),
        mass_closure=closure,
        infeasibilities=tuple(infeasible),
    )
