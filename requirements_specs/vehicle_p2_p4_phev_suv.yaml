# The plug-in variant of the P2 + P4 AWD hybrid SUV: same powertrain with an 18 kWh
# NMC pack; charge-depleting, then charge-sustaining operation.
# A *blended* plug-in: lgm50 is an energy cell rated 7.3 A continuous discharge, 3.4 A
# charge (LG Chem product specification), so this 97s10p pack gives about 25 kW and takes
# about 11-13 kW, far less than its 40 + 80 kW machines. The engine joins above that even
# while depleting (at t = 26 s on UDDS; 81 s of engine-on reason `demand` in the first
# repetition) and braking recovers less. A power cell, or more strings, makes it an
# all-electric-range plug-in.
name: P2+P4 AWD plug-in hybrid SUV
architecture: p2_p4
plug_in: true
fuel: gasoline_e10
glider:
  mass_kg: 2250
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
  cell: lgm50                 # NMC811 21700 cell
  energy_kwh: 18
  nominal_voltage_v: 350
  soc_min_pct: 10
  soc_max_pct: 95
aux: {electrical_w: 700}
brakes: {max_rear_brake_pct: 40, regen_min_speed_kph: 5}
