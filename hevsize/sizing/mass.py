"""Mass closure of the sizing loop: component masses feed the road load (fixed point).

`hevsize.sizing.formulas` re-exports these names. A verdict, never an exception: a mass
spiral is a sizing outcome (docs/sizing.md, 'Mass closure').

References
----------
.. [1] L. Guzzella, A. Sciarretta, *Vehicle Propulsion Systems*, 3rd ed., Springer, 2013,
   doi:10.1007/978-3-642-35913-2, sec. 2.1 (mass closure: component masses feed the road
   load).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from enum import StrEnum


class MassVerdict(StrEnum):
    """Outcome of `close_mass`."""

    converged = "converged"
    mass_spiral = "mass_spiral"
    not_converged = "not_converged"
    component_infeasible = "component_infeasible"


@dataclass(frozen=True)
class MassClosure:
    """Result of the mass-closure iteration.

    Attributes
    ----------
    verdict
        `MassVerdict`.
    mass_kg
        Closed (or last) vehicle mass [kg].
    component_mass_kg
        Powertrain mass at that vehicle mass [kg].
    iterations
        Iterations done.
    history_kg
        Vehicle mass after each iteration [kg].
    gain
        Last estimate of ``dm_components/dm_vehicle`` [-]; ``>= 1`` is a mass spiral.
    message
        One line for a report.
    """

    verdict: MassVerdict
    mass_kg: float
    component_mass_kg: float
    iterations: int
    history_kg: tuple[float, ...]
    gain: float
    message: str

    @property
    def converged(self) -> bool:
        """Whether a fixed point was found."""
        return self.verdict is MassVerdict.converged


def close_mass(
    glider_mass_kg: float,
    component_mass_fn: Callable[[float], float],
    *,
    tol_kg: float = 0.01,
    max_iter: int = 200,
    mass_limit_kg: float | None = None,
) -> MassClosure:
    """Fixed point ``m = m_glider + m_comp(m)`` of the sizing mass loop (never raises).

    Parameters
    ----------
    glider_mass_kg
        Mass of everything that is not sized [kg].
    component_mass_fn
        Powertrain mass [kg] when the vehicle weighs the argument [kg]; sizes the
        components for that mass (e.g. power from `acceleration_power_w`, then mass from
        specific power). May return ``nan``/``inf`` or raise ``ValueError`` when no
        component fits.
    tol_kg
        Convergence tolerance on the mass change per iteration [kg].
    max_iter
        Iteration limit.
    mass_limit_kg
        Mass beyond which the loop is declared a spiral [kg]; default 10 × glider mass.

    Returns
    -------
    MassClosure
        Verdict ``converged``, ``mass_spiral`` (the mass grows without bound: the
        components add more mass than the sized vehicle can carry, gain >= 1),
        ``component_infeasible`` or ``not_converged``.

    Notes
    -----
    Plain substitution ``m_{k+1} = m_g + f(m_k)`` converges iff ``|f'(m*)| < 1``: each kg
    of vehicle must need less than a kg of powertrain. The gain is estimated from
    successive increments, ``(m_{k+1} − m_k)/(m_k − m_{k−1})``; three consecutive
    estimates ``>= 1`` with growing mass, or passing `mass_limit_kg`, are a spiral
    (Guzzella & Sciarretta [1]_ sec. 2.1).
    """
    limit = 10.0 * glider_mass_kg if mass_limit_kg is None else mass_limit_kg
    history: list[float] = []
    mass, step_prev, gain, spiral_count = glider_mass_kg, math.nan, math.nan, 0
    for iteration in range(1, max_iter + 1):
        components, why = _component_mass(component_mass_fn, mass)
        if not math.isfinite(components):
            closure = _closure(MassVerdict.component_infeasible, mass, components, history, gain)
            # The reason, not only the verdict (a review: "no component fits at 1286.1 kg"
            # for front tyres with less grip than rolling resistance).
            message = f"{closure.message}: {why}" if why else closure.message
            return replace(closure, message=message)
        new_mass = glider_mass_kg + components
        history.append(new_mass)
        step = new_mass - mass
        if abs(step) <= tol_kg:
            return _closure(MassVerdict.converged, new_mass, components, history, gain)
        if iteration > 1 and step_prev != 0.0:
            gain = step / step_prev
        spiral_count = spiral_count + 1 if (gain >= 1.0 and step > 0.0) else 0
        if spiral_count >= 3 or new_mass > limit:
            return _closure(MassVerdict.mass_spiral, new_mass, components, history, gain)
        mass, step_prev = new_mass, step
    return _closure(MassVerdict.not_converged, mass, components, history, gain)


def _component_mass(fn: Callable[[float], float], mass_kg: float) -> tuple[float, str]:
    """The component mass at `mass_kg` [kg], or NaN and why no component fits."""
    try:
        return float(fn(mass_kg)), ""
    except (ValueError, ArithmeticError) as error:
        return math.nan, str(error)


def _closure(
    verdict: MassVerdict, mass: float, components: float, history: list[float], gain: float
) -> MassClosure:
    # (No gain yet where the first step already passes the mass limit: it read "gain nan".)
    growth = f"gain {gain:.2f} kg/kg" if math.isfinite(gain) else "past the mass limit at once"
    messages = {
        MassVerdict.converged: f"mass closed at {mass:.1f} kg",
        MassVerdict.mass_spiral: (
            f"mass spiral: {mass:.0f} kg and growing ({growth}); "
            "the targets cannot be met by any powertrain of these specific masses"
        ),
        MassVerdict.not_converged: f"mass loop did not converge (last {mass:.1f} kg)",
        MassVerdict.component_infeasible: f"no component fits at {mass:.1f} kg",
    }
    return MassClosure(
        verdict=verdict,
        mass_kg=mass,
        component_mass_kg=components,
        iterations=len(history),
        history_kg=tuple(history),
        gain=gain,
        message=messages[verdict],
    )
