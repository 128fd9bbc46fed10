# The default installation (config/zipline.yaml) with its primary brake, the arrest device,
# failed (absent): does the emergency arrest device catch every rider of 40-150 kg in head-
# and tailwinds up to 8 m/s, without an end-stop impact and within the rider's limits?
name: ead_envelope
description: >
  The arrest device of the default line has failed (arrest.fault = absent); the EAD before
  the end stop must catch every rider: no end-stop impact, the EAD's stroke within its
  travel, the rider's peak acceleration and onset rate within the limits, the rider at rest
  by the end. Riders of 40 to 150 kg with 0.5 m^2 of drag, winds from -8 to +8 m/s.
base: zipline_arrest_failed
duration: 60.0
stop_on_arrival: false
axes:
  body.mass: {range: [40.0, 150.0, 10.0]}
  resistance.wind_speed: {range: [-8.0, 8.0, 4.0]}
criteria:
  # The end stop must not be hit (end_stop_impact_speed_kmh is null when it is not reached).
  no_end_stop_impact: {figure: end_stop_impact_speed_kmh, max: 0.0, if_missing: pass,
                       source: 'issue 12: the EAD must catch a rider whose primary brake failed'}
  # The devices' own verdicts from the summary (limits: criteria.* parameters, docs/model.md).
  ead_caught: {figure: 'devices.ead.max_stroke_m', min: 0.01, if_missing: fail,
               source: 'the EAD engaged: it, not the end stop, caught the rider'}
  ead_stroke: {figure: 'criteria.ead_stroke_m.pass', min: 1, if_missing: fail,
               source: 'the EAD stroke used within its available stroke (summary criteria)'}
  rider_acceleration: {figure: rider_peak_acceleration_g, max: 2.0, if_missing: fail,
                       source: 'criteria.max_acceleration_g (docs/model.md, devices)'}
  rider_onset: {figure: rider_max_onset_rate_gps, max: 15.0, if_missing: fail,
                source: 'criteria.max_onset_rate_gps (docs/model.md, devices)'}
  comes_to_rest: {figure: rest_time_s, max: 60.0, if_missing: fail,
                  source: 'the rider is at rest before the end of the 60 s run'}
  energy_balance: {}
report:
  x: body.mass
  series: resistance.wind_speed
  map: [body.mass, resistance.wind_speed]
