# undrained_column: Skempton's B in 1-D: a loaded saturated soil column with a closed top
# carries B p0 in its pore water at once and for good (B = 0.984 here; metric undrained_ratio).
# Explained in docs/theory/references.md#skemptons-b and docs/seepage-guide.md.
name: undrained_column
description: Skempton's B - a loaded saturated soil column with a closed top carries p0 in its pore water.
domain: {size: [0.125, 1.0], cells: [4, 32]}
time: {end: 0.4, dt: auto, cfl: 0.3, output_every: 0.01}
gravity: [0.0, 0.0]
numerics: {shape: gimp, particles_per_cell: 2, update: musl, transfer: flip, flip_ratio: 0.99}
boundaries: {left: slip, right: slip, bottom: slip, top: slip}
phases:
  - name: soil
    porosity: 0.4
    material: {model: elastic, density: 2.0, bulk_modulus: 60.0, shear_modulus: 30.0}
    bodies: [{shape: box, min: [0.0, 0.0], max: [0.125, 1.0]}]
    surcharge: {pressure: 1.0, ramp: 0.063}
  - name: water
    material: {model: fluid, density: 1.0, bulk_modulus: 2500.0, viscosity: 0.0}
    bodies: [{shape: box, min: [0.0, 0.0], max: [0.125, 1.0]}]
interaction: {scheme: svf_node, drag: 333.333333, volume_constraint: false}
metrics: {undrained: {phase: water, soil: soil}}
render: {color_by: pressure, size: [128, 1024], fps: 30}
