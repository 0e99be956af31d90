# cantilever: a nearly incompressible elastic beam (nu = 0.49) clamped at its left end sags
# under its own weight; linear hats lock it, and --set anti_locking=true lets it bend to
# Timoshenko's deflection (docs/anti-locking.md, docs/theory/anti-locking.md).
name: cantilever
description: A nearly incompressible beam sags under gravity; without anti-locking it locks.
domain: {size: [1.25, 0.5], cells: [40, 16]}
time: {end: 1.5, dt: auto, cfl: 0.3, output_every: 0.05}
gravity: [0.0, -1.0]
numerics: {shape: linear, particles_per_cell: 2, update: musl, transfer: flip, flip_ratio: 0.95, damping: 20.0}
boundaries: {left: no_slip, right: slip, bottom: slip, top: slip}
phases:
  - name: beam
    material: {model: elastic, density: 1.0, bulk_modulus: 166666.667, shear_modulus: 3355.7047}
    bodies: [{shape: box, min: [0.0, 0.25], max: [1.0, 0.375]}]
anti_locking: false
metrics: {cantilever: {phase: beam}}
render: {color_by: pressure, size: [640, 256], fps: 30}
