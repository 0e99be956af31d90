# free_fall: an elastic block falls under gravity. With no stress gradient it moves with g t
# exactly (docs/theory/references.md#free-fall): the check that the stepper adds gravity and nothing
# else.
name: free_fall
description: An elastic block in free fall; its mean velocity follows g t until it lands.
domain: {size: [1.0, 1.0], cells: [32, 32]}
time: {end: 0.3, dt: auto, cfl: 0.3, output_every: 0.01}
gravity: [0.0, -9.81]
numerics: {shape: linear, particles_per_cell: 2, update: musl, transfer: flip, flip_ratio: 0.99}
boundaries: {left: slip, right: slip, bottom: slip, top: slip}
phases:
  - name: block
    material: {model: elastic, density: 1000.0, bulk_modulus: 1.0e6, shear_modulus: 1.0e6}
    bodies: [{shape: box, min: [0.375, 0.625], max: [0.625, 0.875], velocity: [0.5, 0.0]}]
metrics: {free_fall: {phase: block}}
render: {color_by: speed, size: [512, 512], fps: 30}
