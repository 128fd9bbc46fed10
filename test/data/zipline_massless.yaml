# The default line as it was before the shipped zipline lines got their 12 mm rope: a massless
# cable (config/zipline.yaml at e8779b0). The calibration tests and bench/calibrate_coverage.py
# measured their intervals' coverage on this line; they fit its resistance, not its rope.
# Default ride: the paper's 600 m line, 80 kg rider on a 1 m pendulum, arrest device and EAD.
# Rolling friction and air drag on; the brake is free until a controller commands it. The ride
# ends at rest in the landing zone, held by the arrest device (5 kg trolley).
# This file feeds both the node (ros2 run slide_sim zipline_sim --ros-args --params-file ...)
# and the headless CLI (slide_sim simulate config/zipline.yaml).
/**:
  ros__parameters:
    # Cable and supports
    cable.span: 600.0
    cable.height_difference: 60.0
    cable.length: 603.2
    cable.axial_stiffness: 6.0e+6
    # Rider and trolley: a rider's radius of gyration about the own centre of mass is ~0.3 m
    body.mass: 80.0
    body.pendulum_length: 1.0
    body.radius_of_gyration: 0.3
    trolley.mass: 5.0
    initial.position: 1.0
    initial.angle: 0.0
    gravity: 9.81
    # Brake actuator and resistance
    brake.max_force: 3000.0
    brake.time_constant: 0.1
    resistance.rolling: 0.005
    resistance.viscous: 0.0
    resistance.drag_area: 0.5
    resistance.side_drag_area: 0.6   # m^2, to a crosswind (a rider side-on; illustrative)
    resistance.air_density: 1.2
    resistance.wind_speed: 0.0
    integrator.rtol: 1.0e-8
    # End of the line (docs/model.md, "Braking devices and the end of the line"): a zipSTOP-like
    # arrest device picks the rider up 50 m before the low point (a = 555 m), an EAD waits
    # behind its stroke, the end stop 5 m before the lower support. No controller is needed.
    cable.breaking_load: 64000.0
    devices.engagement_distance: 0.8
    arrest.enabled: true
    arrest.engage_position: 505.0
    arrest.ratio: 1.0
    arrest.peak_force: 650.0
    arrest.critical_speed: 8.0
    arrest.stroke: 55.0
    arrest.retraction_preload: 10.0
    arrest.retraction_stiffness: 1.0
    ead.enabled: true
    ead.position: 565.0
    ead.stiffness: 60.0
    ead.preload: 200.0
    ead.damping: 100.0
    ead.stroke: 25.0
    end_stop.enabled: true
    end_stop.clearance: 5.0
    end_stop.stiffness: 2.0e+5
    end_stop.damping: 0.2
    # The landing zone, 505-560 m (on the default line: the arrest device's stroke): the rider
    # must come to rest there (the trolley's mean speed over 3 s below devices.rest_speed).
    # The device ratings (arrest.rated_*, ead.rated_*) are the illustrative defaults.
    landing.start: 505.0
    landing.end: 560.0
    landing.hold_time: 3.0
    # Run control
    sim.rate: 100.0
    sim.time_mode: accelerated
    sim.time_scale: 20.0
    sim.duration: 60.0
    sim.stop_on_arrival: false
    brake.command_timeout: 0.5
    brake.on_timeout: release
    frame_id: world
