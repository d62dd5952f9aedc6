"""Driveline: stepped gearbox, single-speed reduction, launch clutch, ratio series, shift map.

Pure vectorised functions on numpy arrays plus frozen parameter dataclasses. Conventions:

- **Gear numbers** are integers ``0..n``: ``0`` is neutral, ``1`` is first gear (the largest
  ratio), ``n`` is top gear. Every function that takes a gear accepts an integer array of any
  shape, broadcast against the speed/torque arrays.
- **Ratios** are speed ratios input/output: ``omega_in = i * omega_wheel`` with
  ``i = gear_ratio * final_drive_ratio``.
- **Signs**: wheel torque > 0 drives the vehicle (power flows input -> wheel), < 0 brakes it
  (power flows wheel -> input: overrun, engine braking, regeneration). Speeds are >= 0.

Loss model (one formula; constant efficiency is its special case with no spin loss)::

    drive   (T_w >= 0):  T_in = T_w / (i * eta) + T_spin(omega_in)
    overrun (T_w <  0):  T_in = T_w * eta / i   + T_spin(omega_in)
    T_spin(omega_in) = (c0 + c1 * omega_in)  for omega_in > 0, else 0

``eta`` is the load-dependent (mesh + bearing) efficiency of the whole path, ``c0`` a
constant drag torque and ``c1`` a viscous drag coefficient, both referred to the input. The
spin torque always opposes rotation, so the input must supply it whichever way power flows:
in overrun it reduces the recovered torque. The loss power is then
``P_loss = T_in*omega_in - T_w*omega_w = (1/eta - 1) P_w + T_spin omega_in`` in drive and
``(1 - eta)|P_w| + T_spin omega_in`` in overrun, non-negative in both.

References
----------
.. [1] H. Naunheimer, B. Bertsche, J. Ryborz, W. Novak, *Automotive Transmissions:
   Fundamentals, Selection, Design and Application*, 2nd ed., Springer, 2011,
   doi:10.1007/978-3-642-16214-5 (ratio series: ch. 4; efficiency and losses: ch. 3).
.. [2] L. Guzzella, A. Sciarretta, *Vehicle Propulsion Systems*, 3rd ed., Springer, 2013,
   doi:10.1007/978-3-642-35913-2 (quasi-static gearbox model, sec. 3.3).
.. [3] F. J. Joachim, J. Boerner, N. Kurz, "How to minimize power losses in transmissions,
   axles and steering systems", *Gear Technology*, Sept. 2012, pp. 58-66, fig. 2
   (reference efficiencies: spur gear set 99.0-99.8 %, car manual transmissions ~92-97 %).
.. [4] SAE J2453, *Manual Transmission Efficiency and Parasitic Loss Measurement* (the test
   that yields eta per gear and the in-gear/neutral spin loss c0, c1).
.. [5] UN GTR No. 15, *Worldwide harmonized Light vehicles Test Procedure*, Annex 2 (gear
   selection and shift point determination), para. 2(k): the minimum engine speed in motion
   ``n_min_drive`` (transcribed at https://wltp.readthedocs.io/en/latest/annex-2.html).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hevsize.errors import InputError, located

FloatArray = NDArray[np.float64]
GearArray = NDArray[np.intp]
BoolArray = NDArray[np.bool_]

#: Default load-dependent efficiency of a gearbox + final drive path [-]: the middle-upper
#: end of the 92-97 % range for car manual transmissions in [3] (after [1]); a spur/helical
#: mesh alone is 0.990-0.998, the rest is bearings, seals and the final drive.
DEFAULT_GEARBOX_EFFICIENCY_FRAC: float = 0.97
#: Default efficiency of a single-speed e-axle reduction (two helical meshes + bearings) [-],
#: same source and reasoning as `DEFAULT_GEARBOX_EFFICIENCY_FRAC`.
DEFAULT_REDUCTION_EFFICIENCY_FRAC: float = 0.97
NEUTRAL: int = 0


def _problem(field_name: str, message: str) -> InputError:
    return InputError(located(None, field_name, message))


# --------------------------------------------------------------------------------------------
# Gearbox
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Gearbox:
    """A stepped gearbox with its final drive, referred from the input shaft to the wheels.

    Parameters
    ----------
    gear_ratios
        Gear ratios from first to top [-], each > 0, strictly decreasing.
    final_drive_ratio
        Final-drive (differential) ratio [-], > 0.
    efficiency_frac
        Load-dependent efficiency of the whole path, gearbox and final drive [-], in (0, 1].
    spin_loss_n_m
        Constant drag torque at the input while it turns [N m], >= 0.
    spin_loss_n_m_per_rad_per_s
        Viscous drag coefficient at the input [N m / (rad/s)], >= 0.
    mass_kg
        Mass [kg] (0: left to `hevsize.components.masses`).
    shift_time_s
        Torque interruption per shift [s], used by forward performance runs.
    input_inertia_kg_m2
        Rotating inertia of the gearbox in each gear reflected to the input [kg m^2], one
        value per gear, or ``None`` for none.
    min_drive_speed_rad_per_s
        Lowest loaded engine speed in the gears above second [rad/s], or ``None``.
        ``None`` takes the ``n_min_drive`` of UN GTR No. 15, Annex 2 for the engine the
        gearbox is coupled to (`min_drive_speeds_rad_per_s`).
    """

    gear_ratios: tuple[float, ...]
    final_drive_ratio: float = 1.0
    efficiency_frac: float = DEFAULT_GEARBOX_EFFICIENCY_FRAC
    spin_loss_n_m: float = 0.0
    spin_loss_n_m_per_rad_per_s: float = 0.0
    mass_kg: float = 0.0
    shift_time_s: float = 0.0
    input_inertia_kg_m2: tuple[float, ...] | None = field(default=None)
    min_drive_speed_rad_per_s: float | None = None

    def __post_init__(self) -> None:
        ratios = tuple(float(r) for r in self.gear_ratios)
        object.__setattr__(self, "gear_ratios", ratios)
        problems = _gearbox_problems(self)
        if problems:
            raise InputError(*problems)

    @property
    def n_gears(self) -> int:
        """Number of forward gears."""
        return len(self.gear_ratios)

    @property
    def gear_numbers(self) -> GearArray:
        """Forward gear numbers ``1..n`` (the columns of `feasible_gears`)."""
        return np.arange(1, self.n_gears + 1, dtype=np.intp)

    @cached_property
    def total_ratios(self) -> FloatArray:
        """Overall ratio (gear x final drive) indexed by gear number; entry 0 (neutral) is 0."""
        table = np.array((0.0, *self.gear_ratios), dtype=float) * self.final_drive_ratio
        table.setflags(write=False)
        return table

    def total_ratio(self, gear: ArrayLike) -> FloatArray:
        """Overall ratio input/wheel [-] for gear numbers ``gear`` (0 for neutral)."""
        return np.asarray(self.total_ratios[self._checked_gear(gear)], dtype=float)

    def input_speed_rad_per_s(
        self, wheel_speed_rad_per_s: ArrayLike, gear: ArrayLike
    ) -> FloatArray:
        """Input-shaft speed ``omega_in = i(gear) * omega_wheel`` [rad/s]; 0 in neutral."""
        return np.asarray(self.total_ratio(gear) * np.asarray(wheel_speed_rad_per_s), dtype=float)

    def spin_loss_torque_n_m(self, input_speed_rad_per_s: ArrayLike) -> FloatArray:
        """Drag torque at the input ``c0 + c1 omega_in`` while it turns, else 0 [N m]."""
        speed = np.asarray(input_speed_rad_per_s, dtype=float)
        drag = self.spin_loss_n_m + self.spin_loss_n_m_per_rad_per_s * speed
        return np.where(speed > 0.0, drag, 0.0)

    def input_torque_n_m(
        self, wheel_torque_n_m: ArrayLike, wheel_speed_rad_per_s: ArrayLike, gear: ArrayLike
    ) -> FloatArray:
        """Torque the input must provide for a wheel torque [N m] (module docstring model).

        Drive: ``T_in = T_w/(i eta) + T_spin``; overrun: ``T_in = T_w eta/i + T_spin``.
        In neutral nothing is transmitted and the result is 0: the caller assigns the wheel
        torque to the friction brakes or reports it as unmet.
        """
        ratio = self.total_ratio(gear)
        torque = np.asarray(wheel_torque_n_m, dtype=float)
        in_gear = ratio > 0.0
        all_in_gear = bool(np.all(in_gear))
        safe_ratio = ratio if all_in_gear else np.where(in_gear, ratio, 1.0)
        eta = self.efficiency_frac
        mesh = np.where(torque >= 0.0, torque / (safe_ratio * eta), torque * eta / safe_ratio)
        if self.spin_loss_n_m or self.spin_loss_n_m_per_rad_per_s:
            speed = np.asarray(wheel_speed_rad_per_s, dtype=float)
            mesh = mesh + self.spin_loss_torque_n_m(ratio * speed)
        # (Without spin losses the drag term is 0 and adding it changes nothing.)
        out = np.asarray(mesh if all_in_gear else np.where(in_gear, mesh, 0.0))
        shape = np.broadcast_shapes(out.shape, np.shape(wheel_speed_rad_per_s))
        return out if out.shape == shape else np.array(np.broadcast_to(out, shape))

    def loss_power_w(
        self, wheel_torque_n_m: ArrayLike, wheel_speed_rad_per_s: ArrayLike, gear: ArrayLike
    ) -> FloatArray:
        """Driveline loss ``P_in - P_out = T_in omega_in - T_w omega_w`` [W], >= 0 in gear.

        Computed literally as the difference, so an energy audit built from `input_torque_n_m`
        and `input_speed_rad_per_s` closes to rounding. In neutral it is 0 (no transmission).
        """
        speed = np.asarray(wheel_speed_rad_per_s, dtype=float)
        torque = np.asarray(wheel_torque_n_m, dtype=float)
        power_in = self.input_torque_n_m(torque, speed, gear) * self.input_speed_rad_per_s(
            speed, gear
        )
        in_gear = self.total_ratio(gear) > 0.0
        return np.where(in_gear, power_in - torque * speed, 0.0)

    def reflected_inertia_kg_m2(self, gear: ArrayLike) -> FloatArray:
        """Gearbox inertia reflected to the input in each gear [kg m^2]; 0 in neutral/none."""
        if self.input_inertia_kg_m2 is None:
            return np.zeros(np.shape(gear))
        table = np.array((0.0, *self.input_inertia_kg_m2), dtype=float)
        return np.asarray(table[self._checked_gear(gear)], dtype=float)

    def min_drive_speeds_rad_per_s(
        self, idle_speed_rad_per_s: float, rated_speed_rad_per_s: float
    ) -> FloatArray:
        """Lowest engine speed at which each gear carries driving load [rad/s], indexed by
        gear number (entry 0, neutral, is 0).

        UN GTR No. 15, Annex 2, para. 2(k) [5]: ``n_min_drive = n_idle`` in first gear (the
        clutch slips below it), ``0.9 n_idle`` in second, and
        ``n_idle + 0.125 (s - n_idle)`` above second, ``s`` being the rated (maximum power)
        speed; "higher values may be used". `min_drive_speed_rad_per_s`, where given,
        replaces the last. A loaded engine that would turn slower lugs: such a gear is not
        used. (The transcription cited is of the 2014 text; later amendments refine the
        second-gear value, which the running range already bounds here. Overrun braking has
        its own gear choice.)
        """
        above_second = self.min_drive_speed_rad_per_s
        if above_second is None:
            above_second = idle_speed_rad_per_s + 0.125 * (
                rated_speed_rad_per_s - idle_speed_rad_per_s
            )
        table = np.full(self.n_gears + 1, above_second, dtype=float)
        table[: min(3, table.size)] = (0.0, idle_speed_rad_per_s, 0.9 * idle_speed_rad_per_s)[
            : min(3, table.size)
        ]
        table.setflags(write=False)
        return table

    def feasible_gears(
        self,
        wheel_speed_rad_per_s: ArrayLike,
        min_input_speed_rad_per_s: float,
        max_input_speed_rad_per_s: float,
    ) -> BoolArray:
        """Mask of forward gears whose input speed lies in ``[min, max]``.

        Returns shape ``wheel_speed.shape + (n_gears,)``; column ``k`` is gear ``k + 1``.
        Stateless: the building block of optimal (per-step argmin) gear selection.
        """
        speed = np.asarray(wheel_speed_rad_per_s, dtype=float)[..., np.newaxis]
        input_speed = speed * self.total_ratios[1:]
        return (input_speed >= min_input_speed_rad_per_s) & (
            input_speed <= max_input_speed_rad_per_s
        )

    def _checked_gear(self, gear: ArrayLike) -> GearArray:
        gears = np.asarray(gear, dtype=np.intp)
        # Small arrays (a gear axis, a scalar) are checked in Python: less overhead.
        values = gears.ravel().tolist() if gears.size <= 64 else (gears.min(), gears.max())
        if gears.size and (min(values) < NEUTRAL or max(values) > self.n_gears):
            raise IndexError(f"gear numbers must be in 0..{self.n_gears} (0 = neutral)")
        return gears


def _gearbox_problems(box: Gearbox) -> list[str]:
    """Validate a gearbox; one message per problem."""
    problems: list[str] = []
    ratios = box.gear_ratios
    if not ratios:
        problems.append(located(None, "gear_ratios", "needs at least one gear"))
    elif any(not (r > 0.0 and math.isfinite(r)) for r in ratios):
        problems.append(located(None, "gear_ratios", "every ratio must be finite and > 0"))
    elif any(a <= b for a, b in itertools.pairwise(ratios)):
        problems.append(located(None, "gear_ratios", "must decrease strictly from first to top"))
    if not box.final_drive_ratio > 0.0:
        problems.append(located(None, "final_drive_ratio", "must be > 0"))
    if not 0.0 < box.efficiency_frac <= 1.0:
        problems.append(located(None, "efficiency_frac", "must be in (0, 1]"))
    for name in ("spin_loss_n_m", "spin_loss_n_m_per_rad_per_s", "mass_kg", "shift_time_s"):
        if not getattr(box, name) >= 0.0:
            problems.append(located(None, name, "must be >= 0"))
    floor = box.min_drive_speed_rad_per_s
    if floor is not None and not (floor >= 0.0 and math.isfinite(floor)):
        problems.append(located(None, "min_drive_speed_rad_per_s", "must be finite and >= 0"))
    inertia = box.input_inertia_kg_m2
    if inertia is not None and (len(inertia) != len(ratios) or min(inertia, default=0) < 0):
        problems.append(located(None, "input_inertia_kg_m2", "needs one value >= 0 per gear"))
    return problems


# --------------------------------------------------------------------------------------------
# Single-speed reduction (e-axle): a one-gear gearbox
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Reduction:
    """Single-speed reduction (e-axle, P4 machine): a one-gear `Gearbox`, always in gear.

    Parameters are those of `Gearbox` for one gear: ``ratio`` [-] (overall, machine/wheel),
    ``efficiency_frac`` [-], ``spin_loss_n_m`` [N m], ``spin_loss_n_m_per_rad_per_s``
    [N m/(rad/s)], ``mass_kg`` [kg], ``input_inertia_kg_m2`` [kg m^2] at the machine side.
    The methods are those of `Gearbox` without the gear argument.
    """

    ratio: float
    efficiency_frac: float = DEFAULT_REDUCTION_EFFICIENCY_FRAC
    spin_loss_n_m: float = 0.0
    spin_loss_n_m_per_rad_per_s: float = 0.0
    mass_kg: float = 0.0
    input_inertia_kg_m2: float = 0.0

    def __post_init__(self) -> None:
        _ = self.as_gearbox  # validate now, not at first use

    @cached_property
    def as_gearbox(self) -> Gearbox:
        """The equivalent one-gear `Gearbox` (final drive 1)."""
        return Gearbox(
            gear_ratios=(self.ratio,),
            efficiency_frac=self.efficiency_frac,
            spin_loss_n_m=self.spin_loss_n_m,
            spin_loss_n_m_per_rad_per_s=self.spin_loss_n_m_per_rad_per_s,
            mass_kg=self.mass_kg,
            input_inertia_kg_m2=(self.input_inertia_kg_m2,),
        )

    def input_speed_rad_per_s(self, wheel_speed_rad_per_s: ArrayLike) -> FloatArray:
        """Machine-side speed ``ratio * omega_wheel`` [rad/s]."""
        return self.as_gearbox.input_speed_rad_per_s(wheel_speed_rad_per_s, 1)

    def input_torque_n_m(
        self, wheel_torque_n_m: ArrayLike, wheel_speed_rad_per_s: ArrayLike
    ) -> FloatArray:
        """Machine-side torque for a wheel torque [N m] (see `Gearbox.input_torque_n_m`)."""
        return self.as_gearbox.input_torque_n_m(wheel_torque_n_m, wheel_speed_rad_per_s, 1)

    def loss_power_w(
        self, wheel_torque_n_m: ArrayLike, wheel_speed_rad_per_s: ArrayLike
    ) -> FloatArray:
        """Reduction loss ``P_in - P_out`` [W] (see `Gearbox.loss_power_w`)."""
        return self.as_gearbox.loss_power_w(wheel_torque_n_m, wheel_speed_rad_per_s, 1)


# --------------------------------------------------------------------------------------------
# Launch clutch
# --------------------------------------------------------------------------------------------
class ClutchState(NamedTuple):
    """Engine-side operating point of a clutch, per step (arrays of one shape)."""

    engine_speed_rad_per_s: FloatArray
    engine_torque_n_m: FloatArray
    slip_loss_power_w: FloatArray
    feasible: BoolArray


@dataclass(frozen=True)
class Clutch:
    """Dry friction clutch between engine and gearbox input, with slip launch.

    Model: engaged, the engine turns at ``omega_e = max(omega_in, launch_speed)``. Below the
    launch speed the clutch slips; a slipping friction clutch transmits the same torque on
    both sides (``T_e = T_in``) and dissipates ``P_slip = T_in (omega_e - omega_in)``, so
    ``T_e omega_e = T_in omega_in + P_slip`` exactly. While slipping, the friction torque acts
    from the faster (engine) side only, so only driving torque ``T_in >= 0`` can pass: a
    braking request is infeasible (left to the friction brakes). Open, nothing is
    transmitted and the engine speed is not set by the driveline (reported as 0: the engine
    strategy decides idle or off).

    Parameters
    ----------
    launch_speed_rad_per_s
        Lowest engine speed at which the engine can be coupled [rad/s] (0: never slips).
    """

    launch_speed_rad_per_s: float = 0.0

    def __post_init__(self) -> None:
        if not self.launch_speed_rad_per_s >= 0.0:
            raise _problem("launch_speed_rad_per_s", "must be >= 0")

    def couple(
        self,
        input_speed_rad_per_s: ArrayLike,
        input_torque_n_m: ArrayLike,
        engaged: ArrayLike = True,
    ) -> ClutchState:
        """Engine speed, engine torque, slip loss and feasibility for a gearbox-input demand."""
        speed, torque, closed = np.broadcast_arrays(
            np.asarray(input_speed_rad_per_s, dtype=float),
            np.asarray(input_torque_n_m, dtype=float),
            np.asarray(engaged, dtype=bool),
        )
        engine_speed = np.maximum(speed, self.launch_speed_rad_per_s)
        slipping = closed & (engine_speed > speed)
        slip_loss = np.where(slipping, torque * (engine_speed - speed), 0.0)
        return ClutchState(
            engine_speed_rad_per_s=np.where(closed, engine_speed, 0.0),
            engine_torque_n_m=np.where(closed, torque, 0.0),
            slip_loss_power_w=slip_loss,
            feasible=~slipping | (torque >= 0.0),
        )


# --------------------------------------------------------------------------------------------
# Ratio series for sizing
# --------------------------------------------------------------------------------------------
def geometric_ratios(first: float, top: float, n: int) -> tuple[float, ...]:
    """Geometric ratio series from first to top gear: constant step between gears.

    Notes
    -----
    ``i_k = i_1 / phi^(k-1)`` with ``phi = (i_1 / i_n)^(1/(n-1))`` ([1], sec. 4.3, geometric
    design). Example: 3.5 -> 0.8 in 5 gears, ``phi = 4.375^(1/4) = 1.4463``.
    """
    _check_series(first, top, n)
    if n == 1:
        return (float(first),)
    step = (first / top) ** (1.0 / (n - 1))
    return (*(float(first / step**k) for k in range(n - 1)), float(top))


def progressive_ratios(first: float, top: float, n: int, progression: float) -> tuple[float, ...]:
    """Progressive (Jante) ratio series: the step between gears shrinks towards top gear.

    Parameters
    ----------
    first, top
        First- and top-gear ratios [-], ``first > top > 0``.
    n
        Number of gears, >= 2 (1 returns ``(first,)``).
    progression
        Progression factor ``phi_2`` [-], >= 1 (1 gives the geometric series; cars use
        about 1.0-1.2, [1] sec. 4.3).

    Notes
    -----
    ``i_k = i_n * phi_1^(n-k) * phi_2^((n-k)(n-k-1)/2)`` for ``k = 1..n``, with the basic step
    ``phi_1 = (i_1/i_n / phi_2^((n-1)(n-2)/2))^(1/(n-1))`` fixed by the two end ratios
    ([1], sec. 4.3, progressive design). The step between gear ``k`` and ``k+1`` is
    ``phi_1 * phi_2^(n-k-1)``: ``phi_1`` between the two top gears, growing by ``phi_2``
    towards first gear.
    """
    _check_series(first, top, n)
    if not progression >= 1.0:
        raise _problem("progression", "must be >= 1")
    if n == 1:
        return (float(first),)
    basic = (first / top / progression ** ((n - 1) * (n - 2) / 2.0)) ** (1.0 / (n - 1))
    if not basic > 1.0:
        raise _problem("progression", "too large for this spread: the top step would be <= 1")
    levels = range(n - 1, 0, -1)  # n - k for k = 1..n-1
    middle = tuple(float(top * basic**m * progression ** (m * (m - 1) / 2.0)) for m in levels)
    return (float(first), *middle[1:], float(top))


def _check_series(first: float, top: float, n: int) -> None:
    if not (isinstance(n, int) and n >= 1):
        raise _problem("n", "number of gears must be an integer >= 1")
    if not (top > 0.0 and (first > top or n == 1)):
        raise _problem("gear_ratios", "need first > top > 0")


# --------------------------------------------------------------------------------------------
# Shift schedule
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ShiftMap:
    """Engine-speed shift schedule with hysteresis, as a function of load.

    Rule per step, at most one shift: in gear ``g`` at load ``L``, **upshift** if the input
    speed in gear ``g+1`` would exceed ``upshift(L)``; otherwise **downshift** if the input
    speed in gear ``g`` is below ``downshift(L)``. With ``downshift(L) < upshift(L)`` a shift
    can never be undone at the next step at the same load and speed (after an upshift the
    speed in the new gear exceeds ``upshift > downshift``; after a downshift the speed in the
    gear above is below ``downshift < upshift``): the gap is the hysteresis. At standstill the
    gearbox returns to first gear (launch).

    Parameters
    ----------
    load_frac
        Load breakpoints [-], strictly increasing in [0, 1] (accelerator or torque fraction).
    upshift_speed_rad_per_s, downshift_speed_rad_per_s
        Input (engine) speed thresholds at each breakpoint [rad/s], linear in between and
        clamped outside; downshift < upshift at every breakpoint.
    """

    load_frac: tuple[float, ...]
    upshift_speed_rad_per_s: tuple[float, ...]
    downshift_speed_rad_per_s: tuple[float, ...]

    def __post_init__(self) -> None:
        load = np.asarray(self.load_frac, dtype=float)
        up = np.asarray(self.upshift_speed_rad_per_s, dtype=float)
        down = np.asarray(self.downshift_speed_rad_per_s, dtype=float)
        if load.ndim != 1 or load.size < 1 or up.shape != load.shape or down.shape != load.shape:
            raise _problem("shift_map", "load, upshift and downshift need the same length >= 1")
        if np.any(np.diff(load) <= 0.0) or load[0] < 0.0 or load[-1] > 1.0:
            raise _problem("shift_map.load_frac", "must increase strictly within [0, 1]")
        if np.any(down <= 0.0) or np.any(down >= up):
            raise _problem("shift_map", "need 0 < downshift speed < upshift speed at every load")

    def upshift_speed(self, load_frac: ArrayLike) -> FloatArray:
        """Upshift threshold (input speed in the next gear) at a load [rad/s]."""
        return self._interp(self.upshift_speed_rad_per_s, load_frac)

    def downshift_speed(self, load_frac: ArrayLike) -> FloatArray:
        """Downshift threshold (input speed in the current gear) at a load [rad/s]."""
        return self._interp(self.downshift_speed_rad_per_s, load_frac)

    def select_gears(
        self,
        wheel_speed_rad_per_s: ArrayLike,
        load_frac: ArrayLike,
        gearbox: Gearbox,
        initial_gear: int = 1,
    ) -> GearArray:
        """Gear number per step from the schedule (a true recurrence over time).

        Parameters
        ----------
        wheel_speed_rad_per_s
            Wheel speed per step [rad/s], shape ``(..., steps)``; leading axes are a batch of
            designs or traces processed together.
        load_frac
            Load per step [-], broadcastable to the wheel speed.
        gearbox
            The gearbox whose ratios the schedule acts on.
        initial_gear
            Forward gear before the first step.

        Returns
        -------
        numpy.ndarray
            Gear numbers ``1..n`` per step, the shape of the broadcast inputs.
        """
        if not 1 <= initial_gear <= gearbox.n_gears:
            raise _problem("initial_gear", f"must be a forward gear 1..{gearbox.n_gears}")
        speed, load = np.broadcast_arrays(
            np.asarray(wheel_speed_rad_per_s, dtype=float), np.asarray(load_frac, dtype=float)
        )
        # Everything that does not depend on the previous gear, vectorised: the input speed
        # in every gear (columns 0..n+1, padded) against the two thresholds of each step.
        ratios = np.concatenate((gearbox.total_ratios, [0.0]))  # index n+1: no gear above top
        input_speed = speed[..., np.newaxis] * ratios
        # may_upshift[..., g]: the speed in gear g + 1 is above the upshift line (g = 0..n).
        may_upshift = input_speed[..., 1:] > self.upshift_speed(load)[..., np.newaxis]
        must_downshift = input_speed < self.downshift_speed(load)[..., np.newaxis]
        must_downshift[..., :2] = False  # neither neutral nor first can shift down
        return _shift_recurrence(may_upshift, must_downshift, speed > 0.0, initial_gear)

    def _interp(self, values: tuple[float, ...], load_frac: ArrayLike) -> FloatArray:
        load = np.asarray(load_frac, dtype=float)
        return np.asarray(np.interp(load, self.load_frac, values), dtype=float)


def _shift_recurrence(
    may_upshift: BoolArray, must_downshift: BoolArray, moving: BoolArray, initial_gear: int
) -> GearArray:
    """The time recurrence of `ShiftMap.select_gears`, vectorised across the batch axes.

    ``may_upshift[..., t, g]``: in gear ``g`` at step ``t`` the next gear is above its
    upshift line; ``must_downshift[..., t, g]``: gear ``g`` is below its downshift line.
    """
    batch_shape, steps = moving.shape[:-1], moving.shape[-1]
    up = may_upshift.reshape(-1, steps, may_upshift.shape[-1])
    down = must_downshift.reshape(-1, steps, must_downshift.shape[-1])
    still = ~moving.reshape(-1, steps)
    rows = np.arange(up.shape[0])
    gear = np.full(up.shape[0], initial_gear, dtype=np.intp)
    out = np.empty((up.shape[0], steps), dtype=np.intp)
    for t in range(steps):
        gear = gear + up[rows, t, gear] - (~up[rows, t, gear] & down[rows, t, gear])
        gear[still[:, t]] = 1
        out[:, t] = gear
    return out.reshape(*batch_shape, steps)
