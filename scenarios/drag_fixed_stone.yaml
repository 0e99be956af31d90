# drag_fixed_stone: docs/theory/references.md#rigid-bodies-coupled-by-drag with beta held fixed: a
# disk of alpha inside a fixed stone falls under gravity and drag brings it to its terminal velocity
# v_inf = m g / (mu V).
name: drag_fixed_stone
description: A disk falls through a fixed stone; drag brings it to its terminal velocity.
domain: {size: [1.0, 1.0], cells: [32, 32]}
time: {end: 0.6, dt: auto, cfl: 0.3, output_every: 0.005}
gravity: [0.0, -1.0]
numerics: {shape: linear, particles_per_cell: 2, update: musl, transfer: flip, flip_ratio: 0.99}
boundaries: {left: slip, right: slip, bottom: slip, top: slip}
phases:
  - name: stone
    fixed: true
    material: {model: elastic, density: 2.0, bulk_modulus: 1.0e3, shear_modulus: 1.0e3}
    bodies: [{shape: box, min: [0.05, 0.05], max: [0.95, 0.95]}]
  - name: alpha
    material: {model: elastic, density: 1.0, bulk_modulus: 1.0e3, shear_modulus: 1.0e3}
    bodies: [{shape: circle, center: [0.5, 0.72], radius: 0.12}]
interaction: {scheme: svf_node, drag: 10.0, volume_constraint: false}
metrics: {drag_relaxation: {alpha: alpha, beta: stone}}
render: {color_by: phase, size: [512, 512], fps: 30}
