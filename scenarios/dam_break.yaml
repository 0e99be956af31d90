# dam_break: a water column of width a = 1 and height 2a collapses; its surge front against
# Martin and Moyce (1952) at one frozen gate lag (docs/theory/references.md#the-dam-break), and
# its pressure noise (pressure_scatter.water, docs/pressure-metrics.md).
name: dam_break
description: A water column collapses; its surge front against Martin and Moyce's experiment.
domain: {size: [4.0, 2.5], cells: [64, 40]}
time: {end: 0.6, dt: auto, cfl: 0.3, output_every: 0.01}
gravity: [0.0, -9.81]
numerics: {shape: linear, particles_per_cell: 2, update: musl, transfer: flip, flip_ratio: 0.99}
boundaries: {left: slip, right: slip, bottom: slip, top: open}
phases:
  - name: water
    material: {model: fluid, density: 1000.0, bulk_modulus: 2.0e6, viscosity: 0.001}
    bodies: [{shape: box, min: [0.0, 0.0], max: [1.0, 2.0]}]
metrics: {surge_front: {phase: water}, pressure_scatter: {phase: water, window: [0.33, 0.6]}}
render: {color_by: speed, size: [768, 480], fps: 30}
