# leveling_water: the box of `leveling` with a pure pressure fluid (no shear part, no yield
# stress, c = 100 sqrt(g H)). It levels with anti-locking off as well as on: a fluid with no
# shear stiffness has no locked modes to release (docs/theory/anti-locking.md).
name: leveling_water
description: A pure pressure fluid with a tilted surface levels, anti-locking or not.
domain: {size: [1.0, 0.75], cells: [32, 24]}
time: {end: 12.0, dt: auto, cfl: 0.3, output_every: 0.1}
gravity: [0.0, -1.0]
numerics: {shape: linear, particles_per_cell: 2, update: musl, transfer: flip, flip_ratio: 0.95, damping: 0.5}
boundaries: {left: slip, right: slip, bottom: slip, top: open}
phases:
  - name: water
    material: {model: fluid, density: 1.0, bulk_modulus: 4000.0, viscosity: 0.0}
    bodies: [{shape: polygon, vertices: [[0.0, 0.0], [1.0, 0.0], [1.0, 0.25], [0.0, 0.55]]}]
anti_locking: false
metrics: {leveling: {phase: water}}
render: {color_by: pressure, size: [512, 384], fps: 30}
