# A controller-braked line: the paper's 600 m line with an active trolley brake (3 kN, 0.1 s lag)
# that a brake controller commands over the braking zone 300-515 m (the example controller,
# slide_sim/control/braking_curve.py, declared below as control.controller), an EAD behind
# the zone that catches a rider whose brake failed, the end stop 5 m before the lower support,
# and the landing zone where the rider must come to rest. No passive arrest device: without a
# controller the EAD and the end stop are all there is (slide_sim simulate zipline_controlled
# --controller none shows it). Used by closed_loop.launch.py, the README's harness example and
# the controller_envelope campaign.
# This file feeds both the node (ros2 run slide_sim zipline_sim --ros-args --params-file ...)
# and the headless CLI (slide_sim simulate config/zipline_controlled.yaml).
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
    # End of the line (docs/model.md, "Braking devices and the end of the line"): the braking
    # zone ends at 515 m (the controller's zone.stop), the EAD waits at 565 m, the end stop 5 m
    # before the lower support; the rider must be at rest between 505 and 560 m.
    devices.engagement_distance: 0.8
    ead.enabled: true
    ead.position: 565.0
    ead.stiffness: 60.0
    ead.preload: 200.0
    ead.damping: 100.0
    ead.stroke: 25.0
    # An EAD rated for the whole envelope this line is signed off for, 20-150 kg (illustrative).
    ead.rated_mass_max: 150.0
    end_stop.enabled: true
    end_stop.clearance: 5.0
    end_stop.stiffness: 2.0e+5
    end_stop.damping: 0.2
    landing.start: 505.0
    landing.end: 560.0
    landing.hold_time: 3.0
    # The line's brake controller: the example braking curve (slide_sim/control/braking_curve.py),
    # run in-process by slide_sim simulate, campaign and calibrate; --controller none rides it
    # uncontrolled (the EAD and the end stop are all there is). On the heavy rope the loaded
    # low point lies at 520-555 m (150-40 kg): past it the rope climbs, and a rider braked to
    # 2 m/s at 555 m (the defaults) stops uphill of it and rolls back 39 m. So the curve ends
    # at 515 m (2 m/s at 510 m), before every rider's low point, and the held brake keeps
    # 1.5 m/s^2 at rest (the default 0.8 lets a 90-150 kg rider held at 530 m creep back out
    # of the landing zone within 90 s; at 2.0 a 40 kg rider in a tailwind gust stops at
    # 15.6 g/s, over the 15 g/s onset limit; 1.5 gives 13 g/s).
    control.controller: example
    control.settings: zone.stop=515 hold.deceleration=1.5
    # Run control
    sim.rate: 100.0
    sim.time_mode: accelerated
    sim.time_scale: 20.0
    sim.duration: 60.0
    sim.stop_on_arrival: false
    brake.command_timeout: 0.5
    brake.on_timeout: release
    frame_id: world
