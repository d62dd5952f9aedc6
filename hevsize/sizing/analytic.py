"""Analytic sizing at a given test mass: targets → component sizes, every formula traced.

`size_at_mass` is the function the mass closure iterates: it reads the targets with their
margins, computes the power each target needs (`hevsize.sizing.formulas`,
`hevsize.sizing.allocation`), allocates it to engine and machines per architecture, sets
the ratios and the pack requirement, and records each step in a `Trace`. Infeasible
targets are collected as `Infeasibility` rows, never raised. See docs/sizing.md.
"""

from __future__ import annotations

import dataclasses
import math

from scipy.optimize import brentq

from hevsize.roadload import Glider, rolling_force_n
from hevsize.sizing import allocation as al
from hevsize.sizing import formulas as fm
from hevsize.sizing import storage as st
from hevsize.sizing.components import (
    ComponentSizes,
    build_engine,
    glider_at,
    range_window_frac,
    soc_window,
)
from hevsize.sizing.rules import (
    DRIVEN_TYRES,
    ConsumptionFigures,
    Infeasibility,
    continuous_to_peak_frac,
    design_value,
    driven_axles,
    machine_base_to_max_frac,
    ratio_top_speed_m_per_s,
    rear_power_frac,
)
from hevsize.sizing.targets import DesignTargets, default_electric_power_frac
from hevsize.sizing.trace import DISTANCE_UNIT, FRACTION_UNIT, NullTrace, Trace
from hevsize.vehicle import Architecture

#: Machine + inverter efficiency at the peak-power point used by the battery power and
#: series-chain formulas [-] (corner efficiency of `MotorMap.from_envelope`, about 0.92).
MACHINE_PEAK_EFFICIENCY_FRAC: float = 0.92

EHSANI = "Ehsani et al., Modern Electric, Hybrid Electric and Fuel Cell Vehicles, 3rd ed."
NAUNHEIMER = "Naunheimer et al., Automotive Transmissions, 2nd ed., ch. 4"
GILLESPIE = "Gillespie, Fundamentals of Vehicle Dynamics, ch. 1-2"


class _Sizer:
    """One analytic pass at one test mass (holds the intermediate figures)."""

    def __init__(
        self,
        targets: DesignTargets,
        mass_kg: float,
        figures: ConsumptionFigures,
        trace: Trace,
        base_speed_m_per_s: float = 0.0,
    ) -> None:
        self.base_speed = base_speed_m_per_s
        self.t, self.trace, self.figures = targets, trace, figures
        self.glider: Glider = glider_at(targets, mass_kg)
        self.o = targets.options
        self.infeasible: list[Infeasibility] = []
        self.peak: dict[str, float] = {}
        self.sustained: dict[str, float] = {}
        self.electric_only: dict[str, float] = {}
        self.v_ratio = ratio_top_speed_m_per_s(targets)

    # --- power needs ----------------------------------------------------------------
    def eta(self) -> float:
        """Source-to-wheel efficiency of the main traction path [-]."""
        electric = self.t.architecture in (Architecture.bev, Architecture.series)
        return self.o.reduction_efficiency_frac if electric else self.o.gearbox_efficiency_frac

    def acceleration(self) -> None:
        target = self.t.acceleration
        if target is None:
            return
        g, eta = self.glider, self.eta()
        driven = driven_axles(self.t)
        check = fm.check_acceleration_traction(
            g, self.t.traction, driven, target.final_speed_m_per_s, target.time_s
        )
        if not check.feasible:
            reachable = math.isfinite(check.min_time_s)
            self.infeasible.append(
                Infeasibility(
                    "traction",
                    "acceleration",
                    f"{target.label} in {target.time_s:g} s needs more grip than the "
                    f"{DRIVEN_TYRES[driven]} have (mu {self.t.traction.tyre_road_friction:g}, "
                    "weight transfer): "
                    + (
                        f"the minimum time is {check.min_time_s:.2f} s"
                        if reachable
                        else "their grip does not overcome the rolling resistance"
                    ),
                    check.min_time_s,
                    "s",
                )
            )
            if not reachable:
                # No launch at all: nothing to size the power on (it divided by the
                # infinite time: "no component fits at 1286.1 kg", a review found).
                return
        time = max(design_value(self.t, "acceleration", target.time_s), check.min_time_s)
        rolling = float(rolling_force_n(g.mass_kg, g.crr, 0.0, 1.0))
        traction = float(
            fm.traction_limited_force_n(
                g.mass_kg,
                self.t.traction,
                driven,
                effective_mass_kg=g.effective_mass_kg,
                rolling_n=rolling,
            )
        )
        base = self.base_speed
        if not self.t.architecture.engine_drives_wheels:
            base = machine_base_to_max_frac(self.t) * self.v_ratio
        power = al.acceleration_power_traction_w(
            g,
            target.final_speed_m_per_s,
            time,
            traction_force_n=traction,
            source_base_speed_m_per_s=base,
            efficiency_frac=eta,
        )
        self.peak["acceleration power"] = self.trace.add(
            "acceleration power",
            "P = [m_e (v_f² + v_b²)/(2 t) + (2/3) m g C_rr v_f + (1/2) F1 v_f² "
            "+ (1/5) ρ C_d A v_f³] / η, v_b = max(v_s, η P / F_traction)",
            f"{EHSANI} ch. 4; {GILLESPIE} (traction-limited launch); "
            "hevsize.sizing.allocation.acceleration_power_traction_w",
            [
                ("test mass", g.mass_kg, "kg"),
                ("effective mass", g.effective_mass_kg, "kg"),
                ("final speed", target.final_speed_m_per_s, "m/s"),
                ("time", time, "s"),
                ("traction force", traction, "N"),
                ("source base speed", base, "m/s"),
                ("efficiency", eta, "-"),
            ],
            power,
            "W",
            target="acceleration",
            predicted=time,
            predicted_unit="s",
        )

    def passing(self) -> None:
        target = self.t.passing
        if target is None:
            return
        time = design_value(self.t, "passing", target.time_s)
        power = float(
            fm.passing_power_w(
                self.glider,
                target.initial_speed_m_per_s,
                target.final_speed_m_per_s,
                time,
                efficiency_frac=self.eta(),
            )
        )
        self.peak["passing power"] = self.trace.add(
            "passing power",
            "P = [m_e (v_2² − v_1²)/(2 t) + P̄_rl(v_1, v_2)] / η",
            f"{EHSANI} ch. 4; hevsize.sizing.formulas.passing_power_w",
            [
                ("test mass", self.glider.mass_kg, "kg"),
                ("initial speed", target.initial_speed_m_per_s, "m/s"),
                ("final speed", target.final_speed_m_per_s, "m/s"),
                ("time", time, "s"),
                ("efficiency", self.eta(), "-"),
            ],
            power,
            "W",
            target="passing",
            predicted=time,
            predicted_unit="s",
        )

    def top_speeds(self) -> None:
        default = self.o.design_top_speed_m_per_s
        for name, speed in (
            ("top_speed", self.t.top_speed_m_per_s),
            ("ev_top_speed", self.t.ev_top_speed_m_per_s),
        ):
            if speed is None and name == "top_speed":
                # no top-speed target: the design default still sizes the cruise source
                self.sustained["top speed power"] = self.trace.add(
                    "top speed power",
                    "P = (m g C_rr + F_1 v + ½ ρ C_d A v²) v / η",
                    f"{EHSANI} ch. 2; design_top_speed_m_per_s (no top-speed target)",
                    [
                        ("test mass", self.glider.mass_kg, "kg"),
                        ("speed", default, "m/s"),
                        ("efficiency", self.eta(), "-"),
                    ],
                    float(fm.top_speed_power_w(self.glider, default, efficiency_frac=self.eta())),
                    "W",
                )
                continue
            if speed is None:
                continue
            design = design_value(self.t, name, speed)
            power = float(fm.top_speed_power_w(self.glider, design, efficiency_frac=self.eta()))
            label = name.replace("_", " ") + " power"
            value = self.trace.add(
                label,
                "P = (m g C_rr + F_1 v + ½ ρ C_d A v²) v / η",
                f"{EHSANI} ch. 2 (maximum speed); hevsize.sizing.formulas.top_speed_power_w",
                [
                    ("test mass", self.glider.mass_kg, "kg"),
                    ("speed", design, "m/s"),
                    ("efficiency", self.eta(), "-"),
                ],
                power,
                "W",
                target=name,
                predicted=design,
                predicted_unit="m/s",
            )
            (self.sustained if name == "top_speed" else self.electric_only)[label] = value

    def grades(self) -> None:
        for name in ("grade_sustained", "grade_peak"):
            target = getattr(self.t, name)
            if target is None:
                continue
            grade = design_value(self.t, name, target.grade_frac)
            loaded = self.glider if target.loaded else _gross_at_test_mass(self.glider)
            power = float(
                fm.grade_power_w(loaded, target.speed_m_per_s, grade, efficiency_frac=self.eta())
            )
            label = name.replace("_", " ") + " power"
            value = self.trace.add(
                label,
                "P = [m g (C_rr cos θ + sin θ) + ½ ρ C_d A v²] v / η",
                f"{EHSANI} ch. 2 (gradeability); hevsize.sizing.formulas.grade_power_w",
                [
                    ("mass", loaded.gross_mass_kg, "kg"),
                    ("grade", grade, FRACTION_UNIT),
                    ("speed", target.speed_m_per_s, "m/s"),
                    ("efficiency", self.eta(), "-"),
                ],
                power,
                "W",
                target=name,
                predicted=grade,
                predicted_unit=FRACTION_UNIT,
            )
            sustained = name == "grade_sustained" and (
                target.engine_only or not math.isfinite(target.duration_s)
            )
            (self.sustained if sustained else self.peak)[label] = value

    def start_force_n(self) -> float:
        """Start-on-grade wheel force (0 without the target); traction checked."""
        grade_target = self.t.start_grade_frac
        if grade_target is None:
            return 0.0
        g = self.glider
        grade = design_value(self.t, "start_grade", grade_target)
        force = float(fm.start_grade_force_n(g, grade))
        self.trace.add(
            "start-on-grade wheel torque",
            "T = m g (C_rr cos θ + sin θ) r",
            f"{EHSANI} ch. 2; hevsize.sizing.formulas.start_grade_wheel_torque_n_m",
            [
                ("gross mass", g.gross_mass_kg, "kg"),
                ("grade", grade, FRACTION_UNIT),
                ("tyre radius", g.tyre_radius_m, "m"),
            ],
            force * g.tyre_radius_m,
            "N m",
            target="start_grade",
            predicted=grade,
            predicted_unit=FRACTION_UNIT,
        )
        limit = self._start_traction_n(grade_target)
        if force > limit:
            best = self._max_start_grade()
            if grade_target > best:
                self.infeasible.append(
                    Infeasibility(
                        "traction",
                        "start_grade",
                        f"moving off on {grade_target * 100:g} % needs {force / 1e3:.1f} kN at "
                        f"the wheels; the {DRIVEN_TYRES[driven_axles(self.t)]} transmit at most "
                        f"{limit / 1e3:.1f} kN: the largest start grade is {best * 100:.1f} %",
                        best,
                        "-",
                    )
                )
        return force

    def _start_traction_n(self, grade: float) -> float:
        g = self.glider
        rolling = float(rolling_force_n(g.gross_mass_kg, g.crr, grade, 1.0))
        return float(
            fm.traction_limited_force_n(
                g.gross_mass_kg,
                self.t.traction,
                driven_axles(self.t),
                effective_mass_kg=g.gross_mass_kg + g.rotating_mass_kg,
                grade_frac=grade,
                rolling_n=rolling,
            )
        )

    def _max_start_grade(self) -> float:
        def excess(grade: float) -> float:
            return self._start_traction_n(grade) - float(fm.start_grade_force_n(self.glider, grade))

        if excess(3.0) > 0.0:
            return 3.0
        if excess(0.0) <= 0.0:
            return 0.0
        return float(brentq(excess, 0.0, 3.0, xtol=1e-6))

    # --- allocation -----------------------------------------------------------------
    def _pick(self, candidates: dict[str, float]) -> float:
        if not candidates:
            return 0.0
        chosen = max(candidates.values())
        self.trace.mark_binding(candidates, chosen)
        return chosen

    def allocate(self, start_force_n: float) -> ComponentSizes:
        """Engine and machine powers per architecture (docs/sizing.md, 'Allocation')."""
        arch = self.t.architecture
        if arch is Architecture.conventional:
            engine = self._pick({**self.peak, **self.sustained})
            return ComponentSizes(engine_power_w=engine)
        if arch in (Architecture.bev, Architecture.series):
            return self._allocate_electric(start_force_n)
        return self._allocate_parallel()

    def _allocate_electric(self, start_force_n: float) -> ComponentSizes:
        candidates = {**self.peak, **self.electric_only}
        candidates.update(self._continuous(self.sustained))
        if start_force_n > 0.0:
            frac = machine_base_to_max_frac(self.t)
            eta = self.o.reduction_efficiency_frac
            candidates["start-grade machine power"] = self.trace.add(
                "start-grade machine power",
                "P = F_start v_max (ω_b/ω_max) / η  (reduction i = ω_max r / v_max)",
                f"{EHSANI} ch. 4; hevsize.sizing.allocation.start_grade_machine_power_w",
                [
                    ("start force", start_force_n, "N"),
                    ("ratio design speed", self.v_ratio, "m/s"),
                    ("base/max speed", frac, "-"),
                    ("efficiency", eta, "-"),
                ],
                al.start_grade_machine_power_w(
                    start_force_n, self.v_ratio, frac, efficiency_frac=eta
                ),
                "W",
                target="start_grade",
            )
        traction = self._pick(candidates)
        rear = rear_power_frac(self.t)
        sizes = ComponentSizes(front_power_w=(1.0 - rear) * traction, rear_power_w=rear * traction)
        if self.t.architecture is Architecture.series:
            engine = self._series_engine()
            sizes = dataclasses.replace(sizes, engine_power_w=engine, generator_power_w=engine)
        return sizes

    def _continuous(self, sustained: dict[str, float]) -> dict[str, float]:
        """Peak machine power whose continuous rating holds each sustained grade."""
        out = {k: v for k, v in sustained.items() if not k.startswith("grade")}
        share = continuous_to_peak_frac(self.t)
        for name, power in sustained.items():
            if name.startswith("grade"):
                label = "machine peak power for the sustained grade"
                out[label] = self.trace.add(
                    label,
                    "P_peak = P_grade / (T_cont / T_peak)",
                    "hevsize.components.motor (continuous envelope)",
                    [("sustained grade power", power, "W"), ("continuous/peak torque", share, "-")],
                    power / share,
                    "W",
                    target="grade_sustained",
                )
        return out

    def _series_engine(self) -> float:
        wheel = max(self.sustained.values(), default=0.0) * self.eta()
        if wheel <= 0.0:
            wheel = max(self.peak.values(), default=0.0) * self.eta() * 0.5
        eta = MACHINE_PEAK_EFFICIENCY_FRAC
        return self.trace.add(
            "series engine power",
            "P_eng = [P_wheel / (η_red η_mot) + P_aux] / η_gen",
            f"{EHSANI} ch. 5; hevsize.sizing.allocation.series_engine_power_w",
            [
                ("sustained wheel power", wheel, "W"),
                ("machine efficiency", eta, "-"),
                ("aux power", self.o.aux.electrical_power_w, "W"),
            ],
            al.series_engine_power_w(
                wheel,
                reduction_efficiency_frac=self.o.reduction_efficiency_frac,
                traction_efficiency_frac=eta,
                generator_efficiency_frac=eta,
                aux_power_w=self.o.aux.electrical_power_w,
            ),
            "W",
        )

    def _allocate_parallel(self) -> ComponentSizes:
        h = self.o.electric_power_frac
        if h is None:
            h = default_electric_power_frac(self.t.architecture, self.t.plug_in)
        sustained = self._pick(self.sustained)
        peak = self._pick(self.peak) if self.peak else sustained
        ev = self._pick(self.electric_only)
        engine, electric = al.hybrid_power_split_w(peak, sustained, h, ev_power_w=ev)
        self.trace.add(
            "engine power (hybrid split)",
            "P_eng = max(P_sust, (1 − h) P_peak)",
            f"{EHSANI} ch. 6; Guzzella & Sciarretta sec. 5.1; "
            "hevsize.sizing.allocation.hybrid_power_split_w",
            [
                ("peak power", peak, "W"),
                ("sustained power", sustained, "W"),
                ("electric share h", h, "-"),
            ],
            engine,
            "W",
            binding=True,
        )
        self.trace.add(
            "electric power (hybrid split)",
            "P_el = max(P_peak − P_eng, h P_peak, P_EV)",
            f"{EHSANI} ch. 6; hevsize.sizing.allocation.hybrid_power_split_w",
            [
                ("peak power", peak, "W"),
                ("engine power", engine, "W"),
                ("electric share h", h, "-"),
                ("EV power", ev, "W"),
            ],
            electric,
            "W",
            binding=True,
        )
        arch = self.t.architecture
        if arch is Architecture.p2:
            return ComponentSizes(engine_power_w=engine, p2_power_w=electric)
        if arch is Architecture.p4:
            return ComponentSizes(engine_power_w=engine, rear_power_w=electric)
        rear = rear_power_frac(self.t)
        return ComponentSizes(
            engine_power_w=engine, p2_power_w=(1.0 - rear) * electric, rear_power_w=rear * electric
        )

    # --- ratios ---------------------------------------------------------------------
    def ratios(self, sizes: ComponentSizes, start_force_n: float) -> ComponentSizes:
        """Gearbox, final drive and e-axle reductions."""
        r = self.glider.tyre_radius_m
        w_max = self.o.machine_max_speed_rad_per_s
        reduction = 0.0
        if sizes.front_power_w > 0.0 or sizes.rear_power_w > 0.0:
            reduction = self.trace.add(
                "e-axle reduction",
                "i = ω_max r / v_max",
                "hevsize.sizing.formulas.reduction_ratio_for_top_speed",
                [
                    ("machine max speed", w_max, "rad/s"),
                    ("tyre radius", r, "m"),
                    ("ratio design speed", self.v_ratio, "m/s"),
                ],
                float(fm.reduction_ratio_for_top_speed(w_max, r, self.v_ratio)),
                "-",
            )
            if reduction < 1.0:
                self.infeasible.append(
                    Infeasibility(
                        "machine_speed_limit",
                        "top_speed",
                        f"an e-axle machine of {w_max / (2 * math.pi) * 60:.0f} rpm reaches only "
                        f"{w_max * r * 3.6:.0f} km/h through a direct drive: the top speed needs "
                        f"{self.v_ratio * 3.6:.0f} km/h",
                        w_max * r,
                        "m/s",
                    )
                )
                reduction = 1.0
        sizes = dataclasses.replace(
            sizes,
            front_reduction_ratio=reduction if sizes.front_power_w > 0.0 else 0.0,
            rear_reduction_ratio=reduction if sizes.rear_power_w > 0.0 else 0.0,
        )
        if not self.t.architecture.engine_drives_wheels:
            return sizes
        return self._gearbox(sizes, start_force_n)

    def _gearbox(self, sizes: ComponentSizes, start_force_n: float) -> ComponentSizes:
        o, r = self.o, self.glider.tyre_radius_m
        engine = build_engine(self.t, sizes.engine_power_w)
        top = self.trace.add(
            "overall top-gear ratio",
            "i_top i_fd = ω_rated r / (f_rev v_max)",
            f"{NAUNHEIMER}; hevsize.sizing.formulas.top_overall_ratio",
            [
                ("rated engine speed", engine.rated_speed_rad_per_s, "rad/s"),
                ("tyre radius", r, "m"),
                ("ratio design speed", self.v_ratio, "m/s"),
            ],
            float(fm.top_overall_ratio(engine.rated_speed_rad_per_s, r, self.v_ratio)),
            "-",
        )
        final_drive = top / o.top_gear_ratio
        launch_torque = float(max(engine.max_torque_grid_n_m))
        if sizes.p2_power_w > 0.0:
            w_b = machine_base_to_max_frac(self.t) * engine.max_speed_rad_per_s
            launch_torque += sizes.p2_power_w / w_b
        eaxle_force = 0.0
        if sizes.rear_power_w > 0.0:
            w_b = machine_base_to_max_frac(self.t) * o.machine_max_speed_rad_per_s
            eaxle_force = (
                (sizes.rear_power_w / w_b)
                * sizes.rear_reduction_ratio
                * (o.reduction_efficiency_frac / r)
            )
        first = self._first_gear(top, launch_torque, max(start_force_n - eaxle_force, 0.0))
        n = o.n_gears
        gears = (
            (o.top_gear_ratio,)
            if n == 1
            else fm.gear_ratio_series(
                first / final_drive, o.top_gear_ratio, n, progression=o.gear_progression
            )
        )
        self.trace.add(
            "final drive ratio",
            "i_fd = (i_top i_fd) / i_top",
            f"{NAUNHEIMER}; the top gear ratio is a sizing option",
            [("overall top-gear ratio", top, "-"), ("top gear", o.top_gear_ratio, "-")],
            final_drive,
            "-",
        )
        # One row per intermediate gear: the series is the formula's result.
        for k in range(2, n):
            self.trace.add(
                f"gear {k} ratio",
                "geometric: i_k = i_1 (i_n/i_1)^((k−1)/(n−1)); progressive with factor ψ",
                f"{NAUNHEIMER} sec. 4.3; hevsize.components.transmission.geometric_ratios",
                [
                    ("first gear", first / final_drive, "-"),
                    ("top gear", o.top_gear_ratio, "-"),
                    ("gears", n, "-"),
                    ("progression", o.gear_progression, "-"),
                ],
                gears[k - 1],
                "-",
            )
        return dataclasses.replace(sizes, gear_ratios=tuple(gears), final_drive_ratio=final_drive)

    def _first_gear(self, top: float, launch_torque: float, start_force: float) -> float:
        o, g = self.o, self.glider
        rolling = float(rolling_force_n(g.mass_kg, g.crr, 0.0, 1.0))
        front_limit = float(
            fm.traction_limited_force_n(
                g.mass_kg,
                self.t.traction,
                "front",
                effective_mass_kg=g.effective_mass_kg,
                rolling_n=rolling,
            )
        )
        inputs = [
            ("start force (engine path)", start_force, "N"),
            ("tyre radius", g.tyre_radius_m, "m"),
            ("launch torque", launch_torque, "N m"),
            ("efficiency", o.gearbox_efficiency_frac, "-"),
        ]
        grade = float(
            fm.first_gear_ratio(
                start_force,
                g.tyre_radius_m,
                launch_torque,
                1.0,
                efficiency_frac=o.gearbox_efficiency_frac,
            )
        )
        launch = float(
            fm.first_gear_ratio(
                front_limit,
                g.tyre_radius_m,
                launch_torque,
                1.0,
                efficiency_frac=o.gearbox_efficiency_frac,
            )
        )
        spread = min(max(launch, o.min_ratio_spread * top), o.max_ratio_spread * top)
        return self.trace.add(
            "overall first-gear ratio",
            "i_1 i_fd = max(F_start r / (T_launch η), clip(F_traction r / (T_launch η), "
            "s_min i_top, s_max i_top))",
            f"{NAUNHEIMER}; hevsize.sizing.formulas.first_gear_ratio",
            [*inputs, ("front traction force", front_limit, "N"), ("overall top ratio", top, "-")],
            max(grade, spread),
            "-",
            target="start_grade" if start_force > 0 else "",
        )

    # --- battery and tank -----------------------------------------------------------
    def battery(self, sizes: ComponentSizes) -> ComponentSizes:
        """Pack power and usable-energy requirements."""
        if self.t.architecture is Architecture.conventional:
            return sizes
        eta = MACHINE_PEAK_EFFICIENCY_FRAC
        traction = [p for p in (sizes.p2_power_w, sizes.front_power_w, sizes.rear_power_w) if p]
        aux = self.o.aux.electrical_power_w
        power = fm.battery_power_w(traction, eta, aux_power_w=aux)
        generator = sizes.generator_power_w * eta
        power = self.trace.add(
            "battery discharge power",
            "P_batt = Σ P_mech,j / η_j + P_aux − P_gen,el",
            "hevsize.sizing.formulas.battery_power_w",
            [
                ("machines' peak power", sum(traction), "W"),
                ("machine efficiency", eta, "-"),
                ("aux power", aux, "W"),
                ("generator electrical power", generator, "W"),
            ],
            max(power - generator, 0.0),
            "W",
        )
        charge = self.trace.add(
            "battery charge power (regeneration)",
            "P_chg = k_regen Σ P_mech,j η_j",
            "docs/sizing.md ('Battery')",
            [
                ("machines' peak power", sum(traction), "W"),
                ("machine efficiency", eta, "-"),
                ("regen share", self.o.regen_power_frac, "-"),
            ],
            self.o.regen_power_frac * sum(traction) * eta,
            "W",
        )
        energy = self._pick(self._energy_needs(sizes))
        return dataclasses.replace(
            sizes,
            battery_power_w=power,
            battery_charge_power_w=charge,
            battery_usable_energy_j=energy,
        )

    def _energy_needs(self, sizes: ComponentSizes) -> dict[str, float]:
        needs: dict[str, float] = {}
        target = self.t.ev_range
        if target is not None and math.isfinite(self.figures.ev_energy_j_per_m):
            distance = design_value(self.t, "ev_range", target.range_m)
            per_m = self.ev_energy_j_per_m()
            reach = range_window_frac(self.t)
            needs["EV-range usable energy"] = self.trace.add(
                "EV-range usable energy",
                "E_usable = d e_EV(m) / f_range  (e_EV from the evaluator, scaled by wheel "
                "energy; f_range the share of the window the range draws)",
                "hevsize.sizing.formulas.battery_usable_energy_j; hevsize.evaluator.evaluate; "
                "hevsize.sizing.components.range_window_frac",
                [
                    ("range", distance, DISTANCE_UNIT),
                    (f"EV consumption on {target.cycle}", per_m, "J/m"),
                    ("share of the window the range draws", reach, FRACTION_UNIT),
                ],
                float(fm.battery_usable_energy_j(distance, per_m)) / reach,
                "J",
                target="ev_range",
                predicted=distance,
                predicted_unit=DISTANCE_UNIT,
            )
        for name in ("grade_peak", "grade_sustained"):
            energy = self._grade_energy(name, sizes)
            if energy > 0.0:
                needs[f"{name.replace('_', ' ')} usable energy"] = energy
        return needs

    def _grade_energy(self, name: str, sizes: ComponentSizes) -> float:
        target = getattr(self.t, name)
        if target is None or not math.isfinite(target.duration_s):
            return 0.0
        if name == "grade_sustained" and target.engine_only and self.t.architecture.has_engine:
            return 0.0
        label = f"{name.replace('_', ' ')} power"
        wheel = (self.peak.get(label) or self.sustained.get(label) or 0.0) * self.eta()
        engine_wheel = 0.0
        if self.t.architecture.engine_drives_wheels:
            engine_wheel = sizes.engine_power_w * self.o.gearbox_efficiency_frac
        elif self.t.architecture is Architecture.series:
            engine_wheel = sizes.generator_power_w * MACHINE_PEAK_EFFICIENCY_FRAC**2 * self.eta()
        eta_el = self.o.reduction_efficiency_frac * MACHINE_PEAK_EFFICIENCY_FRAC
        assist = max(wheel - engine_wheel, 0.0) / eta_el + self.o.aux.electrical_power_w
        low, high = soc_window(self.t)
        share = st.window_share_frac(0.5 * (low + high), low, high)
        return self.trace.add(
            f"{name.replace('_', ' ')} usable energy",
            "E_usable = [(P_wheel − P_eng,wheel) / (η_red η_mot) + P_aux,el] t / share_of_window",
            "hevsize.sizing.storage.assist_energy_j, window_share_frac",
            [
                ("wheel power", wheel, "W"),
                ("engine wheel power", engine_wheel, "W"),
                ("electrical accessories", self.o.aux.electrical_power_w, "W"),
                ("duration", target.duration_s, "s"),
                ("window share", share, "-"),
            ],
            st.assist_energy_j(assist, target.duration_s) / share,
            "J",
        )

    def ev_energy_j_per_m(self) -> float:
        """EV consumption at this mass: the evaluator figure scaled by wheel energy."""
        f = self.figures
        return f.ev_energy_j_per_m * self._wheel_ratio(self.t.ev_range.cycle, f.ev_wheel_j_per_m)  # type: ignore[union-attr]

    def _wheel_ratio(self, cycle: str, reference_j_per_m: float) -> float:
        from hevsize.sizing.cycles import positive_wheel_energy_j_per_m

        return positive_wheel_energy_j_per_m(cycle, self.glider) / reference_j_per_m

    def tank(self, sizes: ComponentSizes, usable_energy_j: float) -> ComponentSizes:
        """Fuel tank: from the total range when given, else the option."""
        if not self.t.architecture.has_engine:
            return sizes
        target = self.t.total_range
        if target is None or not math.isfinite(self.figures.cs_fuel_m3_per_m):
            return dataclasses.replace(sizes, fuel_tank_m3=self.o.fuel_tank_m3)
        distance = design_value(self.t, "total_range", target.range_m)
        ev = 0.0
        if self.t.plug_in and math.isfinite(self.figures.ev_energy_j_per_m):
            # The EV range draws only the window above the CS SOC (`range_window_frac`).
            ev = range_window_frac(self.t) * usable_energy_j / self.ev_energy_j_per_m()
        per_m = self.figures.cs_fuel_m3_per_m * self._wheel_ratio(
            target.cycle, self.figures.cs_wheel_j_per_m
        )
        volume = self.trace.add(
            "fuel tank capacity",
            "V = (d_total − d_EV) v_fuel,CS",
            "hevsize.sizing.storage.fuel_tank_volume_m3; hevsize.evaluator.evaluate (CS)",
            [
                ("total range", distance, DISTANCE_UNIT),
                ("EV range", ev, DISTANCE_UNIT),
                ("CS fuel consumption", per_m, "m3/m"),
            ],
            st.fuel_tank_volume_m3(distance - ev, per_m),
            "m3",
            target="total_range",
            predicted=distance,
            predicted_unit=DISTANCE_UNIT,
        )
        return dataclasses.replace(sizes, fuel_tank_m3=volume)


def size_at_mass(
    targets: DesignTargets, test_mass_kg: float, figures: ConsumptionFigures, trace: Trace
) -> tuple[ComponentSizes, list[Infeasibility]]:
    """Analytic component sizes for a vehicle of `test_mass_kg` (the closure's map).

    For an engine-driven vehicle with an acceleration target, a first pass gives the
    engine, machines and first gear, whose combined corner speed
    (`effective_base_speed_m_per_s`) the second, traced pass uses.
    """
    base = 0.0
    if targets.acceleration is not None and targets.architecture.engine_drives_wheels:
        first, _ = _size_once(targets, test_mass_kg, figures, NullTrace(), 0.0)
        base = _combined_base_speed(targets, first)
        trace.add(
            "combined corner speed",
            "v_b = sqrt(Σ P_i v_b,i² / Σ P_i); engine v_b = P r / (T_max i_1), machine ω_b r / i",
            "hevsize.sizing.allocation.effective_base_speed_m_per_s",
            [
                ("engine power", first.engine_power_w, "W"),
                ("P2 power", first.p2_power_w, "W"),
                ("rear machine power", first.rear_power_w, "W"),
                ("first-gear overall ratio", first.gear_ratios[0] * first.final_drive_ratio, "-"),
            ],
            base,
            "m/s",
        )
    return _size_once(targets, test_mass_kg, figures, trace, base)


def _combined_base_speed(targets: DesignTargets, sizes: ComponentSizes) -> float:
    r = targets.glider.tyre_radius_m
    first = sizes.gear_ratios[0] * sizes.final_drive_ratio
    engine = build_engine(targets, sizes.engine_power_w)
    frac = machine_base_to_max_frac(targets)
    powers = [sizes.engine_power_w]
    speeds = [sizes.engine_power_w * r / (float(max(engine.max_torque_grid_n_m)) * first)]
    if sizes.p2_power_w > 0.0:
        powers.append(sizes.p2_power_w)
        speeds.append(frac * engine.max_speed_rad_per_s * r / first)
    if sizes.rear_power_w > 0.0:
        powers.append(sizes.rear_power_w)
        speeds.append(
            frac * targets.options.machine_max_speed_rad_per_s * r / sizes.rear_reduction_ratio
        )
    return al.effective_base_speed_m_per_s(tuple(powers), tuple(speeds))


def _size_once(
    targets: DesignTargets,
    test_mass_kg: float,
    figures: ConsumptionFigures,
    trace: Trace,
    base_speed_m_per_s: float,
) -> tuple[ComponentSizes, list[Infeasibility]]:
    sizer = _Sizer(targets, test_mass_kg, figures, trace, base_speed_m_per_s)
    sizer.acceleration()
    sizer.passing()
    sizer.top_speeds()
    sizer.grades()
    start = sizer.start_force_n()
    sizes = sizer.allocate(start)
    sizes = sizer.ratios(sizes, start)
    sizes = sizer.battery(sizes)
    sizes = sizer.tank(sizes, sizes.battery_usable_energy_j)
    return sizes, sizer.infeasible


def _gross_at_test_mass(glider: Glider) -> Glider:
    """The glider with its gross mass set to the test mass (a test-mass grade target)."""
    return dataclasses.replace(glider, gross_mass_kg=glider.mass_kg)
