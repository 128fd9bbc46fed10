# The minimum safe dispatch interval of the default line, and its throughput: two riders sent
# down config/zipline.yaml one interval apart, over the envelope of rider order (light after
# heavy, heavy after light, and two alike) and wind (a tailwind and a headwind), judged by the
# line's dispatch criteria: the trolleys never touch and never come closer than 5 m (beyond
# the 1 m bumper distance). docs/design.md, "Several riders on one line"; docs/model.md, "Several
# riders on one line".
#
# What sets the interval: a heavy rider behind a light one rides faster (its drag is a smaller
# share of its weight) and catches up on the line; and the first rider holds the landing until
# the staff unclip it (dispatch.unload_time_s = 30 s after it reached the landing zone), so the
# next one must not arrive before. The minimum safe interval is the smallest of the grid from
# which every interval at and above it passes in every case; one rider per interval is
# 3600 / interval riders an hour (summary.json: dispatch).
#
# The riders of 50 and 110 kg in 2 m/s: in a stronger headwind the 40 kg rider of the shipped
# line stops short of the landing zone alone (stranded: the next one always reaches it, and no
# interval is safe); take the site's own envelope.
name: dispatch
description: >
  Two riders on the default line (config/zipline.yaml: the 12 mm steel rope with its weight,
  the arrest device, EAD and end stop, the landing zone 505-560 m) sent 10 to 70 s apart, of
  50 or 110 kg each (light after heavy, heavy after light, two alike), in a 2 m/s tailwind or
  headwind. Judged by whether the trolleys touch (no_collision) and how close they come
  (gap: at least 5 m beyond the bumper distance); the report gives the minimum safe interval
  over the envelope and the throughput in riders per hour.
base: zipline
overrides:
  dispatch.count: 2
  wind.speed: 2.0
# The last rider leaves at most 70 s after the first and reaches the landing zone within
# about 45 s.
duration: 140.0
stop_on_arrival: false
axes:
  dispatch.interval_s: {values: [10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0]}
  dispatch.masses[0]: {values: [50.0, 110.0]}
  dispatch.masses[1]: {values: [50.0, 110.0]}
  wind.direction: {values: [0.0, 180.0]}      # 0: a tailwind, 180: a headwind
criteria:
  no_collision: {}                                 # collision_count <= 0
  gap: {figure: min_gap_m, min: 5.0, if_missing: pass}
report:
  x: dispatch.interval_s
  series: wind.direction
  map: [dispatch.interval_s, 'dispatch.masses[1]']
