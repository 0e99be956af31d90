# vibrating_bar: the first axial mode of an elastic bar fixed at x = 0, its frequency against
# omega = (pi / 2L) sqrt(E' / rho) (docs/theory/references.md#the-vibrating-bar). GIMP converges
# under refinement (--set domain.cells=[104,4]); linear hats do not, their particles crossing
# cells (docs/verification-guide.md).
name: vibrating_bar
description: An elastic bar fixed at one end vibrates in its first mode; frequency against theory.
domain: {size: [26.0, 1.0], cells: [52, 2]}
time: {end: 30.0, dt: auto, cfl: 0.3, output_every: 0.05}
gravity: [0.0, 0.0]
numerics: {shape: gimp, particles_per_cell: 2, update: musl, transfer: flip, flip_ratio: 1.0}
boundaries: {left: no_slip, right: open, bottom: slip, top: slip}
phases:
  - name: bar
    material: {model: elastic, density: 1.0, bulk_modulus: 33.333333333333336, shear_modulus: 50.0}
    bodies: [{shape: box, min: [0.0, 0.0], max: [25.0, 0.5], velocity: ["0.1 * sin(pi * x / 50.0)", 0.0]}]
metrics: {vibrating_bar: {phase: bar}}
render: {color_by: speed, size: [1024, 64], fps: 30}
