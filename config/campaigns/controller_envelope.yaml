# The example brake controller (slide_sim.control.braking_curve) over the paper's envelope:
# riders of 40-150 kg, winds of +-8 m/s, a 3 kN brake with 0.1 s lag, run in-process.
name: controller_envelope
description: >
  The paper's 600 m line with a 3 kN trolley brake (0.1 s lag) under the example brake
  controller (braking curve from 300 m down to 2.5 m/s at the lower support, 600 m), riders of
  40 to 150 kg
  with 0.5 m^2 of drag area in winds from -8 to +8 m/s. The controller weighs the rider in
  (rider.mass = body.mass) and knows g.
base: paper_long_mass
overrides:
  resistance.drag_area: 0.5
  brake.max_force: 3000.0
  brake.time_constant: 0.1
duration: 90.0
stop_on_arrival: true
axes:
  body.mass: {range: [40.0, 150.0, 10.0]}
  resistance.wind_speed: {range: [-8.0, 8.0, 2.0]}
controller:
  callable: slide_sim.control.braking_curve:for_ride
  settings:
    zone.start: 300.0
    # The line rises to the lower support: a rider braked to 2 m/s by 555 m (the node's
    # defaults) stops short in the sag. Aim at the support itself, a little faster.
    zone.stop: 600.0
    zone.margin: 0.0
    target.arrival_speed: 2.5
criteria:
  reaches_platform: {}          # a rider who stops short must be retrieved
  arrival_speed_unbraked: {}    # <= 10 km/h at the platform (ACCT, ASTM F2959)
  rider_deceleration: {}        # <= 0.6 g (the closed-loop acceptance figure)
  energy_balance: {}
report:
  x: body.mass
  series: resistance.wind_speed
  map: [body.mass, resistance.wind_speed]
