# consolidation: Terzaghi's 1-D consolidation: a saturated elastic column under a ramped
# surcharge drains through its top; the pore pressure against the series solution. GIMP and
# pore_pressure_smoothing are what it needs (docs/seepage-guide.md); the theory in
# docs/theory/seepage.md and docs/theory/references.md.
name: consolidation
description: Terzaghi's consolidation - a loaded saturated soil column drains through its top.
domain: {size: [0.125, 1.25], cells: [4, 40]}
time: {end: 2.6, dt: auto, cfl: 0.3, output_every: 0.01}
gravity: [0.0, 0.0]
numerics: {shape: gimp, particles_per_cell: 2, update: musl, transfer: flip, flip_ratio: 0.99}
boundaries: {left: slip, right: slip, bottom: slip, top: open}
phases:
  - name: soil
    porosity: 0.4
    material: {model: elastic, density: 2.0, bulk_modulus: 60.0, shear_modulus: 30.0}
    bodies: [{shape: box, min: [0.0, 0.0], max: [0.125, 1.0]}]
    surcharge: {pressure: 1.0, ramp: 0.063}
  - name: water
    material: {model: fluid, density: 1.0, bulk_modulus: 2500.0, viscosity: 0.0}
    bodies: [{shape: box, min: [0.0, 0.0], max: [0.125, 1.0]}]
interaction: {scheme: svf_node, drag: 333.333333, volume_constraint: false, pore_pressure_smoothing: true}
metrics: {consolidation: {phase: water, soil: soil}}
render: {color_by: pressure, size: [128, 1280], fps: 30}
