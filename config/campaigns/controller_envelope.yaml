# The example brake controller (slide_sim.control.braking_curve) on the controller-braked line
# (config/zipline_controlled.yaml) over riders of 40-150 kg and winds of +-8 m/s, in-process:
# the line's own controller (control.controller and control.settings), no controller: section.
name: controller_envelope
description: >
  The controller-braked line (config/zipline_controlled.yaml: a 3 kN trolley brake with 0.1 s
  lag over the braking zone 300-515 m, an EAD at 565 m, the end stop, the landing zone 505-560
  m, a 12 mm steel rope) under the example brake controller the line declares (the braking
  curve to 2 m/s at 510 m, then braking to a stop and holding), riders of 40 to 150 kg with
  0.5 m^2 of drag area in winds from -8 to +8 m/s. The controller weighs the rider in
  (rider.mass = body.mass + trolley.mass) and knows g.
base: zipline_controlled
duration: 90.0
stop_on_arrival: false
axes:
  body.mass: {range: [40.0, 150.0, 10.0]}
  resistance.wind_speed: {range: [-8.0, 8.0, 2.0]}
criteria:
  line_criteria: {}          # the line's own: stays on the line, rider limits, EAD, at rest ...
  rider_deceleration: {}     # <= 0.6 g along the path (the closed-loop acceptance figure)
report:
  x: body.mass
  series: resistance.wind_speed
  map: [body.mass, resistance.wind_speed]
