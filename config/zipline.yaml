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
    # The rope: 12 mm 6x19-class steel wire rope with a steel core (IWRC), wire grade 1960, with
    # the ISO 2408 / EN 12385-4 factors of that class: minimum breaking force K d^2 R0 with
    # K = 0.356: 100.5 kN; nominal mass W d^2 with W = 0.400 kg/(100 m mm^2): 0.576 kg/m;
    # EA ~6.9 MN (~105 GPa on 65.6 mm^2 of metal), as in config/real_12mm_rope.yaml. A lighter
    # class for scale: API 9A table C.1, 12 mm 6x7 fibre core: 0.497 kg/m, 93.7 kN at 1960.
    # Check against the rope's certificate. Installed with 3.5 % of the span (21 m) of unloaded
    # mid-span sag; the massless line's 603.2 m of rope would take the 150 kg rider's safety
    # factor to 4.8 and leave the 80 kg rider short of rest in the landing zone.
    cable.axial_stiffness: 6.9e+6
    cable.mass_per_length: 0.576
    cable.diameter: 0.012         # m: the crosswind's load on the rope (C_d 1.2)
    cable.breaking_load: 100500.0
    cable.install_sag_ratio: 0.035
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
    # arrest device picks the rider up at 505 m, before the loaded path's low point, an EAD
    # waits behind its stroke, the end stop 5 m before the lower support. No controller is needed.
    devices.engagement_distance: 1.5
    arrest.enabled: true
    arrest.engage_position: 505.0
    # On the heavy rope the loaded path's low point lies at 520-555 m (150-40 kg), inside the
    # arrest stroke; a 1.5:1 reduction line (the brake runs 1.5 times faster than the trolley,
    # the trolley feels 1.5 times its force) brings an 80 kg rider to rest in it.
    arrest.ratio: 1.5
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
    sim.duration: 90.0
    sim.stop_on_arrival: false
    brake.command_timeout: 0.5
    brake.on_timeout: release
    frame_id: world
