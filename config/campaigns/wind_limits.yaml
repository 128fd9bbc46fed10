# The wind limit of the controller-braked line: for each wind direction, the largest mean wind
# (with an IEC extreme operating gust in the braking zone) at which every rider of 40-140 kg
# passes every criterion. The operating limit an operator posts (README, "Wind limits").
name: wind_limits
description: >
  The controller-braked line (config/zipline_controlled.yaml: a 12 mm steel rope, a 3 kN
  trolley brake over the braking zone 300-515 m, an EAD at 565 m, the end stop, the landing
  zone 505-560 m) under the example brake controller the line declares, riders of 40, 90 and
  140 kg with 0.5 m^2 of frontal and 0.7 m^2 of side drag area, in a mean wind of 0 to 12 m/s
  from twelve directions (30 deg apart, in the line frame: 0 a tailwind, 90 toward +y, 180 a
  headwind). On the mean wind, the extreme operating gust of IEC 61400-1 (turbulence class B,
  its size from the mean wind) blows along the mean wind from t = 25 s for 10.5 s, over the
  braking zone (in calm air the riders reach it at 19-26 s). The line's own criteria and the
  rider's deceleration (0.6 g) judge each ride.
base: zipline_controlled
overrides:
  resistance.side_drag_area: 0.7
  wind.gust: eog
  wind.gust_time: 25.0
  wind.gust_period: 10.5
  wind.turbulence_class: B
duration: 90.0
stop_on_arrival: false
axes:
  wind.direction: {range: [0.0, 330.0, 30.0]}
  wind.speed: {range: [0.0, 12.0, 1.0]}
  body.mass: {values: [40.0, 90.0, 140.0]}
  wind.gust_direction: {same_as: wind.direction}   # the gust blows along the mean wind
criteria:
  line_criteria: {}          # the line's own: stays on the line, rider limits, EAD, at rest ...
  rider_deceleration: {}     # <= 0.6 g along the path (the closed-loop acceptance figure)
report:
  x: wind.speed
  series: wind.direction     # one line per direction: head-, cross- and tailwinds apart
  map: [wind.direction, wind.speed]
wind_limit: {speed: wind.speed, direction: wind.direction}
