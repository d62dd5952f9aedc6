"""Test vehicles of every architecture sharing one glider and engine (built in Python)."""

from __future__ import annotations

from functools import cache

from hevsize.components.battery import load_cell, size_pack
from hevsize.components.engine import load_engine
from hevsize.components.motor import load_motor
from hevsize.components.transmission import Gearbox, Reduction
from hevsize.roadload import Glider
from hevsize.vehicle import Architecture, ElectricAxle, Vehicle

GLIDER = Glider(
    mass_kg=1600.0,
    tyre_radius_m=0.31,
    crr=0.009,
    cd=0.30,
    frontal_area_m2=2.3,
    rotating_mass_kg=50.0,
)
GEARBOX = Gearbox(
    gear_ratios=(3.6, 2.1, 1.4, 1.0, 0.8, 0.65), final_drive_ratio=3.9, efficiency_frac=0.96
)


def engine(power_w: float = 110e3):  # type: ignore[no-untyped-def]
    return load_engine("si95").scaled(power_w)


def motor(power_w: float):  # type: ignore[no-untyped-def]
    return load_motor("pm49").scaled(power_w)


def eaxle(power_w: float, ratio: float = 7.5) -> ElectricAxle:
    return ElectricAxle(motor(power_w), Reduction(ratio=ratio))


def hybrid_pack(energy_j: float = 1.5 * 3.6e6, voltage_v: float = 300.0):  # type: ignore[no-untyped-def]
    return size_pack(load_cell("li7"), energy_j, voltage_v, soc_min_frac=0.3, soc_max_frac=0.8)


def ev_pack(energy_j: float = 60 * 3.6e6):  # type: ignore[no-untyped-def]
    return size_pack(load_cell("li7"), energy_j, 350.0, soc_min_frac=0.1, soc_max_frac=0.95)


def p2_p4_design(name: str, engine_w: float, p2_w: float, rear_w: float) -> Vehicle:
    """A P2 + P4 design of the test glider with the given engine, P2 and rear e-axle
    ratings [W] (batch tests and the benchmark)."""
    return Vehicle(
        name=name,
        architecture=Architecture.p2_p4,
        glider=GLIDER,
        engine=engine(engine_w),
        gearbox=GEARBOX,
        p2_motor=motor(p2_w),
        rear_axle=eaxle(rear_w),
        battery=hybrid_pack(),
    )


@cache
def vehicle(arch: str) -> Vehicle:
    """One vehicle per architecture name (plus 'phev' and 'mild48', 'bev2')."""
    e, g = engine(), GEARBOX
    table = {
        "conventional": dict(architecture=Architecture.conventional, engine=e, gearbox=g),
        "bev": dict(architecture=Architecture.bev, rear_axle=eaxle(150e3), battery=ev_pack()),
        "bev2": dict(
            architecture=Architecture.bev,
            front_axle=eaxle(80e3),
            rear_axle=eaxle(120e3),
            battery=ev_pack(),
        ),
        "p2": dict(
            architecture=Architecture.p2,
            engine=e,
            gearbox=g,
            p2_motor=motor(30e3),
            battery=hybrid_pack(),
        ),
        "mild48": dict(
            architecture=Architecture.p2,
            engine=e,
            gearbox=g,
            p2_motor=motor(12e3),
            battery=hybrid_pack(0.5 * 3.6e6, 48.0),
        ),
        "p4": dict(
            architecture=Architecture.p4,
            engine=e,
            gearbox=g,
            rear_axle=eaxle(40e3),
            battery=hybrid_pack(),
        ),
        "p2_p4": dict(
            architecture=Architecture.p2_p4,
            engine=e,
            gearbox=g,
            p2_motor=motor(25e3),
            rear_axle=eaxle(50e3),
            battery=hybrid_pack(),
        ),
        "phev": dict(
            architecture=Architecture.p2_p4,
            engine=e,
            gearbox=g,
            p2_motor=motor(40e3),
            rear_axle=eaxle(80e3),
            battery=ev_pack(12 * 3.6e6),
            plug_in=True,
        ),
        "series": dict(
            architecture=Architecture.series,
            engine=engine(80e3),
            generator=motor(70e3),
            generator_ratio=1.5,
            rear_axle=eaxle(130e3),
            battery=hybrid_pack(4.0 * 3.6e6),
        ),
    }
    return Vehicle(name=arch, glider=GLIDER, **table[arch])  # type: ignore[arg-type]


ARCHITECTURES = ("conventional", "bev", "bev2", "p2", "mild48", "p4", "p2_p4", "phev", "series")
