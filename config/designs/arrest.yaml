# Where to put the default line's arrest device, how long a stroke, how strong and how soft a
# brake, and where the EAD waits, so that every rider of 40-150 kg comes to rest in the landing
# zone (505-560 m) within the rider's and the device's limits, at the least stroke used and the
# least load on the device's anchorage and on the lower support. slide_sim design arrest --out DIR; docs/design.md.
name: arrest
description: >
  The default line (config/zipline.yaml) with its arrest device and EAD: riders of 40 to 150 kg
  in winds from a 2 m/s headwind to a 4 m/s tailwind. Headwinds beyond 2 m/s strand the
  lightest rider short of the landing zone whatever the devices, and tailwinds beyond 4 m/s
  take the riders past 2 g or the device's rating in every design searched (docs/design.md).
base: zipline
overrides:
  # The default line's arrest rating (15 m/s, 54 km/h) is an illustrative placeholder below
  # what its own 100-150 kg riders reach at any arrest position from 350 m on (67-99 km/h):
  # this spec names a device rated for 25 m/s (90 km/h). Set your device's.
  arrest.rated_entry_speed: 25.0
variables:                         # [low, high, step]
  arrest.engage_position: [470.0, 520.0, 0.5]     # m along the span; the line's is 505
  arrest.stroke: [30.0, 90.0, 0.5]                # m; 55
  arrest.peak_force: [300.0, 2000.0, 10.0]        # N; 650
  # The speed at which the eddy-current force peaks (8 m/s on the line): without it as a
  # variable no design of the other four passes the envelope (docs/design.md).
  arrest.critical_speed: [1.0, 12.0, 0.1]         # m/s
  ead.position: [540.0, 590.0, 0.5]               # m; 565
envelope:
  duration: 120.0                  # s: the heavy riders' rest comes after 40-80 s
  axes:
    body.mass: {values: [40.0, 60.0, 80.0, 100.0, 125.0, 150.0]}
    resistance.wind_speed: {values: [-2.0, 0.0, 2.0, 4.0]}
constraints:
  # The rider's peak deceleration, at the rider limit criteria.max_acceleration_g (2 g): the
  # library's 0.6 g for rider_deceleration is a controlled brake's acceptance figure.
  rider_deceleration: {max: 2.0, source: 'criteria.max_acceleration_g (2 g), the rider limit'}
  comes_to_rest_in_landing_zone: {}
  end_stop_impact: {}
  arrest_entry_speed: {}
objectives:
  # The stroke the arrest uses, and the peak force it puts on its anchorage: the trade-off of
  # the device (a stronger brake stops in less stroke).
  stroke_used: {figure: devices.arrest.max_stroke_m, fold: max}
  arrest_anchor_load: {figure: devices.arrest.peak_force_n, fold: max}
  # The peak load on the lower support, which carries the cable's pull and the devices'
  # reaction (mount lower_support). It comes from the cable under the heaviest rider, the same
  # for every design that catches the riders (docs/design.md); kept to show it.
  peak_anchor_load: {figure: structure_b_peak_load_n, fold: max}
# 16 designs x 16 generations x 24 cases = 6 144 rides of 120 s (docs/design.md: the time).
search: {population: 16, generations: 16, seed: 1}
choose: balanced
