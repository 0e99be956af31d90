# cantilever: a nearly incompressible elastic beam (E = 1e4, nu = 0.49, plane strain; L = 1,
# 4 cells thick) clamped by a no-slip left wall sags under its own weight, damped to rest
# (docs/theory/anti-locking.md). Linear hats lock: the beam is too stiff (tip_deflection_ratio, the
# deflection over the Timoshenko value, well below 1; tip_deflection_ratio_eb: over Euler-Bernoulli
# alone). --set anti_locking=true averages the
# volumetric strain per cell (anti_locking_method: cell) or projects it through the nodes (jbar)
# and the beam bends as it should. K = E / (3 (1 - 2 nu)), G = E / (2 (1 + nu)).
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
