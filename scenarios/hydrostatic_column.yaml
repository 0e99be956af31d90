# hydrostatic_column: a water column on a no-slip floor between slip walls settles (damped) to
# p(z) = rho g (H - z) (docs/theory/references.md#the-hydrostatic-column). The floor is no-slip
# for the water too, named per phase: on a slip floor a jittered column sloshes.
name: hydrostatic_column
description: A damped water column settles to the hydrostatic pressure rho g (H - z).
domain: {size: [0.5, 1.25], cells: [8, 20]}
time: {end: 1.5, dt: auto, cfl: 0.3, output_every: 0.05}
gravity: [0.0, -9.81]
numerics: {shape: linear, particles_per_cell: 2, update: musl, transfer: flip, flip_ratio: 0.99, damping: 10.0}
boundaries: {left: slip, right: slip, bottom: {water: no_slip}, top: open}
phases:
  - name: water
    material: {model: fluid, density: 1000.0, bulk_modulus: 1.0e6, viscosity: 0.0}
    bodies: [{shape: box, min: [0.0, 0.0], max: [0.5, 1.0]}]
metrics: {hydrostatic: {phase: water}}
render: {color_by: pressure, size: [256, 640], fps: 30}
