# A real installation: the paper's 600 m line as a 12 mm steel rope (0.55 kg/m), installed by sag at 20 degC.
# Issue 13 / docs/model.md "Cable with weight": the rigger sets 15 m of unloaded mid-span sag below
# the chord (2.5 % of the span) at 20 degC; slide_sim solves the unstretched length from it.
# 12 mm 6x19 IWRC rope: about 0.55 kg/m, metallic area ~60 mm^2, rope modulus ~100 GPa -> EA ~ 6 MN.
/**:
  ros__parameters:
    # Cable and supports
    cable.span: 600.0
    cable.height_difference: 60.0
    cable.axial_stiffness: 6.0e+6
    cable.mass_per_length: 0.55
    cable.install_sag: 15.0
    cable.reference_temperature: 20.0
    cable.temperature: 20.0
    cable.thermal_expansion: 1.2e-5
    # Rider and trolley, as in zipline.yaml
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
    resistance.air_density: 1.2
    resistance.wind_speed: 0.0
    integrator.rtol: 1.0e-8
    # Run control
    sim.rate: 100.0
    sim.time_mode: accelerated
    sim.time_scale: 20.0
    sim.duration: 60.0
    sim.stop_on_arrival: false
    brake.command_timeout: 0.5
    brake.on_timeout: release
    frame_id: world
