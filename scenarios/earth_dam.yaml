# earth_dam: a reservoir seeps into a weak, porous Drucker-Prager embankment on a rough,
# impermeable base; the downstream face wets and sloughs along a shear band (colour by
# plastic_strain). The soil settles alone before t = 0 (initial.geostatic); the water is seeded
# 4 x 4 a cell. Explained in docs/showcase.md and docs/theory/seepage.md.
name: earth_dam
description: A reservoir seeps through a weak earth embankment; its downstream face wets and sloughs. Its water moves faster than Darcy alone allows, so inertia matters (sandbox validate says how much).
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
    particles_per_cell: 4
    material: {model: fluid, density: 1.0, bulk_modulus: 400.0, viscosity: 0.0}
    bodies: [{shape: polygon, vertices: [[0.0, 0.0], [0.8, 0.0], [1.3, 0.5], [0.0, 0.5]]}]
interaction: {scheme: svf_node, hydraulic_conductivity: 0.3, porosity: 0.35}
initial: {geostatic: {phases: [soil], duration: 2.0, damping: 5.0, ramp: 0.5}}
metrics: {embankment: {phase: water, soil: soil}, pressure_scatter: {phase: water}}
render: {color_by: phase, size: [768, 256], fps: 20}
