# The paper's 600 m line (Kozar & Toric Malic 2014, 6.1, L = 603.2 m) over riders of 40-150 kg
# in head- and tailwinds up to 8 m/s: how fast does each arrive at the lower support?
# The paper's line has no brake: this is the envelope a brake system must be sized for.
name: paper_envelope
description: >
  The paper's 600 m line (L = 603.2 m, g = 10 m/s^2) without a brake, riders of 40 to 150 kg
  with 0.5 m^2 of drag area, winds from 8 m/s headwind (-8) to 8 m/s tailwind (+8).
  Arrival speed at the lower support against the limits for brake systems.
base: paper_long_mass
overrides:
  # A seated rider's drag area Cd*A, about 0.5 m^2 (the closed-loop tests' figure); the paper
  # has no air resistance, so without it the wind would not act.
  resistance.drag_area: 0.5
duration: 60.0
stop_on_arrival: true
axes:
  body.mass: {range: [40.0, 150.0, 10.0]}
  resistance.wind_speed: {range: [-8.0, 8.0, 2.0]}
criteria:
  reaches_platform: {}          # a rider who stops short must be retrieved
  arrival_speed: {}             # <= 24 km/h into an active brake (ACCT advisory)
  arrival_speed_unbraked: {}    # <= 10 km/h with no brake system at all (ACCT, ASTM F2959)
  energy_balance: {}            # numerical validity of every case
report:
  x: body.mass
  series: resistance.wind_speed
  map: [body.mass, resistance.wind_speed]
# Temperature (cable.temperature) needs the catenary branch: add it as an axis once merged.
