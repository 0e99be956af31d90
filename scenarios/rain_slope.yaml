# rain_slope: rain falls on a slope of weak, porous Drucker-Prager soil, soaks in, the water
# table rises and the face slides out over the toe; the same slope without rain stands. The
# slope settles alone before t = 0 (initial.geostatic). Explained in docs/showcase.md and
# docs/theory/seepage.md.
name: rain_slope
description: Rain falls on a soil slope, soaks in, and the slope slides.
domain: {size: [3.0, 1.25], cells: [72, 30]}
time: {end: 16.0, dt: auto, cfl: 0.3, output_every: 0.1}
gravity: [0.0, -1.0]
numerics: {shape: linear, particles_per_cell: 2, update: musl, transfer: flip, flip_ratio: 0.99}
boundaries: {left: slip, right: open, bottom: no_slip, top: open}
phases:
  - name: soil
    porosity: 0.35
    material: {model: elastoplastic, density: 2.65, bulk_modulus: 400.0, shear_modulus: 240.0,
               friction_angle: 30.0, cohesion: 0.01}
    bodies: [{shape: polygon, vertices: [[0.0, 0.0], [3.0, 0.0], [3.0, 0.15], [2.1, 0.15], [1.0, 0.7], [0.0, 0.7]]}]
  - name: rain
    material: {model: fluid, density: 1.0, bulk_modulus: 400.0, viscosity: 0.0}
    bodies: [{shape: box, min: [0.0, 0.85], max: [3.0, 0.87], velocity: [0.0, -0.3]}]
    emit: {every: 1.0, end: 16.0}
interaction: {scheme: svf_node, hydraulic_conductivity: 0.05, porosity: 0.35}
initial: {geostatic: {phases: [soil], duration: 2.0, damping: 5.0, ramp: 0.5}}
metrics: {infiltration: {phase: rain, soil: soil}}
render: {color_by: phase, size: [768, 320], fps: 20}
