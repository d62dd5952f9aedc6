# A fully specified P2 + P4 AWD hybrid SUV: engine - clutch - P2 - 6-speed gearbox on
# the front axle, P4 e-axle on the rear, one high-voltage battery (charge-sustaining).
name: P2+P4 AWD hybrid SUV
architecture: p2_p4
fuel: gasoline_e10
glider:
  mass_kg: 2100
  gross_mass_kg: 2600
  tyre_radius_m: 0.355
  f0_n: 175.0
  f1_n_per_m_per_s: 1.10
  f2_n_per_m2_per_s2: 0.470
  wheel_inertia_kg_m2: 4.8
traction: {wheelbase_m: 2.85, cg_height_m: 0.62, front_axle_load_pct: 57, tyre_road_friction: 0.9}
engine: {map: si95, rated_power_kw: 120}
gearbox:
  ratios: [4.15, 2.37, 1.56, 1.16, 0.86, 0.69]
  final_drive: 3.70
  efficiency_pct: 97
  shift_time_s: 0.3
p2_machine: {map: pm49, peak_power_kw: 40, ratio: 1.0}
rear_axle:
  map: pm100_uqm
  peak_power_kw: 80
  max_speed_rpm: 12000
  reduction_ratio: 8.0
  efficiency_pct: 97
battery:
  cell: li7                   # high-power Li-ion reference cell (ADVISOR ESS_LI7)
  energy_kwh: 1.8
  nominal_voltage_v: 300
  soc_min_pct: 30
  soc_max_pct: 80
aux: {electrical_w: 700}
brakes: {max_rear_brake_pct: 40, regen_min_speed_kph: 5}
# Energy management of evaluate/design (their --strategy, --min-engine-on/off override it).
# ECMS is instantaneous by default; min_engine_on_s / min_engine_off_s [s] hold the engine.
energy_management: {strategy: ecms}
