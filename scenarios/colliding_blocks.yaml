# colliding_blocks: two elastic bodies of one phase (a block and a disk of different size and
# speed) meet in mid-air, with no gravity and no wall in reach. Within a phase the shared grid
# makes them collide; the internal forces sum to zero, so the total momentum must not change
# (docs/theory/two-phase-mpm.md#each-phase-is-its-own-body). (Bodies of two different phases would
# pass through each other here: phases meet only through the interaction schemes.)
name: colliding_blocks
description: Two elastic bodies collide far from every wall; total momentum is conserved.
domain: {size: [2.0, 1.0], cells: [64, 32]}
time: {end: 0.6, dt: auto, cfl: 0.3, output_every: 0.01}
gravity: [0.0, 0.0]
numerics: {shape: quadratic, particles_per_cell: 2, update: musl, transfer: flip, flip_ratio: 0.99}
boundaries: {left: slip, right: slip, bottom: slip, top: slip}
phases:
  - name: blocks
    material: {model: elastic, density: 1.0, bulk_modulus: 300.0, shear_modulus: 200.0}
    bodies:
      - {shape: box, min: [0.4, 0.3], max: [0.8, 0.7], velocity: [0.6, 0.1]}
      - {shape: circle, center: [1.25, 0.55], radius: 0.15, velocity: [-0.4, 0.0]}
metrics: {momentum: {}}
render: {color_by: speed, size: [768, 384], fps: 30}
