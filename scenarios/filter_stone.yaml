# filter_stone: water wets a dry fixed porous stone, seeps through it and drains at Darcy's rate;
# colour by pressure to see the seepage field, banded with anti-locking off and smooth on
# (docs/anti-locking.md, docs/pressure-metrics.md, docs/theory/seepage.md).
name: filter_stone
description: Water seeps into a dry porous stone and drains through it at Darcy's rate.
domain: {size: [1.0, 1.0], cells: [32, 32]}
time: {end: 4.0, dt: auto, cfl: 0.3, output_every: 0.05}
gravity: [0.0, -1.0]
numerics: {shape: linear, particles_per_cell: 2, update: musl, transfer: flip, flip_ratio: 0.99}
boundaries: {left: slip, right: slip, bottom: open, top: open}
phases:
  - name: stone
    fixed: true
    porosity: 0.4
    material: {model: elastic, density: 2.65, bulk_modulus: 1.0e4, shear_modulus: 1.0e4}
    bodies: [{shape: box, min: [0.0, 0.0], max: [1.0, 0.25]}]
  - name: water
    # 4 x 4 particles a cell (the stone keeps numerics' 2 x 2): water entering the stone spreads
    # by 1/n, and at 2 x 2 it stood 0.8 a cell and direction there, too few to resolve its flow
    # (the tension cut-off then banked expansion in full pores; docs/seepage-guide.md, "Partly filled pores")
    particles_per_cell: 4
    material: {model: fluid, density: 1.0, bulk_modulus: 676.0, viscosity: 0.0}
    bodies: [{shape: box, min: [0.0, 0.25], max: [1.0, 0.75]}]
interaction: {scheme: svf_node, hydraulic_conductivity: 0.05, porosity: 0.4}
metrics: {darcy: {phase: water, stone: stone}, saturation: {}, filter: {phase: water, stone: stone},
          pressure_scatter: {phase: water}}
render: {color_by: saturation, size: [512, 512], fps: 30}
