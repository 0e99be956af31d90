# porous_settling: water settles onto a fixed porous block (porosity 0.4) -
# docs/theory/seepage.md#the-pore-pressure. The naive model here (pore_pressure: false): each water
# particle keeps its own volume, so it can only over-fill the block's pores (saturation 1.6) or stay
# out of them. With the volume constraint on (the default) it stays out: max_saturation stays near
# 1. Turn it off with
# --set interaction.volume_constraint=false and the block over-fills.
name: porous_settling
description: Water settles onto a fixed porous block; the volume constraint keeps it from over-filling.
domain: {size: [0.5, 1.0], cells: [16, 32]}
time: {end: 1.0, dt: auto, cfl: 0.3, output_every: 0.02}
gravity: [0.0, -9.81]
numerics: {shape: linear, particles_per_cell: 2, update: musl, transfer: flip, flip_ratio: 0.99, damping: 5.0}
boundaries: {left: slip, right: slip, bottom: no_slip, top: open}
phases:
  - name: stone
    fixed: true
    porosity: 0.4
    material: {model: elastic, density: 2650.0, bulk_modulus: 1.0e7, shear_modulus: 1.0e7}
    bodies: [{shape: box, min: [0.0, 0.0], max: [0.5, 0.3]}]
  - name: water
    material: {model: fluid, density: 1000.0, bulk_modulus: 1.0e6, viscosity: 0.001}
    bodies: [{shape: box, min: [0.0, 0.34], max: [0.5, 0.6]}]
interaction: {scheme: svf_node, drag: 1.0e4, volume_constraint: true, pore_pressure: false}
metrics: {saturation: {}}
render: {color_by: saturation, size: [256, 512], fps: 30}
