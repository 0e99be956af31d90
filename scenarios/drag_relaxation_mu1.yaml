# drag_relaxation_mu1: drag_relaxation's strip with mu = 1: a disk across a strip of another
# phase, drag relaxing them to one velocity against the rigid-body solution
# (docs/theory/references.md#rigid-bodies-coupled-by-drag, docs/schemes.md).
name: drag_relaxation_mu1
description: The strip layout of drag_relaxation with mu = 1, as in the seed.
domain: {size: [2.0, 1.0], cells: [64, 32]}
time: {end: 3.12, dt: auto, cfl: 0.3, output_every: 0.005}
gravity: [0.0, 0.0]
numerics: {shape: linear, particles_per_cell: 2, update: musl, transfer: flip, flip_ratio: 0.99}
boundaries: {left: slip, right: slip, bottom: slip, top: slip}
phases:
  - name: beta
    material: {model: elastic, density: 1.0, bulk_modulus: 1.0e3, shear_modulus: 1.0e3}
    bodies: [{shape: box, min: [0.27, 0.41], max: [1.73, 0.59], velocity: [-0.1117, 0.0]}]
  - name: alpha
    material: {model: elastic, density: 1.0, bulk_modulus: 1.0e3, shear_modulus: 1.0e3}
    bodies: [{shape: circle, center: [0.71, 0.5], radius: 0.14, velocity: [0.5, 0.0]}]
interaction: {scheme: svf_node, drag: 1.0, volume_constraint: false}
metrics: {drag_relaxation: {alpha: alpha, beta: beta}}
render: {color_by: phase, size: [768, 384], fps: 30}
