# stone_static: water at rest in and over a fixed porous stone; the pore pressure is hydrostatic
# and the pores exactly full (docs/theory/seepage.md#the-pore-pressure). --set
# interaction.pore_pressure=false (the naive model) over-fills the stone.
name: stone_static
description: Water at rest in and over a fixed porous stone; the pore pressure is hydrostatic.
domain: {size: [0.5, 1.0], cells: [16, 32]}
time: {end: 3.0, dt: auto, cfl: 0.3, output_every: 0.05}
gravity: [0.0, -1.0]
numerics: {shape: linear, particles_per_cell: 2, update: musl, transfer: flip, flip_ratio: 0.95, damping: 2.0}
boundaries: {left: slip, right: slip, bottom: slip, top: open}
phases:
  - name: stone
    fixed: true
    porosity: 0.4
    material: {model: elastic, density: 2.65, bulk_modulus: 1.0e4, shear_modulus: 1.0e4}
    bodies: [{shape: box, min: [0.0, 0.0], max: [0.5, 0.25]}]
  - name: water
    material: {model: fluid, density: 1.0, bulk_modulus: 676.0, viscosity: 0.0}
    bodies: [{shape: box, min: [0.0, 0.0], max: [0.5, 0.75]}]
interaction: {scheme: svf_node, hydraulic_conductivity: 0.05, porosity: 0.4}
metrics: {pore_pressure: {phase: water, stone: stone}, saturation: {}}
render: {color_by: pressure, size: [256, 512], fps: 30}
