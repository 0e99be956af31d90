# earth_dam: a reservoir against a trapezoidal embankment of weak, porous Drucker-Prager soil
# (porosity 0.35, friction 30 degrees, cohesion 0.02) on a rough, impermeable foundation (the
# bottom wall: no_slip holds the soil, the water slides along it), in lab units (g = 1). The water seeps into the dry embankment (physics.md
# sections 4 to 6, the pore-pressure model), a phreatic surface forms and falls towards the
# downstream toe, the downstream face wets and, where the seepage leaves it, the face sloughs
# along a shear band (colour by plastic_strain to see it): a Teton-like failure on first filling.
# Metrics (observer embankment): the seepage front's progress along the base (front_time.25 to
# breakthrough_time) and the downstream toe's displacement; the same embankment dry stands.
name: earth_dam
description: A reservoir seeps through a weak earth embankment; its downstream face wets and sloughs.
domain: {size: [3.0, 1.0], cells: [72, 24]}
time: {end: 14.0, dt: auto, cfl: 0.3, output_every: 0.1}
gravity: [0.0, -1.0]
numerics: {shape: linear, particles_per_cell: 2, update: musl, transfer: flip, flip_ratio: 0.99}
boundaries: {left: slip, right: open, bottom: no_slip, top: open}
phases:
  - name: soil
    porosity: 0.35
    material: {model: elastoplastic, density: 2.65, bulk_modulus: 400.0, shear_modulus: 240.0,
               friction_angle: 30.0, cohesion: 0.02}
    bodies: [{shape: polygon, vertices: [[0.8, 0.0], [2.4, 0.0], [1.8, 0.6], [1.4, 0.6]]}]
  - name: water
    material: {model: fluid, density: 1.0, bulk_modulus: 400.0, viscosity: 0.0}
    bodies: [{shape: polygon, vertices: [[0.0, 0.0], [0.8, 0.0], [1.3, 0.5], [0.0, 0.5]]}]
interaction: {scheme: svf_node, hydraulic_conductivity: 0.3, porosity: 0.35}
metrics: {embankment: {phase: water, soil: soil}}
render: {color_by: phase, size: [768, 256], fps: 20}
