# Paper 6.1, shorter cable (L = 602.8 m): 150 kg sliding mass, no resistance, 60 s.
# Kozar & Toric Malic (2014). The paper states neither g nor a0; g = 10 m/s^2 and a0 = 0.1 m
# reproduce its top speeds (127 vs 125 km/h), see docs/model.md "Reproduction conditions".
/**:
  ros__parameters:
    cable.span: 600.0
    cable.height_difference: 60.0
    cable.length: 602.8
    cable.axial_stiffness: 6.0e+6
    body.mass: 150.0
    body.pendulum_length: 0.0
    body.radius_of_gyration: 0.0
    trolley.mass: 0.0
    initial.position: 0.1
    initial.angle: 0.0
    gravity: 10.0
    brake.max_force: 0.0
    resistance.rolling: 0.0
    resistance.viscous: 0.0
    resistance.drag_area: 0.0
    integrator.rtol: 1.0e-8
    sim.duration: 60.0
