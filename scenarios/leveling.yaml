# leveling: a stiff yield-stress fluid with a tilted free surface; on linear hats it locks and
# freezes steeper than its yield stress can hold, and --set anti_locking=true lets it level
# (docs/anti-locking.md, docs/theory/anti-locking.md). leveling_water levels either way.
name: leveling
description: A stiff yield-stress fluid with a tilted surface; it locks and freezes without anti-locking.
domain: {size: [1.0, 0.75], cells: [32, 24]}
time: {end: 12.0, dt: auto, cfl: 0.3, output_every: 0.1}
gravity: [0.0, -1.0]
numerics: {shape: linear, particles_per_cell: 2, update: musl, transfer: flip, flip_ratio: 0.95, damping: 0.5}
boundaries: {left: slip, right: slip, bottom: slip, top: open}
phases:
  - name: fluid
    material: {model: elastoplastic, density: 1.0, bulk_modulus: 4000.0, shear_modulus: 40.0,
               friction_angle: 0.0, cohesion: 0.00578}
    bodies: [{shape: polygon, vertices: [[0.0, 0.0], [1.0, 0.0], [1.0, 0.25], [0.0, 0.55]]}]
anti_locking: false
metrics: {leveling: {phase: fluid}}
render: {color_by: pressure, size: [512, 384], fps: 30}
