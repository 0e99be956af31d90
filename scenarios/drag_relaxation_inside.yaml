# drag_relaxation_inside: docs/theory/references.md#rigid-bodies-coupled-by-drag with alpha wholly
# inside beta. There node-based SVF sums the shared volume exactly (partition of unity), so what
# error it shows is the O(dt) splitting of the nodal exchange; bang-bang still over-counts at
# alpha's edge.
name: drag_relaxation_inside
description: A disk wholly inside a block of another phase; drag relaxes their relative velocity.
domain: {size: [2.0, 1.0], cells: [64, 32]}
time: {end: 0.7, dt: auto, cfl: 0.3, output_every: 0.005}
gravity: [0.0, 0.0]
numerics: {shape: linear, particles_per_cell: 2, update: musl, transfer: flip, flip_ratio: 0.99}
boundaries: {left: slip, right: slip, bottom: slip, top: slip}
phases:
  - name: beta
    material: {model: elastic, density: 1.0, bulk_modulus: 1.0e3, shear_modulus: 1.0e3}
    bodies: [{shape: box, min: [0.27, 0.21], max: [1.73, 0.79], velocity: [-0.0353, 0.0]}]
  - name: alpha
    material: {model: elastic, density: 1.0, bulk_modulus: 1.0e3, shear_modulus: 1.0e3}
    bodies: [{shape: circle, center: [0.71, 0.5], radius: 0.14, velocity: [0.5, 0.0]}]
interaction: {scheme: svf_node, drag: 4.0, volume_constraint: false}
metrics: {drag_relaxation: {alpha: alpha, beta: beta}}
render: {color_by: phase, size: [768, 384], fps: 30}
