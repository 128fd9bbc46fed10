# The wind limit of the controller-braked line: for each wind direction, the largest mean wind
# (with an IEC extreme operating gust) at which every rider passes every criterion. The
# operating limit an operator posts (docs/campaigns.md, "Wind limits").
#
# The line: config/zipline_controlled.yaml, the 600 m span as a 12 mm 6x19 IWRC steel rope
# with its own weight (0.576 kg/m) and its crosswind load (12 mm, C_d 1.2): the mean wind's
# plus the gust's peak across the line, held quasi-statically (docs/model.md, "Crosswind on a
# heavy cable"); the example brake controller the line declares over the braking zone
# 300-515 m, the EAD at 565 m, the end stop, the landing zone 505-560 m. Riders of 40, 90 and
# 140 kg (the lightest swings most and stalls first in a headwind, the heaviest hangs lowest).
#
# The wind: 0 to 14 m/s mean, from 0 (a tailwind) to 180 deg (a headwind) in 30 deg steps (the
# line is symmetric about the vertical plane of its chord, so 210-330 deg mirror 150-30), with
# the EOG of IEC 61400-1 (turbulence class B, its size from the mean wind) along the mean wind
# from t = 25 s for 10.5 s, over the braking zone.
name: wind_limits
description: >
  The controller-braked line (config/zipline_controlled.yaml: a 12 mm steel rope with its
  weight and wind load, a 3 kN trolley brake under the example controller over 300-515 m, an
  EAD at 565 m, the end stop, the landing zone 505-560 m) over uneven ground, riders of 40, 90
  and 140 kg with 0.5 m^2 of frontal and 0.7 m^2 of side drag area, in a mean wind of 0 to
  14 m/s from seven directions (30 deg apart, in the line frame: 0 a tailwind, 90 toward +y,
  180 a headwind) with an IEC extreme operating gust along it. Judged by the line's own
  criteria, the rider's deceleration, the swing and offset across the line, the feet's
  clearance to the ground and whether the rider reaches the landing zone and comes to rest in
  it.
base: zipline_controlled
overrides:
  resistance.side_drag_area: 0.7
  wind.gust: eog
  wind.gust_time: 25.0
  wind.gust_period: 10.5
  wind.turbulence_class: B
  # The ground under the line (x z, m; z from the upper support, up): a 10 m tower at A, a
  # slope with a shoulder at 280 m, the landing deck at -70.5 m under the landing zone, a 12 m
  # tower at B. In calm air the feet of the 140 kg rider clear it by 2.1 m (before the deck).
  ground.profile: '0 -10; 100 -40; 200 -52; 280 -59; 400 -71.5; 500 -70.5; 560 -70.5; 600 -72'
  body.feet_distance: 1.0            # a rider seated in a harness: centre of mass to soles
  # The limits (chosen here, illustrative: take the site's own):
  criteria.max_lateral_swing_rad: 0.35   # 20 deg across: the lanyard clear of the trolley
  criteria.max_lateral_offset_m: 6.0     # a corridor cleared 6 m either side of the chord
  criteria.min_ground_clearance_m: 1.0   # the feet 1 m above the ground, the deck included
# Long enough that a rider who reaches the landing zone comes to rest in it (calm air: within
# 49 s); a headwind rider who turns back short is stranded (reaches_landing_zone), whatever
# the ride's length. (Over 150 s the held brake lets the 90 and 140 kg riders creep out of
# the landing zone in calm air: stays_in_landing_zone.)
duration: 90.0
stop_on_arrival: false
axes:
  wind.direction: {range: [0.0, 180.0, 30.0]}
  wind.speed: {range: [0.0, 14.0, 1.0]}
  body.mass: {values: [40.0, 90.0, 140.0]}
  wind.gust_direction: {same_as: wind.direction}   # the gust blows along the mean wind
criteria:
  line_criteria: {}          # the line's own: stays on the line, rider limits, devices, landing
  rider_deceleration: {}     # <= 0.6 g along the path (the closed-loop acceptance figure)
  lateral_swing: {}          # lateral_swing_max_rad <= 0.35 (above)
  rider_lateral_offset: {}   # rider_lateral_offset_max_m <= 6 (above)
  ground_clearance: {}       # ground_clearance_min_m >= 1 (above)
  reaches_landing_zone: {}   # stranded.position_m absent: no rider turns back short
report:
  x: wind.speed
  series: wind.direction     # one line per direction: head-, cross- and tailwinds apart
  map: [wind.direction, wind.speed]
wind_limit: {speed: wind.speed, direction: wind.direction}
